"""Evaluate an affordance predictor on an IRAS split: the 3D-AffordanceLLM tables.

``affsim eval-seg --checkpoint C --data DIR --split test --views full,partial``
``affsim eval-seg --predictor ./mypred.py:Factory --data DIR`` (any Predictor)

Every item of the split (one per shape, view and affordance, with its fixed
evaluation question) is scored in dataset order, in batches, by anything with
``predict_batch(points (B, N, 3), instructions) -> (B, N)`` scores in [0, 1]
(the envs ``Predictor`` protocol, duck-typed: model/ never imports envs).
Informed references (:mod:`affsim.model.priors`: they have ``predict_items``) get
each item's ground-truth category and affordance instead of its question
(:func:`predict_items`).
:mod:`affsim.model.metrics` turns the scores into class-level, instance-level and
soft-score metrics; the summary and one record per item are written as JSON
(atomically).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from tqdm import tqdm

from affsim.checks import check_scores
from affsim.dataset.build import VIEWS
from affsim.dataset.reader import IrasDataset, IrasItem
from affsim.instructions import INSTRUCTION_SPLITS, STYLES
from affsim.io import jsonable, write_json
from affsim.model.metrics import DEFAULT_THRESHOLD, SegmentationMetrics, SegmentationResult
from affsim.plugins import call_factory, predictor_label, spec_name
from affsim.vocab import SPLITS


class BatchPredictor(Protocol):
    """What :func:`evaluate_predictor` needs of a model (envs' Predictor has it)."""

    def predict_batch(self, points: np.ndarray, instructions: Sequence[str]) -> np.ndarray:
        """(B, N, 3) float32 clouds and B questions -> (B, N) float32 scores in [0, 1]."""
        ...


@dataclass(frozen=True)
class EvalSegConfig:
    """``affsim eval-seg``."""

    checkpoint: str | None = None  # checkpoint of a trained model (or give predictor)
    data: str = ""  # folder of a built affsim dataset
    split: str = "test"  # shape split: train, val or test
    views: tuple[str, ...] = ("full",)  # "full" and/or "partial" (every partial view)
    instruction_split: str | None = None  # train/closed/paraphrase/open; None: closed off train
    style: str = "both"  # questions: reasoning, template or both
    threshold: float = DEFAULT_THRESHOLD  # binary mask = scores >= threshold
    batch_size: int = 8  # clouds per predict_batch call
    max_items: int | None = None  # evaluate only the first N items (a quick look)
    # JSON path; None: reports/eval-seg/{name}_{split}.json (see out_path)
    out: str | None = None
    device: str = "cpu"  # torch device of the model
    # instead of a checkpoint: "MODULE:FACTORY" / "PATH.py:FACTORY" (called with
    # predictor_kwargs), or a predictor object itself (the Python API)
    predictor: Any = None
    predictor_kwargs: dict[str, Any] = field(default_factory=dict)  # the factory's kwargs (JSON)
    overwrite: bool = False  # replace an existing out_path (else an existing one is an error)

    def __post_init__(self) -> None:
        if (self.checkpoint is None) == (self.predictor is None):
            raise ValueError(
                "give exactly one of checkpoint (--checkpoint) and predictor (--predictor), got "
                f"checkpoint={self.checkpoint!r}, predictor={self.predictor!r}"
            )
        names = ("data", "device") if self.checkpoint is None else ("checkpoint", "data", "device")
        for name in names:
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise ValueError(f"{name} must be a non-empty string, got {value!r}")
        if isinstance(self.predictor, str) and not self.predictor:
            raise ValueError("predictor must be a non-empty MODULE:FACTORY string, got ''")
        if self.predictor_kwargs and not isinstance(self.predictor, str):
            raise ValueError(
                f"predictor_kwargs {self.predictor_kwargs!r} need a MODULE:FACTORY predictor"
            )
        json.dumps(self.predictor_kwargs)  # JSON-serialisable: fail early if not
        if self.split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {self.split!r}")
        views = (self.views,) if isinstance(self.views, str) else tuple(self.views)
        if not views or any(v not in VIEWS for v in views):
            raise ValueError(f"views must be a non-empty subset of {VIEWS}, got {self.views!r}")
        object.__setattr__(self, "views", views)
        if self.instruction_split is not None and self.instruction_split not in INSTRUCTION_SPLITS:
            raise ValueError(
                f"instruction_split must be one of {INSTRUCTION_SPLITS} or None, got {self.instruction_split!r}"
            )
        if self.style not in STYLES:
            raise ValueError(f"style must be one of {STYLES}, got {self.style!r}")
        if not isinstance(self.threshold, (int, float)) or not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"threshold must be in [0, 1], got {self.threshold!r}")
        if not isinstance(self.batch_size, int) or self.batch_size <= 0:
            raise ValueError(f"batch_size must be a positive integer, got {self.batch_size!r}")
        if self.max_items is not None and (
            not isinstance(self.max_items, int) or self.max_items <= 0
        ):
            raise ValueError(
                f"max_items must be a positive integer or None, got {self.max_items!r}"
            )

    @property
    def questions(self) -> str:
        """The instruction split asked: given, or closed (train on the train split)."""
        return self.instruction_split or ("train" if self.split == "train" else "closed")

    @property
    def out_path(self) -> Path:
        """Where the JSON goes: ``out``, or a name of what made it.

        ``reports/eval-seg/{name}_{split}.json``, with the views, the questions,
        the question style and ``first{max_items}`` added where they are not the
        defaults (full; closed, or train on the train split; both; all items).
        """
        if self.out is not None:
            return Path(self.out)
        parts = [self.name, self.split]
        if self.views != ("full",):
            parts.append("+".join(self.views))
        if self.questions != ("train" if self.split == "train" else "closed"):
            parts.append(self.questions)
        if self.style != "both":
            parts.append(self.style)
        if self.max_items is not None:
            parts.append(f"first{self.max_items}")
        safe = re.sub(r"[^\w.+-]+", "_", "_".join(parts)).strip("_.") or "predictor"
        return Path("reports/eval-seg") / f"{safe}.json"

    @property
    def name(self) -> str:
        """What is evaluated: the checkpoint's name, ``module.Factory`` or the predictor's name."""
        if self.checkpoint is not None:
            return checkpoint_name(self.checkpoint)
        if isinstance(self.predictor, str):
            return spec_name(self.predictor)
        return predictor_label(self.predictor)


