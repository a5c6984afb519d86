"""``affsim train``: ROPS pre-training, IRAS fine-tuning and the baselines.

One loop for every kind (:mod:`affsim.model.runtime` knows their losses): AdamW with
linear warm-up and cosine decay, global gradient clipping, a checkpoint folder
rewritten atomically every ``save_every`` steps, resume from it, a tqdm bar, a
JSONL metrics log and PNG plots of the losses and validation metrics.

Determinism: the data order of epoch ``e`` is a permutation drawn from
``(seed, e)``, the question of each item from ``(seed, epoch, item)``, and the
torch RNG (dropout) is reseeded from ``(seed, step)`` before every step, so a
resumed run continues exactly as an uninterrupted one would.
"""

from __future__ import annotations

import json
import logging
import math
import shutil
import time
from dataclasses import MISSING, dataclass, fields, replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from affsim.dataset.reader import IrasDataset, IrasItem, RopsDataset
from affsim.io import remove_stale_temporaries, write_text
from affsim.model import metrics
from affsim.model.augment import NO_AUGMENT, AugmentConfig, augment_items, augment_points
from affsim.model.checkpoint import (
    build_model,
    load_checkpoint,
    load_train_state,
    load_weights,
    read_info,
    save_checkpoint,
)
from affsim.model.data import (
    collate,
    count_region_points,
    evenly_spaced,
    subsample_index,
    subsample_items,
    take_points,
    unbalanced_factors,
)
from affsim.model.runtime import TEXT_KINDS, LossWeights, ModelRuntime
from affsim.model.state import load_parts_state_dict
from affsim.model.train_config import TrainConfig

logger = logging.getLogger(__name__)

CHECKPOINT = "checkpoint"
METRICS = "metrics.jsonl"
# Fields that may differ between a run and its resumption.
# "out": a run folder that was moved (or copied) resumes where it now is.
RESUMABLE_CHANGES = ("steps", "eval_every", "save_every", "log_every", "device", "threads", "out")


@dataclass(frozen=True)
class TrainResult:
    """What a finished run leaves: its checkpoint and last metrics."""

    checkpoint: Path
    step: int
    metrics: dict
    seconds: float


def model_config(cfg: TrainConfig) -> dict:
    """The model config (checkpoint ``model_config``) a run trains."""
    seg = {"backbone": cfg.backbone_name, "backbone_overrides": dict(cfg.backbone_overrides)}
    if cfg.kind in ("rops", "adllm"):
        seg.update(logit_bias=True, dense_head=cfg.dense_weight > 0, direct=True)
    if cfg.kind == "rops":
        return seg
    if cfg.kind == "adllm":
        return {
            "system_prompt": cfg.system_prompt,
            "affordance_head": cfg.affordance_weight > 0,
            "label_route": cfg.label_route,
            "aff_norm": True,
            "point_token_norm": True,
            "llm": {
                "backend": cfg.llm,
                "num_layers": cfg.llm_layers or None,
                "lora_rank": cfg.lora_rank,
                "lora_alpha": cfg.lora_alpha,
                "seed": cfg.seed,
            },
            "point_encoder": {
                "num_groups": cfg.point_groups,
                "group_size": cfg.point_group_size,
                "dim": cfg.point_encoder_dim,
                "depth": cfg.point_encoder_depth,
            },
            "segmenter": seg,
        }
    return {"kind": cfg.kind, **seg}


def _datasets(cfg: TrainConfig):
    cats = cfg.categories or None
    if cfg.stage == "rops":
        train = RopsDataset(cfg.data, "train", views=cfg.views, categories=cats, rng_seed=cfg.seed)
        val = RopsDataset(cfg.data, "val", views=cfg.views, categories=cats)
    else:
        kw = {"views": cfg.views, "style": cfg.style, "categories": cats}
        train = IrasDataset(cfg.data, "train", rng_seed=cfg.seed, **kw)
        val = IrasDataset(cfg.data, "val", **kw)
    if len(train) == 0:
        raise ValueError(f"{cfg.data} has no {cfg.stage} training items for views {cfg.views}")
    return train, val


