"""``affsim train``: ROPS pre-training, IRAS fine-tuning and the baselines.

One loop for every kind (:mod:`affsim.model.runtime` knows their losses): AdamW with
linear warm-up and cosine decay, global gradient clipping, a checkpoint folder
rewritten atomically every ``save_every`` steps, resume from it, a tqdm bar, a
JSONL metrics log and PNG plots of the losses and validation metrics.

Determinism: the data order of epoch ``e`` is a permutation drawn from
``(seed, e)``, the question of each item from ``(seed, epoch, item)``, and the
torch RNG (dropout) is reseeded from ``(seed, step)`` before every step, so a
resumed run continues exactly as an uninterrupted one would.

The pieces, one job per module: :mod:`affsim.model.train_config` (the settings),
:mod:`affsim.model.train_setup` (model and optimiser groups),
:mod:`affsim.model.train_batches` (each step's batch) and
:mod:`affsim.model.train_validate` (validation metrics); this module holds the
run itself: its folder, resuming, the loop and the CLI.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import time
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from affsim.io import remove_stale_temporaries, write_text
from affsim.model.augment import NO_AUGMENT, AugmentConfig
from affsim.model.checkpoint import load_train_state, load_weights, read_info, save_checkpoint
from affsim.model.data import count_region_points, evenly_spaced, unbalanced_factors
from affsim.model.runtime import LossWeights
from affsim.model.train_batches import dense_batch, training_batch, training_datasets
from affsim.model.train_config import TrainConfig
from affsim.model.train_dist import Dist, DistStep, shard_batch, shard_clouds, start
from affsim.model.train_setup import (
    build_runtime,
    model_config,
    param_groups,
    region_share,
    set_prior,
    warm_start,
)
from affsim.model.train_validate import validate

__all__ = [
    "CHECKPOINT",
    "METRICS",
    "RESUMABLE_CHANGES",
    "TrainResult",
    "config_from_args",
    "main_from_args",
    "model_config",
    "region_share",
    "run_train",
    "validate",
]

logger = logging.getLogger(__name__)

CHECKPOINT = "checkpoint"
METRICS = "metrics.jsonl"
# Fields that may differ between a run and its resumption.
# "out": a run folder that was moved (or copied) resumes where it now is.
RESUMABLE_CHANGES = ("steps", "eval_every", "save_every", "log_every", "device", "threads", "out")
# Rank r > 0 of a distributed run draws its dropout from its own stream (rank 0
# from the one-process stream): far enough apart that no two (step, rank) meet.
_RANK_SEED_STRIDE = 1 << 40


@dataclass(frozen=True)
class TrainResult:
    """What a finished run leaves: its checkpoint and last metrics."""

    checkpoint: Path
    step: int
    metrics: dict
    seconds: float


def _schedule(cfg: TrainConfig):
    def factor(step: int) -> float:
        if step < cfg.warmup_steps:
            return (step + 1) / cfg.warmup_steps
        span = max(1, cfg.steps - cfg.warmup_steps)
        return 0.5 * (1 + math.cos(math.pi * min(1.0, (step - cfg.warmup_steps) / span)))

    return factor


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

    Under ``torchrun`` (``WORLD_SIZE`` > 1) every process runs this, each
    on its share of every step's batch (:mod:`affsim.model.train_dist`).

    Args:
        stop_after: save and return after this many steps in total (an
            interruption on purpose: a later call resumes to ``cfg.steps``).
            Changing ``cfg.steps`` on resume is allowed but changes the
            cosine schedule of the remaining steps.
    """
    t0 = time.perf_counter()
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    dist = start(cfg)
    try:
        return _run(cfg, dist, progress, stop_after, t0)
    finally:
        dist.close()