# Folder (or file) names that say nothing of the model: the folder above names it.
_GENERIC_CHECKPOINT_NAMES = (
    "checkpoint",
    "checkpoints",
    "best",
    "last",
    "latest",
    "final",
    "model",
    "config",
    "train_state",
)


def checkpoint_name(path: str | Path) -> str:
    """A checkpoint's name for reports: its folder's name (``model/checkpoints/adllm`` -> adllm).

    A training run's ``runs/r1/checkpoint`` is ``r1``, a file of a checkpoint
    folder (``.../adllm/model.safetensors``) names the folder, and any other
    file its stem.
    """
    p = Path(path)
    for _ in range(2):  # runs/r1/checkpoint/model.safetensors -> checkpoint -> r1
        if _bare(p).lower() in _GENERIC_CHECKPOINT_NAMES and p.parent.name:
            p = p.parent
    return _bare(p) or str(path)


def _bare(p: Path) -> str:
    # a weights file loses its suffix; a folder keeps its dots (adllm.v2)
    return (
        p.stem if p.suffix in (".safetensors", ".json", ".pt", ".pth", ".bin", ".ckpt") else p.name
    )


def check_output(cfg: EvalSegConfig) -> None:
    """Refuse to replace an earlier evaluation's JSON unless ``cfg.overwrite``.

    Raises:
        FileExistsError: naming ``--overwrite``.
    """
    if not cfg.overwrite and cfg.out_path.exists():
        raise FileExistsError(
            f"{cfg.out_path} exists (an earlier evaluation's results): give --overwrite "
            "(overwrite=True) to replace it, or another --out (eval-seg reruns in full)"
        )


@dataclass(frozen=True)
class SegEvalResult:
    """A finished segmentation evaluation.

    Attributes:
        metrics: every metric (:class:`affsim.model.metrics.SegmentationResult`).
        records: one dict per item, in dataset order: index, shape_id, view,
            category, affordance, question and the item's own metrics.
        settings: what was evaluated (dataset, split, views, threshold, predictor, ...).
        seconds: wall time of the evaluation loop.
        out: the JSON written (``None`` until :func:`run_eval_seg` writes it).
        scores: (n, N) float32 scores of every item, in order (only with
            ``keep_scores=True``; never written to the JSON).
    """

    metrics: SegmentationResult
    records: tuple[dict[str, Any], ...] = field(repr=False)
    settings: dict[str, Any]
    seconds: float
    out: Path | None = None
    scores: np.ndarray | None = field(default=None, repr=False)

    def as_dict(self) -> dict[str, Any]:
        """The JSON document: settings, metrics, timing and the records (NaN -> None)."""
        n = self.metrics.n_samples
        return jsonable(
            {
                **self.settings,
                **self.metrics.as_dict(),
                "seconds": self.seconds,
                "items_per_second": n / self.seconds if self.seconds > 0 else None,
                "records": list(self.records),
            }
        )