def _batch_indices(n_items: int, batch_size: int, step: int, seed: int) -> tuple[int, list[int]]:
    """(epoch, item indices) of ``step`` in the stream of per-epoch permutations."""
    out, epoch = [], None
    for flat in range(step * batch_size, (step + 1) * batch_size):
        e, i = divmod(flat, n_items)
        epoch = e if epoch is None else epoch
        out.append(int(np.random.default_rng([seed, e]).permutation(n_items)[i]))
    return int(epoch), out


def _training_batch(cfg: TrainConfig, train, groups, step: int, augment: AugmentConfig):
    """(epoch, batch) of ``step``: ``batch_size`` items, or with ``groups``
    (``prompts_per_cloud > 1``) ``batch_size`` clouds with up to that many of
    their items each, which share one subsample and one augmentation."""
    rng = np.random.default_rng([cfg.seed, step])
    if groups is None:
        epoch, idx = _batch_indices(len(train), cfg.batch_size, step, cfg.seed)
        train.set_epoch(epoch)
        items = subsample_items([train[i] for i in idx], cfg.points, rng, augment.density)
        return epoch, collate(augment_items(items, augment, rng))
    epoch, gidx = _batch_indices(len(groups), cfg.batch_size, step, cfg.seed)
    train.set_epoch(epoch)
    items, cloud = [], []
    for c, g in enumerate(gidx):
        members = groups[g]
        if len(members) > cfg.prompts_per_cloud:
            members = sorted(rng.choice(members, cfg.prompts_per_cloud, replace=False).tolist())
        group = _one_cloud([train[int(i)] for i in members], cfg, rng, augment)
        items += group
        cloud += [c] * len(group)
    return epoch, collate(items, cloud)


def _one_cloud(group: list, cfg: TrainConfig, rng: np.random.Generator, augment: AugmentConfig):
    """Items of one cloud, subsampled to ``cfg.points`` and augmented alike."""
    idx = subsample_index(group[0].points, cfg.points, rng, augment.density)
    if idx is not None:
        group = [take_points(it, idx) for it in group]
    points = augment_points(group[0].points, augment, rng)
    return [replace(it, points=points) for it in group]


def _dense_batch(
    cfg: TrainConfig, train, groups, step: int, augment: AugmentConfig
) -> tuple[torch.Tensor, torch.Tensor]:
    """The ``dense_clouds`` extra clouds of ``step``: normalised points (C, N, 3)
    and their labels (C, N, 18).  They come from a stream of their own (seed + 1),
    subsampled and augmented like the batch's clouds."""
    rng = np.random.default_rng([cfg.seed, step, 1])
    n = len(groups) if groups is not None else len(train)
    _, idx = _batch_indices(n, cfg.dense_clouds, step, cfg.seed + 1)
    items = [
        _one_cloud([train[int(groups[i][0] if groups is not None else i)]], cfg, rng, augment)[0]
        for i in idx
    ]
    batch = collate(items)
    return batch.points, batch.labels


def _schedule(cfg: TrainConfig):
    def factor(step: int) -> float:
        if step < cfg.warmup_steps:
            return (step + 1) / cfg.warmup_steps
        span = max(1, cfg.steps - cfg.warmup_steps)
        return 0.5 * (1 + math.cos(math.pi * min(1.0, (step - cfg.warmup_steps) / span)))

    return factor


