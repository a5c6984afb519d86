"""RL baselines: PPO with a small PointNet on Touch-v0 and GraspControl-v0, vs a random policy.

Run: ``python -m affsim.benchmarks.rl [--seed 0] [--touch-steps 1024] [--grasp-steps 10240]``
(20 minutes measured on the 2 cores while other work loaded them; budgets are
env steps).

Three runs, each PPO (stable-baselines3) trained for a fixed budget of env
steps on ``n_envs`` spawned worker processes (the machine's 2 cores; torch
uses one thread in the learner):

* ``touch``: ``affsim/Touch-v0`` (one probe stroke per episode, points only);
* ``grasp``: ``affsim/GraspControl-v0`` without per-point scores (points and
  gripper state: nothing says where the region is);
* ``grasp_gt``: the same with ``scores="gt"``, the ground-truth region as a
  per-point channel (what a perfect affordance model would give).

The policy's features are a PointNet (shared per-point MLP, max pooling, plus
a score-weighted mean pooling when scores are observed) over the points in
the episode's workspace frame (and relative to the tool centre point when
there is a gripper), concatenated with the gripper state.  The instruction is
not read: with scores the region arrives through the scores channel.

Success is evaluated ``evals`` times during training (and before it) on the
same ``eval_episodes`` episodes of the *val* objects (``reset(seed=10_000 +
i)``), with deterministic actions; the random line is uniform actions in the
Box on the same episodes.  Budgets are env steps, not seconds, so a run is
deterministic given ``--seed``.  Writes ``reports/rl/curves.{png,json}`` and
the ``rl`` section of ``benchmarks/RESULTS.md``, with the control env's
steps/s in one process and in ``AsyncVectorEnv(2)``.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, replace
from pathlib import Path

import torch

from affsim.benchmarks.results import update_section
from affsim.benchmarks.rl.config import (
    CONTROL_ID,
    ENV_KWARGS,
    EVAL_SEED,
    RUNS,
    PPOSettings,
    RLConfig,
    Run,
)
from affsim.benchmarks.rl.policy import REL_SCALE, PointNetExtractor
from affsim.benchmarks.rl.report import RLResult, command, plot, report
from affsim.benchmarks.rl.throughput import throughput
from affsim.benchmarks.rl.training import Curve, evaluate, make_env, make_train_env, train
from affsim.io import write_json

__all__ = [
    "CONTROL_ID",
    "ENV_KWARGS",
    "EVAL_SEED",
    "REL_SCALE",
    "RUNS",
    "Curve",
    "PPOSettings",
    "PointNetExtractor",
    "RLConfig",
    "RLResult",
    "Run",
    "command",
    "evaluate",
    "main",
    "make_env",
    "make_train_env",
    "plot",
    "report",
    "run",
    "throughput",
    "train",
]


def run(cfg: RLConfig) -> RLResult:
    """Measure the control env's throughput, train every run, write the curves and RESULTS."""
    torch.set_num_threads(cfg.threads)
    tp = throughput(cfg.env_kwargs(), cfg.throughput_steps, cfg.seed, progress=cfg.progress)
    curves = {name: train(RUNS[name], cfg) for name in cfg.runs}
    out = Path(cfg.out)
    result = RLResult(cfg, curves, tp, [])
    result.files.append(str(plot(curves, out / "curves.png")))
    data = {
        "config": asdict(cfg),
        "env_kwargs": cfg.env_kwargs(),
        "throughput": tp,
        "runs": {k: asdict(c) for k, c in curves.items()},
    }
    result.files.append(str(write_json(out / "curves.json", data)))
    body = report(result)
    if cfg.results:
        title = "Policy learning: PPO baselines on Touch-v0 and GraspControl-v0"
        update_section("rl", title, command(cfg), body, path=Path(cfg.results))
    print(body)
    return result


def main(argv: list[str] | None = None) -> RLResult:
    p = argparse.ArgumentParser(prog="python -m affsim.benchmarks.rl", description=__doc__.splitlines()[0])
    d = RLConfig()
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument(
        "--touch-steps", type=int, default=d.touch_steps, help="training budget, env steps"
    )
    p.add_argument(
        "--grasp-steps",
        type=int,
        default=d.grasp_steps,
        help="training budget per GraspControl run, env steps",
    )
    p.add_argument("--evals", type=int, default=d.evals, help="success evaluations during training")
    p.add_argument("--runs", default=",".join(d.runs), help=f"comma list of {list(RUNS)}")
    p.add_argument("--out", default=d.out)
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    cfg = replace(
        d,
        seed=a.seed,
        touch_steps=a.touch_steps,
        grasp_steps=a.grasp_steps,
        evals=a.evals,
        runs=tuple(r for r in a.runs.split(",") if r),
        out=a.out,
        progress=not a.no_progress,
    )
    return run(cfg)