_RECORD_METRICS = ("iou", "precision", "recall", "ap", "auc", "aiou", "sim", "mae")


def predict_items(
    predictor: object,
    points: np.ndarray,
    questions: Sequence[str],
    categories: Sequence[str],
    affordances: Sequence[str],
) -> np.ndarray:
    """Scores of a batch, by whichever interface the predictor has.

    An informed reference (with ``predict_items(points, categories,
    affordances)``, :mod:`affsim.model.priors`) is told each item's ground-truth
    category and affordance; every other predictor gets only
    ``predict_batch(points, questions)``.

    Args:
        points: (B, N, 3) float32.
        questions, categories, affordances: B each.

    Returns:
        (B, N) scores as the predictor returned them (checked by the caller).
    """
    informed = getattr(predictor, "predict_items", None)
    if callable(informed):
        return informed(points, list(categories), list(affordances))
    return predictor.predict_batch(points, list(questions))


def evaluate_predictor(
    predictor: BatchPredictor,
    dataset: IrasDataset | Sequence[IrasItem],
    *,
    threshold: float = DEFAULT_THRESHOLD,
    batch_size: int = 8,
    max_items: int | None = None,
    progress: bool = True,
    keep_scores: bool = False,
) -> SegEvalResult:
    """Score every item of ``dataset`` (in order) with ``predictor`` and compute the metrics.

    Args:
        predictor: has ``predict_batch(points (B, N, 3) float32, instructions) -> (B, N)``
            float32 scores in [0, 1], or is an informed reference with
            ``predict_items`` (see :func:`predict_items`).
        dataset: an :class:`IrasDataset` (or any sequence of :class:`IrasItem`);
            for a deterministic evaluation build it with ``rng_seed=None`` (the
            default) so each item has its fixed question.  Clouds in a batch
            must have the same number of points (true within an affsim dataset).
        threshold: binary mask = ``scores >= threshold``.
        batch_size: clouds per ``predict_batch`` call.
        max_items: evaluate only the first ``max_items`` items.
        progress: show a tqdm bar.
        keep_scores: keep every item's scores in ``SegEvalResult.scores``.

    Returns:
        SegEvalResult (``out`` is None: nothing is written).

    Raises:
        ValueError: bad arguments, or predictor output of the wrong shape or range.
    """
    if not isinstance(batch_size, int) or batch_size <= 0:
        raise ValueError(f"batch_size must be a positive integer, got {batch_size!r}")
    if max_items is not None and (not isinstance(max_items, int) or max_items <= 0):
        raise ValueError(f"max_items must be a positive integer or None, got {max_items!r}")
    n = len(dataset) if max_items is None else min(len(dataset), max_items)
    who = type(predictor).__name__
    metrics = SegmentationMetrics(threshold=threshold)
    meta: list[dict[str, Any]] = []
    kept: list[np.ndarray] = []
    t0 = time.perf_counter()
    with tqdm(total=n, unit="item", desc="eval-seg", disable=not progress) as bar:
        for start in range(0, n, batch_size):
            items = [dataset[i] for i in range(start, min(start + batch_size, n))]
            points = np.stack([np.asarray(it.points, dtype=np.float32) for it in items])
            questions = [it.question for it in items]
            raw = predict_items(
                predictor,
                points,
                questions,
                [it.category for it in items],
                [it.affordance for it in items],
            )
            scores = check_scores(
                raw, points.shape[:2], source=f"{who}.predict_batch", dtype=np.float32, bools=False
            )
            if keep_scores:
                kept.append(scores)
            metrics.update(
                scores,
                np.stack([it.mask for it in items]),
                np.stack([it.soft for it in items]),
                [it.affordance for it in items],
                [it.category for it in items],
            )
            for j, it in enumerate(items):
                meta.append(
                    {
                        "index": start + j,
                        "shape_id": it.shape_id,
                        "view": it.view,
                        "category": it.category,
                        "affordance": it.affordance,
                        "question": it.question,
                        "gt_points": int(it.mask.sum()),
                        "pred_points": int((scores[j] >= metrics.threshold).sum()),
                    }
                )
            bar.update(len(items))
    seconds = time.perf_counter() - t0
    result = metrics.compute()
    per = result.per_sample
    records = tuple(
        {**m, **{k: float(per[k][i]) for k in _RECORD_METRICS}} for i, m in enumerate(meta)
    )
    settings = {
        "predictor": predictor_label(predictor),
        "data": str(getattr(dataset, "root", "")) or None,
        "split": getattr(dataset, "split", None),
        "views": list(getattr(dataset, "views", ())) or None,
        "instruction_split": getattr(dataset, "instruction_split", None),
        "style": getattr(dataset, "style", None),
        "batch_size": batch_size,
        "max_items": max_items,
    }
    all_scores = None
    if keep_scores:
        all_scores = np.concatenate(kept) if kept else np.zeros((0, 0), np.float32)
    return SegEvalResult(result, records, settings, seconds, scores=all_scores)