def _build(cfg: TrainConfig, device: torch.device) -> ModelRuntime:
    encoder = None
    if cfg.kind in TEXT_KINDS:
        from affsim.model.text_encoder import TextEncoder

        encoder = TextEncoder().to(device)
    torch.manual_seed(cfg.seed)  # initial weights are a function of the seed
    model = build_model(cfg.kind, model_config(cfg), device=device)
    if cfg.kind in ("openad", "closed_set") and hasattr(model, "class_features"):
        from affsim.model.baselines import CLASS_TEXTS

        model.class_features.copy_(
            torch.nn.functional.normalize(encoder.encode(list(CLASS_TEXTS)), dim=-1)
        )
    if cfg.kind == "adllm" and cfg.init_from:
        info = read_info(cfg.init_from)
        if info.kind == "adllm":
            # A warm start: every trained weight of a 3D-ADLLM of this configuration.
            if _json(info.model_config) != _json(model_config(cfg)):
                raise ValueError(
                    f"init_from {cfg.init_from} is a 3D-ADLLM of another configuration "
                    f"({info.model_config}); this run builds {model_config(cfg)}"
                )
            load_weights(model, cfg.init_from)
            if cfg.freeze_backbone:
                model.segmenter.freeze_backbone()
            return ModelRuntime(cfg.kind, model, encoder)
        if info.kind != "rops":
            raise ValueError(
                f"init_from {cfg.init_from} is a {info.kind} checkpoint, not a ROPS or 3D-ADLLM one"
            )
        from affsim.model.rops import SegmenterConfig

        def seg(d: dict) -> SegmenterConfig:  # JSON first: lists and tuples alike
            return SegmenterConfig.from_dict(json.loads(json.dumps(d)))

        if seg(info.model_config) != seg(model_config(cfg)["segmenter"]):
            raise ValueError(
                f"the ROPS checkpoint's segmenter {info.model_config} differs from this run's "
                f"{model_config(cfg)['segmenter']}"
            )
        rops, _ = load_checkpoint(cfg.init_from, device=device)
        state = {k: v for k, v in rops.state_dict().items() if k.startswith("segmenter.")}
        load_parts_state_dict(
            {"segmenter": model.segmenter}, state, what=f"ROPS checkpoint {cfg.init_from}"
        )
    if cfg.kind == "adllm" and cfg.freeze_backbone:
        model.segmenter.freeze_backbone()
    return ModelRuntime(cfg.kind, model, encoder)


def _warm_start(cfg: TrainConfig) -> bool:
    """Whether the run starts from a trained 3D-ADLLM (whose logit bias is kept)."""
    return bool(cfg.kind == "adllm" and cfg.init_from and read_info(cfg.init_from).kind == "adllm")


def _json(d: dict) -> str:
    """A config as canonical JSON (lists and tuples alike)."""
    return json.dumps(d, sort_keys=True)


def region_share(dataset, k: int = 512) -> float:
    """Mean share of points inside the asked region (or part) over ``k`` items."""
    idx = evenly_spaced(len(dataset), k)
    shares = [float(np.mean(dataset[i].mask)) for i in idx]
    return float(np.clip(np.mean(shares), 1e-3, 1 - 1e-3))


def _set_prior(runtime: ModelRuntime, share: float) -> None:
    """Start the mask logits at the region prior (model.decoder), where there is a bias."""
    seg = getattr(runtime.model, "segmenter", None)
    if seg is not None and seg.decoder.cfg.logit_bias:
        seg.decoder.set_prior(share)


def _param_groups(runtime: ModelRuntime, cfg: TrainConfig) -> list[dict]:
    """Optimiser groups: LoRA/<AFF> rows and the point backbone may take their own
    learning-rate factors (adllm); every other trained weight takes ``lr``."""
    params = _trainable(runtime)
    m = runtime.model
    if cfg.kind != "adllm":
        return [{"params": params, "lr": cfg.lr, "name": "all"}]
    llm_ids = {id(p) for p in m.bundle.parameters_to_train()}
    backbone_ids = {id(p) for p in m.segmenter.backbone.parameters()}
    groups = {"llm": [], "backbone": [], "rest": []}
    for p in params:
        if not p.requires_grad:
            continue
        key = "llm" if id(p) in llm_ids else "backbone" if id(p) in backbone_ids else "rest"
        groups[key].append(p)
    scale = {"llm": cfg.llm_lr_scale, "backbone": cfg.backbone_lr_scale, "rest": 1.0}
    return [{"params": ps, "lr": cfg.lr * scale[k], "name": k} for k, ps in groups.items() if ps]


def _trainable(runtime: ModelRuntime) -> list[torch.nn.Parameter]:
    m = runtime.model
    if hasattr(m, "parameters_to_train"):
        return list(m.parameters_to_train())
    return [p for p in m.parameters() if p.requires_grad]