def _run(
    cfg: TrainConfig, dist: Dist, progress: bool, stop_after: int | None, t0: float
) -> TrainResult:
    from affsim.model.plots import plot_metrics

    device = dist.device(cfg)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    dist.on_rank0(_guard_run_folder, out, out / CHECKPOINT)  # before the slow set-up
    train, val = training_datasets(cfg)
    runtime = build_runtime(cfg, device)
    weights = None
    if cfg.stage == "iras" and cfg.unbalanced and not cfg.dense_only:  # no mask loss to weigh
        counts = count_region_points(train[i] for i in range(len(train)))
        weights = torch.from_numpy(unbalanced_factors(counts)).to(device)
    loss_w = LossWeights(
        text=cfg.text_weight,
        affordance=cfg.affordance_weight,
        dense=cfg.dense_weight,
        mask_kind=cfg.mask_loss,
    )
    if cfg.prior_init and not warm_start(cfg):
        set_prior(runtime, region_share(train))
    groups = param_groups(runtime, cfg)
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
    step_loss = None
    if dist.active:
        step_loss = DistStep(dist, runtime, weights, loss_w, cfg.dense_weight)
        before = next((r.get("world_size", 1) for r in reversed(log) if "loss" in r), None)
        if dist.rank == 0 and before not in (None, dist.world):
            logger.info("resuming a run of %s processes with %s", before, dist.world)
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
        disable=not progress or dist.rank > 0,
        desc=f"train {cfg.kind}",
    )
    running: dict[str, list[float]] = {}
    # A dense-only run draws clouds (each view once an epoch), not items.
    groups = train.cloud_groups() if cfg.prompts_per_cloud > 1 or cfg.dense_only else None
    for step in bar:
        if cfg.dense_only:
            # no question is asked: only the epoch of the item stream is needed
            epoch, batch = step * cfg.dense_clouds // len(groups), None
        else:
            epoch, batch = training_batch(cfg, train, groups, step, augment)
            if dist.active:  # every rank builds the whole batch: the same draws
                batch = shard_batch(batch, dist.rank, dist.world)
            batch = batch.to(device)
        runtime.model.train()
        torch.manual_seed(cfg.seed * 1_000_003 + step + dist.rank * _RANK_SEED_STRIDE)
        if step_loss is not None:
            dense = None
            if cfg.dense_clouds:
                points, labels = dense_batch(cfg, train, groups, step, augment)
                points, labels = shard_clouds(points, labels, dist.rank, dist.world)
                dense = (points.to(device), labels.to(device))
            loss, shown = step_loss(batch, dense)
        else:
            if cfg.dense_only:
                loss, terms = torch.zeros(()), {}
            else:
                loss, terms = runtime.losses(batch, weights, loss_w)
            if cfg.dense_clouds:
                points, labels = dense_batch(cfg, train, groups, step, augment)
                extra = cfg.dense_weight * runtime.dense_loss(points.to(device), labels.to(device))
                loss = loss + extra
                terms["dense_extra"] = float(extra.detach())
            shown = {"loss": float(loss.detach()), **terms}
        opt.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = float(torch.nn.utils.clip_grad_norm_(params, cfg.grad_clip))
        opt.step()
        sched.step()
        for k, v in {**shown, "grad_norm": grad_norm}.items():
            running.setdefault(k, []).append(v)
        done = step + 1
        if done % cfg.log_every == 0 or done == cfg.steps:
            row = {"step": done, "epoch": epoch, "lr": sched.get_last_lr()[0]}
            if dist.active:
                row["world_size"] = dist.world
            row["wall_s"] = wall_before + time.perf_counter() - t_loop
            row.update({k: float(np.mean(v)) for k, v in running.items()})
            running.clear()
            log.append(row)
            bar.set_postfix(loss=f"{row['loss']:.3f}")
        if (cfg.eval_every and done % cfg.eval_every == 0) or done == cfg.steps:
            last_metrics = dist.on_rank0(
                validate, runtime, val, val_idx, cfg.batch_size, device, cfg.points
            )
            log.append({"step": done, **last_metrics})
        if done % cfg.save_every == 0 or done == cfg.steps or done == stop_after:
            dist.on_rank0(save, done)
        if done == stop_after:
            bar.close()
            return TrainResult(ckpt, done, last_metrics, time.perf_counter() - t0)
    if start >= cfg.steps:
        dist.on_rank0(lambda: None if (ckpt / "config.json").exists() else save(start))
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
    if int(os.environ.get("RANK", "0")) > 0:  # under torchrun rank 0 alone reports
        return ""
    shown = ", ".join(f"{k} {v:.4f}" for k, v in result.metrics.items())
    return (
        f"trained to step {result.step} in {result.seconds:.0f} s; checkpoint {result.checkpoint}"
        + (f"; {shown}" if shown else "")
    )
