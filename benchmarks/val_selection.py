"""Choose between checkpoints on procedural *val* shapes only.

Run: ``python -m affsim.benchmarks.val_selection CKPT [CKPT ...]``.  Each
checkpoint is scored on ``--items`` evenly spaced val items in four settings
(closed-set and open-set questions, full and partial views), mIoU^c at
threshold 0.5, and the mean of the four.  The test split and the real shapes
take no part: selecting on them would make their figures optimistic.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from affsim.benchmarks.references import recorded_training_data
from affsim.benchmarks.results import update_section
from affsim.dataset.reader import IrasDataset
from affsim.model.data import evenly_spaced
from affsim.model.eval_scoring import evaluate_predictor
from affsim.model.predictor import AffordancePredictor

SETTINGS = (("closed", "full"), ("closed", "partial"), ("open", "full"), ("open", "partial"))


def score(checkpoint: str | Path, data: str | Path, items: int) -> list[float]:
    """mIoU^c (percent) of one checkpoint in each of :data:`SETTINGS`."""
    predictor = AffordancePredictor.from_checkpoint(checkpoint)
    row = []
    for questions, view in SETTINGS:
        ds = IrasDataset(data, "val", views=(view,), instruction_split=questions)
        picked = [ds[i] for i in evenly_spaced(len(ds), items)]
        result = evaluate_predictor(predictor, picked, progress=False)
        row.append(100 * result.metrics.class_level.miou)
    return row


def to_markdown(rows: dict[str, list[float]], items: int) -> str:
    head = " | ".join(f"{q} {v}" for q, v in SETTINGS)
    lines = [f"| checkpoint | {head} | mean |", "|---" * (len(SETTINGS) + 2) + "|"]
    for name, row in rows.items():
        cells = " | ".join(f"{x:.1f}" for x in row)
        lines.append(f"| {name} | {cells} | {sum(row) / len(row):.1f} |")
    lines += [
        "",
        f"mIoU^c in percent, {items} evenly spaced items of the val split per setting, "
        "threshold 0.5; the test split and the real shapes take no part.",
    ]
    return "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(
        prog="python -m affsim.benchmarks.val_selection", description=__doc__.split("\n")[0]
    )
    p.add_argument("checkpoints", nargs="+", help="checkpoint folders (a run's checkpoint/)")
    p.add_argument(
        "--data",
        default=None,
        help="the training dataset, whose val split is scored (default: the one the "
        "default 3D-ADLLM's checkpoint records, if it is here)",
    )
    p.add_argument("--items", type=int, default=192, help="val items per setting (default 192)")
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    if a.items < 1:
        p.error(f"--items must be >= 1, got {a.items}")
    data = a.data or recorded_training_data()
    if data is None:
        p.error("the default checkpoint's training dataset is not here: pass --data DIR")
    rows = {}
    for ck in a.checkpoints:
        rows[str(ck)] = score(ck, data, a.items)
        print(str(ck), " ".join(f"{x:.1f}" for x in rows[str(ck)]), flush=True)
    md = to_markdown(rows, a.items)
    if not a.no_results:
        command = "python -m affsim.benchmarks.val_selection " + " ".join(a.checkpoints)
        update_section("val-selection", "Checkpoint selection on val shapes", command, md)
    print(md)


if __name__ == "__main__":
    main()