def validate(
    runtime: ModelRuntime, dataset, indices: list[int], batch_size: int, device, points: int = 0
) -> dict:
    """Class- and instance-level IoU on the given validation items (threshold 0.5),
    at the training resolution (a fixed random subset of ``points`` per item).

    For IRAS items it also asks each item's cloud about another affordance of
    its shape that the view shows (:func:`affsim.model.sensitivity.swap_affordance`)
    and reports how far the model reads the question: ``val_overlap``, the
    mean IoU between the two predicted masks (1.0 = the question is ignored),
    beside ``val_overlap_gt`` for the true regions, and ``val_swapped_miou_i``,
    the swapped masks scored against the original regions.
    """
    from affsim import instructions, vocab
    from affsim.model.sensitivity import mask_overlap, swap_affordance

    runtime.model.eval()
    preds, gts, classes = [], [], []
    own, swapped, swapped_gt = [], [], []
    rng = np.random.default_rng(0)
    for s in range(0, len(indices), batch_size):
        chunk = indices[s : s + batch_size]
        items = subsample_items([dataset[i] for i in chunk], points, rng)
        batch = collate(items).to(device)
        pred = (runtime.scores(batch.points, batch.texts) >= 0.5).cpu().numpy()
        preds.append(pred)
        gts.append(batch.mask.bool().cpu().numpy())
        classes.append(batch.affordance.cpu().numpy())
        if not isinstance(items[0], IrasItem):
            continue
        pick, texts, other_gt = [], [], []
        for j, (i, it) in enumerate(zip(chunk, items, strict=True)):
            present = [
                a
                for a in vocab.category_affordances(it.category)
                if it.labels[:, vocab.AFFORDANCE_INDEX[a]].any()
            ]
            b = swap_affordance(it.affordance, present, i)
            if b is None:
                continue
            pool = instructions.instructions(it.category, b, "closed", "both")
            pick.append(j)
            texts.append(instructions.choose(pool, None, index=i))
            other_gt.append(it.labels[:, vocab.AFFORDANCE_INDEX[b]])
        if pick:
            sw = runtime.scores(batch.points[pick], texts) >= 0.5
            own.append(pred[pick])
            swapped.append(sw.cpu().numpy())
            swapped_gt.append((np.stack(other_gt), gts[-1][pick]))
    if not preds:
        return {}
    counts = metrics.confusion_counts(np.concatenate(preds), np.concatenate(gts))
    out = {"val_miou_i": metrics.instance_level(counts).miou}
    cls = np.concatenate(classes)
    if (cls >= 0).all():
        out["val_miou_c"] = metrics.class_level(counts, cls).miou
    if own:
        a, b = np.concatenate(own), np.concatenate(swapped)
        other = np.concatenate([g for g, _ in swapped_gt])
        mine = np.concatenate([g for _, g in swapped_gt])
        out["val_overlap"] = float(mask_overlap(a, b).mean())
        out["val_overlap_gt"] = float(mask_overlap(mine, other).mean())
        sw_counts = metrics.confusion_counts(b, mine)
        out["val_swapped_miou_i"] = metrics.instance_level(sw_counts).miou
    return out


def _read_log(path: Path, upto: int) -> list[dict]:
    if not path.exists():
        return []
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return [r for r in rows if r["step"] <= upto]


def _check_resumable(cfg: TrainConfig, saved: dict) -> None:
    now = cfg.to_dict()
    # A field newer than the saved run had its default there.
    defaults = {f.name: f.default for f in fields(TrainConfig) if f.default is not MISSING}
    diff = [
        k
        for k in now
        if k not in RESUMABLE_CHANGES
        and json.dumps(now[k]) != json.dumps(saved.get(k, defaults.get(k)))
    ]
    if diff:
        raise ValueError(
            f"{cfg.out} holds a run with other settings ({', '.join(diff)}); "
            "resume with the same settings or choose another --out"
        )


