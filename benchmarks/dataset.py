"""Dataset build rate (shapes/s, full and partial views) and size on disk.

Run: ``python -m affsim.benchmarks.dataset [--shapes-per-category N]``.  Builds the
same shapes twice into temporary folders, once with full views only and once
with full + 4 partial views, in one process, and reports shapes per second
and megabytes per 1,000 shapes.
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import dataclass
from pathlib import Path

from affsim import vocab
from affsim.benchmarks.results import update_section
from affsim.dataset.build import BuildConfig, build


@dataclass(frozen=True)
class DatasetBenchRow:
    views: str
    shapes: int
    seconds: float
    shapes_per_s: float
    mb_per_1000: float


def _size(root: Path) -> int:
    return sum(p.stat().st_size for p in root.rglob("*") if p.is_file())


def run(shapes_per_category: int, workers: int = 1) -> list[DatasetBenchRow]:
    rows = []
    for views in (("full",), ("full", "partial")):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = BuildConfig(
                out=tmp, shapes_per_category=shapes_per_category, views=views, workers=workers
            )
            res = build(cfg)
            n = sum(res.manifest["shapes_per_split"].values())
            rows.append(
                DatasetBenchRow(
                    "+".join(views),
                    n,
                    res.seconds,
                    n / res.seconds,
                    _size(Path(tmp)) / n * 1000 / 1e6,
                )
            )
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--shapes-per-category", type=int, default=4)
    p.add_argument("--workers", type=int, default=1)
    a = p.parse_args()
    rows = run(a.shapes_per_category, a.workers)
    lines = [
        f"All {len(vocab.CATEGORIES)} categories x {a.shapes_per_category} shapes, 2048 points per cloud, "
        f"{a.workers} worker process(es); partial = 4 views with hidden-point removal.",
        "",
        "| views | shapes | seconds | shapes/s | MB per 1,000 shapes |",
        "|---|---:|---:|---:|---:|",
    ]
    lines += [
        f"| {r.views} | {r.shapes} | {r.seconds:.1f} | {r.shapes_per_s:.2f} | {r.mb_per_1000:.0f} |"
        for r in rows
    ]
    md = "\n".join(lines)
    print(md)
    cmd = f"python -m affsim.benchmarks.dataset --shapes-per-category {a.shapes_per_category} --workers {a.workers}"
    update_section("dataset", "Dataset build rate and size on disk", cmd, md)


if __name__ == "__main__":
    main()
