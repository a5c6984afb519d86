"""Query speed of the trained defaults: one question about one 4096-point cloud.

Run: ``python -m affsim.benchmarks.query [--repeats 10] [--threads 1 2]``.

The cloud is a sensor-like partial view of a procedural Mug (the envs'
default of 4096 points); each predictor answers one question per call
(``predict``: farthest-point sampling to the training resolution, the forward
pass with the forced answer, scores carried back to every point).  Times are
the median of ``repeats`` calls after two warm-ups; the load average is
recorded because other processes on a 2-core machine inflate them.  The bar
of issue 13 is 0.3 s for the default 3D-ADLLM on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from affsim.benchmarks.results import update_section

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINTS = ROOT / "model" / "checkpoints"
QUESTION = "I'm thirsty: where should I hold this mug so I don't burn my fingers?"


@dataclass(frozen=True)
class QueryBenchConfig:
    repeats: int = 10  # timed calls per setting (median reported)
    threads: tuple[int, ...] = (1, 2)  # torch intra-op thread counts
    points: int = 4096  # points in the queried cloud
    checkpoints: str = str(CHECKPOINTS)
    results: bool = True  # write the RESULTS.md section

    def __post_init__(self) -> None:
        if self.repeats < 1 or self.points < 16 or not self.threads:
            raise ValueError(
                f"need repeats >= 1, points >= 16 and threads, got {self.repeats}, {self.points}, {self.threads}"
            )


def query_cloud(n: int) -> np.ndarray:
    """(n, 3) float32: a Mug's surface seen from one side (hidden points removed)."""
    from affsim.objects import make_object
    from affsim.pointcloud import hidden_point_removal

    obj = make_object("Mug", seed=3)
    dense = obj.sample_points(4 * n, np.random.default_rng(0)).xyz
    eye = dense.mean(0) + np.array([0.6, -0.4, 0.4])
    visible = dense[hidden_point_removal(dense, eye)]
    idx = np.random.default_rng(1).choice(len(visible), size=n, replace=len(visible) < n)
    return visible[idx].astype(np.float32)


def time_predictor(predictor, cloud: np.ndarray, repeats: int) -> float:
    """Median seconds of ``predictor.predict(cloud, QUESTION)``."""
    for _ in range(2):
        predictor.predict(cloud, QUESTION)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        predictor.predict(cloud, QUESTION)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run(cfg: QueryBenchConfig) -> list[dict]:
    from affsim.model.predictor import AffordancePredictor

    cloud = query_cloud(cfg.points)
    rows = []
    for name, folder in (("3D-ADLLM", "adllm"), ("OpenAD (DGCNN)", "openad")):
        path = Path(cfg.checkpoints) / folder
        if not (path / "config.json").exists():
            continue
        predictor = AffordancePredictor.from_checkpoint(path)
        for t in cfg.threads:
            torch.set_num_threads(t)
            load = os.getloadavg()[0]
            s = time_predictor(predictor, cloud, cfg.repeats)
            rows.append({"model": name, "threads": t, "seconds": s, "load": load})
            print(f"{name}: {s:.3f} s with {t} thread(s), load {load:.2f}", flush=True)
    if cfg.results and rows:
        body = (
            f"One question about one {cfg.points}-point partial view of a Mug "
            "(`predict`: FPS to the training resolution, forward pass, scores back to "
            f"every point), median of {cfg.repeats} calls after 2 warm-ups.\n\n"
            "| model | torch threads | seconds per query | load average at start |\n"
            "|---|---|---|---|\n"
            + "".join(
                f"| {r['model']} | {r['threads']} | {r['seconds']:.3f} | {r['load']:.2f} |\n"
                for r in rows
            )
        )
        update_section(
            "query-speed",
            "Query speed of the trained defaults",
            "python -m affsim.benchmarks.query " + f"--repeats {cfg.repeats}",
            body,
        )
    return rows


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=QueryBenchConfig.repeats)
    p.add_argument("--threads", type=int, nargs="+", default=list(QueryBenchConfig.threads))
    p.add_argument("--points", type=int, default=QueryBenchConfig.points)
    p.add_argument("--checkpoints", default=QueryBenchConfig.checkpoints)
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    run(
        QueryBenchConfig(
            repeats=a.repeats,
            threads=tuple(a.threads),
            points=a.points,
            checkpoints=a.checkpoints,
            results=not a.no_results,
        )
    )


if __name__ == "__main__":
    main()