def load_predictor(spec: str, kwargs: dict[str, Any] | None = None) -> BatchPredictor:
    """``FACTORY(**kwargs)`` of ``MODULE:FACTORY`` or ``PATH.py:FACTORY`` (:mod:`affsim.plugins`).

    Raises:
        ValueError: the spec cannot be resolved, or what it makes has neither
            ``predict_batch`` nor ``predict_items``.
    """
    obj = call_factory(spec, kwargs)
    _check_predictor(obj, spec)
    return obj


def _check_predictor(obj: object, what: str) -> None:
    if not any(callable(getattr(obj, m, None)) for m in ("predict_batch", "predict_items")):
        raise ValueError(
            f"{what} gave a {type(obj).__name__}, which has neither predict_batch(points, "
            "instructions) nor predict_items(points, categories, affordances)"
        )


def run_eval_seg(cfg: EvalSegConfig) -> SegEvalResult:
    """Load the checkpoint's (or make the given) predictor, evaluate it, write the JSON.

    Raises:
        FileNotFoundError: the checkpoint or the dataset does not exist.
        ValueError: the dataset has no items for these settings, or the
            predictor cannot be made.
    """
    if cfg.checkpoint is not None and not Path(cfg.checkpoint).exists():
        raise FileNotFoundError(
            f"--checkpoint {cfg.checkpoint} does not exist (a checkpoint folder holds config.json "
            "and model.safetensors, e.g. model/checkpoints/adllm)"
        )
    if not Path(cfg.data).is_dir():
        raise FileNotFoundError(
            f"--data {cfg.data} is not a folder: build a dataset first (affsim dataset build "
            f"--out {cfg.data}) or give the folder of one"
        )
    check_output(cfg)
    dataset = IrasDataset(
        cfg.data,
        cfg.split,
        views=cfg.views,
        instruction_split=cfg.instruction_split,
        style=cfg.style,
    )
    if len(dataset) == 0:
        raise ValueError(
            f"{cfg.data} has no IRAS items in split {cfg.split!r} with views {list(cfg.views)}"
        )
    if cfg.checkpoint is None:
        predictor = cfg.predictor
        if isinstance(predictor, str):
            predictor = load_predictor(predictor, cfg.predictor_kwargs)
        else:
            _check_predictor(predictor, "predictor")
        source = {
            "predictor_spec": cfg.predictor if isinstance(cfg.predictor, str) else None,
            "predictor_kwargs": cfg.predictor_kwargs,
        }
    else:
        # imported here: it pulls in torch and the model, which the CLI's --help must not
        from affsim.model.predictor import AffordancePredictor

        predictor = AffordancePredictor.from_checkpoint(
            cfg.checkpoint, device=cfg.device, batch_size=cfg.batch_size
        )
        source = {"checkpoint": cfg.checkpoint, "device": cfg.device}
    result = evaluate_predictor(
        predictor,
        dataset,
        threshold=cfg.threshold,
        batch_size=cfg.batch_size,
        max_items=cfg.max_items,
    )
    result = replace(result, settings={**source, "name": cfg.name, **result.settings})
    out = write_json(cfg.out_path, result.as_dict())
    return replace(result, out=Path(out))


# ------------------------------------------------------------------ tables


def _pct(x: float) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100.0 * x:.2f}"