def _guard_run_folder(out: Path, ckpt: Path) -> None:
    """Refuse to start over on top of a damaged run; drop saves cut off by a kill.

    A checkpoint folder without ``config.json``, or a log without any
    checkpoint, is a run whose state was lost: starting at step 0 would
    overwrite its weights and log, so this asks the user to decide.
    """
    # Atomic writes (the log, the plots) SIGKILLed before their rename leave temporaries.
    for tmp in remove_stale_temporaries(out):
        logger.info("removing %s, a write that did not finish", tmp)
    old = ckpt.with_name(f".{ckpt.name}.old")
    for tmp in out.glob(f".{ckpt.name}.*"):
        # save_checkpoint's temporary siblings; a kill mid-save leaves them.
        if tmp.is_dir() and tmp != old:
            logger.info("removing %s, a checkpoint save that did not finish", tmp)
            shutil.rmtree(tmp, ignore_errors=True)
    has_config = (ckpt / "config.json").exists() or (old / "config.json").exists()
    if ckpt.exists() and not has_config and any(ckpt.iterdir()):
        raise ValueError(
            f"{ckpt} holds files but no config.json: the run's state is damaged, and starting "
            "again would overwrite its weights. Restore config.json to resume, or delete "
            f"{ckpt} and {out / METRICS} to start over, or choose another --out"
        )
    log = out / METRICS
    if not has_config and log.exists() and log.read_text().strip():
        raise ValueError(
            f"{log} records a run but {ckpt} is missing: starting again would overwrite the "
            f"log. Restore the checkpoint to resume, or delete {log} to start over, or choose "
            "another --out"
        )


def run_train(
    cfg: TrainConfig, *, progress: bool = True, stop_after: int | None = None
) -> TrainResult:
    """Train (or resume) the run ``cfg`` describes; returns its checkpoint.

    Args:
        stop_after: save and return after this many steps in total (an
            interruption on purpose: a later call resumes to ``cfg.steps``).
            Changing ``cfg.steps`` on resume is allowed but changes the
            cosine schedule of the remaining steps.
    """
    from affsim.model.plots import plot_metrics

    t0 = time.perf_counter()
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    device = torch.device(cfg.device)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    _guard_run_folder(out, out / CHECKPOINT)  # before the slow set-up
    train, val = _datasets(cfg)
    runtime = _build(cfg, device)
    weights = None
    if cfg.stage == "iras" and cfg.unbalanced:
        counts = count_region_points(train[i] for i in range(len(train)))
        weights = torch.from_numpy(unbalanced_factors(counts)).to(device)
    loss_w = LossWeights(
        text=cfg.text_weight,
        affordance=cfg.affordance_weight,
        dense=cfg.dense_weight,
        mask_kind=cfg.mask_loss,
    )
    if cfg.prior_init and not _warm_start(cfg):
        _set_prior(runtime, region_share(train))
    groups = _param_groups(runtime, cfg)
    params = [p for g in groups for p in g["params"]]
    # foreach: one kernel per step for all tensors; the default on CPU is a
    # Python loop over ~300 small tensors, 12% of a ROPS step when profiled.
    opt = torch.optim.AdamW(groups, lr=cfg.lr, weight_decay=cfg.weight_decay, foreach=True)
    augment = AugmentConfig(free_rotation=cfg.free_rotation) if cfg.augment else NO_AUGMENT
    sched = torch.optim.lr_scheduler.LambdaLR(opt, _schedule(cfg))
    ckpt = out / CHECKPOINT
    start, last_metrics = 0, {}
    if (ckpt / "config.json").exists() or ckpt.with_name(f".{CHECKPOINT}.old").exists():
        info = read_info(ckpt)
        _check_resumable(cfg, info.train_config)
        load_weights(runtime.model, ckpt)
        state = load_train_state(ckpt)
        if state is None:
            raise ValueError(f"{ckpt} has no train_state.pt (a release checkpoint): cannot resume")
        opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
        start, last_metrics = info.step, info.metrics
    log_path = out / METRICS
    log = _read_log(log_path, start)
    val_idx = evenly_spaced(len(val), cfg.val_items)
    # Training wall time across resumptions (validation and saving included),
    # logged with every row so a run's cost can be read off its log.
    wall_before = max((r.get("wall_s", 0.0) for r in log), default=0.0)
    t_loop = time.perf_counter()

    def save(step: int) -> None:
        save_checkpoint(
            ckpt,
            runtime.model,
            kind=cfg.kind,
            model_config=model_config(cfg),
            train_config=cfg.to_dict(),
            step=step,
            metrics=last_metrics,
            train_state={"optimizer": opt.state_dict(), "scheduler": sched.state_dict()},
        )
        write_text(log_path, "".join(json.dumps(r) + "\n" for r in log))
        plot_metrics(log, out / "plots")

    bar = tqdm(
        range(start, cfg.steps),
        initial=start,
        total=cfg.steps,
        disable=not progress,
        desc=f"train {cfg.kind}",
    )
    running: dict[str, list[float]] = {}
    groups = train.cloud_groups() if cfg.prompts_per_cloud > 1 else None
    for step in bar:
        epoch, batch = _training_batch(cfg, train, groups, step, augment)
        batch = batch.to(device)
        runtime.model.train()
        torch.manual_seed(cfg.seed * 1_000_003 + step)
        loss, terms = runtime.losses(batch, weights, loss_w)
        if cfg.dense_clouds:
            points, labels = _dense_batch(cfg, train, groups, step, augment)
            extra = cfg.dense_weight * runtime.dense_loss(points.to(device), labels.to(device))
            loss = loss + extra
            terms["dense_extra"] = float(extra.detach())
        opt.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = float(torch.nn.utils.clip_grad_norm_(params, cfg.grad_clip))
        opt.step()
        sched.step()
        for k, v in {"loss": float(loss.detach()), **terms, "grad_norm": grad_norm}.items():
            running.setdefault(k, []).append(v)
        done = step + 1
        if done % cfg.log_every == 0 or done == cfg.steps:
            row = {"step": done, "epoch": epoch, "lr": sched.get_last_lr()[0]}
            row["wall_s"] = wall_before + time.perf_counter() - t_loop
            row.update({k: float(np.mean(v)) for k, v in running.items()})
            running.clear()
            log.append(row)
            bar.set_postfix(loss=f"{row['loss']:.3f}")
        if (cfg.eval_every and done % cfg.eval_every == 0) or done == cfg.steps:
            last_metrics = validate(runtime, val, val_idx, cfg.batch_size, device, cfg.points)
            log.append({"step": done, **last_metrics})
        if done % cfg.save_every == 0 or done == cfg.steps or done == stop_after:
            save(done)
        if done == stop_after:
            bar.close()
            return TrainResult(ckpt, done, last_metrics, time.perf_counter() - t0)
    if start >= cfg.steps and not (ckpt / "config.json").exists():
        save(start)
    return TrainResult(ckpt, max(start, cfg.steps), last_metrics, time.perf_counter() - t0)


