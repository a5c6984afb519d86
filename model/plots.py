"""PNG plots of a training run's metrics log."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from affsim.io import atomic_path

LOSS_KEYS = ("loss", "mask", "text", "affordance", "dense", "dense_extra", "labels", "question")
VAL_KEYS = (
    "val_miou_c",
    "val_miou_i",
    "val_dense_miou_c",
    "val_dense_miou_i",
    "val_swapped_miou_i",
    "val_overlap",
    "val_overlap_gt",
)


def plot_metrics(rows: list[dict], out_dir: str | Path) -> list[Path]:
    """Write ``loss.png`` (training losses) and ``val.png`` (validation IoUs and
    the question-sensitivity overlaps).

    Args:
        rows: metrics log lines, each with a ``step``.
        out_dir: folder for the PNGs.

    Returns:
        The paths written (a plot with nothing to show is skipped).
    """
    out_dir = Path(out_dir)
    written = []
    for name, keys, ylabel in (
        ("loss.png", LOSS_KEYS, "training loss"),
        ("val.png", VAL_KEYS, "validation mIoU / mask overlap"),
    ):
        series = {k: [(r["step"], r[k]) for r in rows if k in r and r[k] is not None] for k in keys}
        series = {k: v for k, v in series.items() if v}
        if not series:
            continue
        fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
        for k, pts in series.items():
            ax.plot(*zip(*pts, strict=True), label=k, marker="o" if name == "val.png" else None)
        ax.set_xlabel("step")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        with atomic_path(out_dir / name) as tmp:
            fig.savefig(tmp, format="png")
        plt.close(fig)
        written.append(out_dir / name)
    return written