def _num(x: float) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.4f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def format_tables(result: SegEvalResult | SegmentationResult, name: str | None = None) -> str:
    """Markdown tables in the layout of the 3D-AffordanceLLM paper (percent, 2 decimals).

    Class level (mIoU^c, Acc^c, mAcc^c), instance level (mIoU^i, mAcc^i,
    mPrec^i, mRec^i, mAP50^i), the soft-score metrics (AP, AUC, aIoU in percent;
    MSE, SIM, MAE as fractions) and per-affordance and per-category tables.

    Args:
        result: an evaluation, or the metrics alone.
        name: the row label (default: the checkpoint stem or the predictor).
    """
    if isinstance(result, SegEvalResult):
        m, settings = result.metrics, result.settings
    else:
        m, settings = result, {}
    if name is None:
        ckpt = settings.get("checkpoint")
        name = settings.get("name") or (
            Path(ckpt).stem if ckpt else str(settings.get("predictor") or "model")
        )
    cl, inst, soft = m.class_level, m.instance_level, m.soft
    head = [f"**{name}**: {m.n_samples} items, threshold {m.threshold:g}"]
    if settings.get("split"):
        views = ",".join(settings.get("views") or [])
        head.append(
            f"split {settings['split']}, views {views}, instructions "
            f"{settings.get('instruction_split')}/{settings.get('style')}"
        )
    parts = [
        "; ".join(head),
        "Class level",
        _table(
            ["Method", "mIoU^c", "Acc^c", "mAcc^c"],
            [[name, _pct(cl.miou), _pct(cl.acc), _pct(cl.macc)]],
        ),
        "Instance level",
        _table(
            ["Method", "mIoU^i", "mAcc^i", "mPrec^i", "mRec^i", "mAP50^i"],
            [[name, *(_pct(v) for v in (inst.miou, inst.macc, inst.mprec, inst.mrec, inst.map50))]],
        ),
        "Soft scores (AP, AUC, aIoU: 3D AffordanceNet; SIM, MAE: LASO)",
        _table(
            ["Method", "AP", "AUC", "aIoU", "MSE", "SIM", "MAE"],
            [
                [
                    name,
                    _pct(soft.ap),
                    _pct(soft.auc),
                    _pct(soft.aiou),
                    _num(soft.mse),
                    _num(soft.sim),
                    _num(soft.mae),
                ]
            ],
        ),
    ]
    present = [(a, r) for a, r in m.per_affordance.items() if r.n > 0]
    absent = [a for a, r in m.per_affordance.items() if r.n == 0]
    parts += [
        "Per affordance (IoU_c pooled over the class's points)",
        _table(
            ["affordance", "n", "IoU", "Acc", "mIoU^i", "mAP50^i", "AP", "AUC", "aIoU", "SIM"],
            [
                [
                    a,
                    str(r.n),
                    *(_pct(v) for v in (r.iou, r.acc, r.miou_i, r.map50_i, r.ap, r.auc, r.aiou)),
                    _num(r.sim),
                ]
                for a, r in present
            ],
        ),
    ]
    if absent:
        parts.append(f"no samples (excluded from the class means): {', '.join(absent)}")
    parts += [
        "Per category",
        _table(
            ["category", "n", "IoU", "mIoU^i", "mAP50^i", "AP", "AUC", "SIM"],
            [
                [
                    c,
                    str(r.n),
                    *(_pct(v) for v in (r.iou, r.miou_i, r.map50_i, r.ap, r.auc)),
                    _num(r.sim),
                ]
                for c, r in m.per_category.items()
            ],
        ),
    ]
    return "\n\n".join(parts)


# ------------------------------------------------------------------ the CLI
# (the arguments are defined in model.commands, which the affsim CLI loads)


def config_from_args(args: argparse.Namespace) -> EvalSegConfig:
    """The EvalSegConfig of parsed ``eval-seg`` arguments."""
    try:
        predictor_kwargs = json.loads(getattr(args, "predictor_kwargs", None) or "{}")
    except json.JSONDecodeError as err:
        raise ValueError(f"--predictor-kwargs is not valid JSON: {err}") from None
    if not isinstance(predictor_kwargs, dict):
        raise ValueError(f"--predictor-kwargs must be a JSON object, got {args.predictor_kwargs!r}")
    return EvalSegConfig(
        checkpoint=args.checkpoint,
        predictor=getattr(args, "predictor", None),
        predictor_kwargs=predictor_kwargs,
        data=args.data,
        split=args.split,
        views=tuple(v for v in args.views.split(",") if v),
        instruction_split=args.instruction_split,
        style=args.style,
        threshold=args.threshold,
        batch_size=args.batch_size,
        max_items=args.max_items,
        out=args.out,
        device=args.device,
        overwrite=bool(getattr(args, "overwrite", False)),
    )


def main_from_args(args: argparse.Namespace) -> str:
    """Run ``affsim eval-seg``; returns what to print."""
    result = run_eval_seg(config_from_args(args))
    return f"{format_tables(result)}\n\nwrote {result.out}"
