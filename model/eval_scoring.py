"""Score every item of an IRAS split with a predictor and compute its segmentation metrics.

Every item (one per shape, view and affordance, with its fixed evaluation
question) is scored in dataset order, in batches, by anything with
``predict_batch(points (B, N, 3), instructions) -> (B, N)`` scores in [0, 1]
(the envs ``Predictor`` protocol, duck-typed: model/ never imports envs).
Informed references (:mod:`affsim.model.priors`: they have ``predict_items``) get
each item's ground-truth category and affordance instead of its question
(:func:`predict_items`).  :mod:`affsim.model.metrics` turns the scores into
class-level, instance-level and soft-score metrics, and each item gets a record.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from tqdm import tqdm

from affsim.checks import check_scores
from affsim.dataset.reader import IrasDataset, IrasItem
from affsim.io import jsonable
from affsim.model.metrics import DEFAULT_THRESHOLD, SegmentationMetrics, SegmentationResult
from affsim.plugins import predictor_label


class BatchPredictor(Protocol):
    """What :func:`evaluate_predictor` needs of a model (envs' Predictor has it)."""

    def predict_batch(self, points: np.ndarray, instructions: Sequence[str]) -> np.ndarray:
        """(B, N, 3) float32 clouds and B questions -> (B, N) float32 scores in [0, 1]."""
        ...


@dataclass(frozen=True)
class SegEvalResult:
    """A finished segmentation evaluation.

    Attributes:
        metrics: every metric (:class:`affsim.model.metrics.SegmentationResult`).
        records: one dict per item, in dataset order: index, shape_id, view,
            category, affordance, question and the item's own metrics.
        settings: what was evaluated (dataset, split, views, threshold, predictor, ...).
        seconds: wall time of the evaluation loop.
        out: the JSON written (``None`` until
            :func:`affsim.model.evaluation.run_eval_seg` writes it).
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