def config_from_args(args) -> TrainConfig:
    """The TrainConfig of parsed ``affsim train`` arguments."""
    fields = {k.replace("-", "_"): v for k, v in vars(args).items()}
    unbalanced = not fields.pop("no_unbalanced")
    fields["prior_init"] = not fields.pop("no_prior_init", False)
    fields["augment"] = not fields.pop("no_augment", False)
    fields["label_route"] = not fields.pop("no_label_route", False)
    prompt = fields.pop("system_prompt", None)
    if prompt is not None:
        fields["system_prompt"] = None if prompt == "template" else prompt
    fields["views"] = tuple(v.strip() for v in fields["views"].split(",") if v.strip())
    fields["backbone_overrides"] = json.loads(fields.get("backbone_overrides") or "{}")
    fields["categories"] = tuple(
        c.strip() for c in (fields.get("categories") or "").split(",") if c.strip()
    )
    keep = TrainConfig.__dataclass_fields__
    return TrainConfig(**{k: v for k, v in fields.items() if k in keep}, unbalanced=unbalanced)


def main_from_args(args) -> str:
    """Run ``affsim train`` and describe the result."""
    result = run_train(config_from_args(args))
    shown = ", ".join(f"{k} {v:.4f}" for k, v in result.metrics.items())
    return (
        f"trained to step {result.step} in {result.seconds:.0f} s; checkpoint {result.checkpoint}"
        + (f"; {shown}" if shown else "")
    )
