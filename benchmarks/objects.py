"""Object library throughput: objects built and sampled (2048 points) per second.

Run: ``python -m affsim.benchmarks.objects [--seeds N]``.  Each object is built from
scratch (``make_object``) and sampled once; build and sample times are
reported separately and together, per category.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from affsim import vocab
from affsim.benchmarks.results import update_section
from affsim.objects import make_object


@dataclass(frozen=True)
class ObjectsBenchConfig:
    seeds: int = 10  # objects per category
    points: int = 2048  # points sampled per object


@dataclass(frozen=True)
class CategoryTiming:
    category: str
    build_ms: float  # mean per object
    sample_ms: float  # mean per object (first sample: includes hidden-face culling)
    objects_per_s: float  # built and sampled
    parts: float  # mean part count
    pieces: float  # mean convex piece count


def run(cfg: ObjectsBenchConfig) -> list[CategoryTiming]:
    rows = []
    for cat in tqdm(vocab.CATEGORIES, desc="categories"):
        build, sample, parts, pieces = [], [], [], []
        for seed in range(cfg.seeds):
            t0 = time.perf_counter()
            obj = make_object(cat, seed)
            t1 = time.perf_counter()
            obj.sample_points(cfg.points, np.random.default_rng(seed))
            t2 = time.perf_counter()
            build.append(t1 - t0)
            sample.append(t2 - t1)
            parts.append(len(obj.parts))
            pieces.append(len(obj.pieces))
        total = np.sum(build) + np.sum(sample)
        rows.append(
            CategoryTiming(
                cat,
                1e3 * float(np.mean(build)),
                1e3 * float(np.mean(sample)),
                cfg.seeds / float(total),
                float(np.mean(parts)),
                float(np.mean(pieces)),
            )
        )
    return rows


def to_markdown(rows: list[CategoryTiming], cfg: ObjectsBenchConfig) -> str:
    lines = [
        f"{cfg.seeds} seeds per category, {cfg.points} points each; one process.",
        "",
        "| category | build ms | sample ms | objects/s (build + sample) | parts | convex pieces |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.category} | {r.build_ms:.0f} | {r.sample_ms:.0f} | {r.objects_per_s:.2f} | {r.parts:.1f} | {r.pieces:.0f} |"
        )
    total = sum(cfg.seeds for _ in rows) / sum(cfg.seeds / r.objects_per_s for r in rows)
    lines.append(f"| **all** | | | **{total:.2f}** | | |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10)
    args = p.parse_args()
    cfg = ObjectsBenchConfig(seeds=args.seeds)
    rows = run(cfg)
    md = to_markdown(rows, cfg)
    print(md)
    update_section(
        "objects",
        "Object library: objects built and sampled per second",
        f"python -m affsim.benchmarks.objects --seeds {cfg.seeds}",
        md,
    )


if __name__ == "__main__":
    main()
