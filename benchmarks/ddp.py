"""affsim train under torchrun: steps/s of one process against two, and their loss curves.

Run: ``python -m affsim.benchmarks.ddp [--steps 20] [--results PATH | --no-results]``.

ROPS (the default Point Transformer, 1024 points, 8 clouds a step with 2
parts each, augmentation on) on a small procedural dataset built into a
temporary folder, the same global batch in every mode: ``1 process`` (torch
threads = this machine's cores), ``1 process, 1 thread`` (for reference) and
``torchrun 2`` (``torchrun --standalone --nproc-per-node 2 -m affsim.cli
train``: each process takes half of every step's batch, with cores / 2
threads).  Each run is ``affsim train`` as a user starts it; steps/s is read
off its metrics.jsonl (``wall_s``), first step left out (DDP's set-up, the
first graph), validation and saving outside the span.  The loss curves are
compared with the first mode's; ROPS is a configuration that
affsim.model.train_dist keeps exact up to rounding.  Also timed: building a
step's whole batch, which every rank does (the price of identical draws).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from affsim.benchmarks.results import RESULTS, update_section

CATEGORIES = ("Mug", "Knife", "Bottle", "Bowl")


def cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def build_data(folder: Path, points: int) -> Path:
    """Four categories, 4 shapes each, full views only."""
    from affsim.dataset.build import BuildConfig, build

    cfg = BuildConfig(
        out=str(folder),
        shapes_per_category=4,
        categories=CATEGORIES,
        views=("full",),
        n_points=points,
        n_views=1,
    )
    build(cfg, progress=False)
    return folder


def train_args(data: Path, out: Path, steps: int, batch: int, points: int) -> list[str]:
    """``affsim train`` arguments of the benchmarked run (threads apart)."""
    return [
        "train",
        *("--data", str(data), "--out", str(out), "--stage", "rops", "--views", "full"),
        *("--steps", str(steps), "--batch-size", str(batch), "--prompts-per-cloud", "2"),
        *("--points", str(points), "--warmup-steps", "2", "--log-every", "1"),
        *("--eval-every", "0", "--save-every", str(steps), "--val-items", "8"),
    ]


def modes() -> list[tuple[str, int, int]]:
    """(name, processes, threads per process; 0: train_dist's share of the cores)."""
    return [("1 process", 1, cores()), ("1 process, 1 thread", 1, 1), ("torchrun 2", 2, 0)]


def run_mode(args: list[str], procs: int, threads: int) -> list[dict]:
    """Train once; the metric rows of the run."""
    cli = [*args, "--threads", str(threads)]
    if procs == 1:
        cmd = [sys.executable, "-m", "affsim.cli", *cli]
    else:
        run = [sys.executable, "-m", "torch.distributed.run", "--standalone"]
        cmd = [*run, "--nproc-per-node", str(procs), "-m", "affsim.cli", *cli]
    env = {**os.environ, "HF_HUB_OFFLINE": "1"}
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-3000:]}")
    out = Path(args[args.index("--out") + 1])
    lines = (out / "metrics.jsonl").read_text().splitlines()
    return [json.loads(x) for x in lines if '"loss"' in x]


def steps_per_second(rows: list[dict]) -> float:
    """Steps after the first, over their wall time."""
    span = rows[-1]["wall_s"] - rows[0]["wall_s"]
    return (rows[-1]["step"] - rows[0]["step"]) / span


def batch_seconds(data: Path, steps: int, batch: int, points: int) -> float:
    """Seconds to build one step's whole batch (what each rank does)."""
    from affsim.model.augment import AugmentConfig
    from affsim.model.train_batches import training_batch, training_datasets
    from affsim.model.train_config import TrainConfig

    cfg = TrainConfig(
        data=str(data),
        out="unused",
        stage="rops",
        views=("full",),
        batch_size=batch,
        prompts_per_cloud=2,
        points=points,
    )
    train, _ = training_datasets(cfg)
    groups = train.cloud_groups()
    t = time.perf_counter()
    for step in range(steps):
        training_batch(cfg, train, groups, step, AugmentConfig())
    return (time.perf_counter() - t) / steps


def measure(root: Path, steps: int, batch: int, points: int) -> dict:
    """Steps/s and the loss curve's largest difference from the first mode, per mode."""
    data = build_data(root / "data", points)
    out: dict = {"modes": {}, "batch_s": batch_seconds(data, steps, batch, points)}
    first = None
    for name, procs, threads in modes():
        args = train_args(
            data, root / name.replace(" ", "_").replace(",", ""), steps, batch, points
        )
        rows = run_mode(args, procs, threads)
        losses = [r["loss"] for r in rows]
        first = first or losses
        diff = [abs(a - b) for a, b in zip(first, losses, strict=True)]
        out["modes"][name] = {
            "steps_per_s": steps_per_second(rows),
            "loss_diff_1": diff[0],
            "loss_diff_5": max(diff[:5]),
            "loss_diff": max(diff),
        }
        print(f"{name}: {out['modes'][name]['steps_per_s']:.3f} steps/s, loss diff {max(diff):.2e}")
    return out


def report(steps: int, batch: int, points: int, res: dict, load: float) -> str:
    m = res["modes"]
    base = m["1 process"]["steps_per_s"]
    lines = [
        "| mode | steps/s | vs 1 process | loss vs 1 process: step 1 | steps 1-5 | all steps |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, r in m.items():
        lines.append(
            f"| {name} | {r['steps_per_s']:.3f} | {r['steps_per_s'] / base:.2f}x | "
            f"{r['loss_diff_1']:.1e} | {r['loss_diff_5']:.1e} | {r['loss_diff']:.1e} |"
        )
    step_s = 1.0 / m["torchrun 2"]["steps_per_s"]
    return (
        f"ROPS, default Point Transformer, {points} points, {batch} clouds x 2 parts a step, "
        f"{steps} steps ({CATEGORIES}, 4 shapes each); steps/s over steps 2..{steps}; load "
        f"average at the start {load:.2f} ({cores()} cores).  Building a step's whole batch "
        f"(every rank does) takes {res['batch_s'] * 1000:.1f} ms, "
        f"{100 * res['batch_s'] / step_s:.1f}% of a torchrun 2 step.  Loss: the largest absolute "
        "difference of the logged loss from the 1 process curve (the one thread run shows "
        "what another summation order alone does over the run).\n\n" + "\n".join(lines)
    )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=20, help="optimiser steps per mode")
    p.add_argument("--batch-size", type=int, default=8, help="clouds a step (even)")
    p.add_argument("--points", type=int, default=1024, help="points per cloud")
    p.add_argument("--results", type=Path, default=RESULTS, help="the RESULTS.md to update")
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    if a.steps < 3:
        p.error(f"--steps must be >= 3, got {a.steps}")
    if a.batch_size < 2 or a.batch_size % 2:
        p.error(f"--batch-size must be even (2 processes share it), got {a.batch_size}")
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        res = measure(Path(tmp), a.steps, a.batch_size, a.points)
    body = report(a.steps, a.batch_size, a.points, res, load)
    print(body)
    if not a.no_results:
        command = (
            f"python -m affsim.benchmarks.ddp --steps {a.steps} --batch-size {a.batch_size} "
            f"--points {a.points}"
        )
        update_section(
            "ddp", "Training under torchrun: 1 process against 2", command, body, a.results
        )


if __name__ == "__main__":
    main()
