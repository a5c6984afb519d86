"""Markdown tables of a segmentation evaluation in the layout of the 3D-AffordanceLLM paper."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from affsim.model.eval_scoring import SegEvalResult
from affsim.model.metrics import SegmentationResult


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
