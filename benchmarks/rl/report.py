"""What a run of the RL benchmark measured, as a plot and a RESULTS.md section."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from affsim.benchmarks.rl.config import CONTROL_ID, EVAL_SEED, RLConfig
from affsim.benchmarks.rl.training import Curve
from affsim.io import atomic_path
from affsim.sim.scoring import wilson_interval


@dataclass
class RLResult:
    """What a run of the benchmark measured."""

    config: RLConfig
    curves: dict[str, Curve]
    throughput: dict[str, float]
    files: list[str]


def plot(curves: dict[str, Curve], path: Path) -> Path:
    """Success vs env steps, one panel per run, the random policy dashed (PNG, atomic)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(curves), figsize=(4.2 * len(curves), 3.4), squeeze=False)
    for ax, c in zip(axes[0], curves.values(), strict=True):
        rates = np.array(c.successes) / c.episodes
        ci = np.array([wilson_interval(s, c.episodes) for s in c.successes])
        ax.fill_between(c.steps, ci[:, 0], ci[:, 1], alpha=0.2, color="C0")
        ax.plot(c.steps, rates, "o-", color="C0", label="PPO (deterministic)")
        ax.axhline(c.random_successes / c.episodes, ls="--", color="C3", label="random")
        ax.set_title(c.label, fontsize=10)
        ax.set_xlabel("env steps")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate (val objects)")
    axes[0][0].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path


def command(cfg: RLConfig) -> str:
    default = RLConfig()
    args = [
        f"--seed {cfg.seed}",
        f"--touch-steps {cfg.touch_steps}",
        f"--grasp-steps {cfg.grasp_steps}",
    ]
    if cfg.evals != default.evals:
        args.append(f"--evals {cfg.evals}")
    if cfg.runs != default.runs:
        args.append(f"--runs {','.join(cfg.runs)}")
    return "python -m affsim.benchmarks.rl " + " ".join(args)


def _rate(s: int, n: int) -> str:
    lo, hi = wilson_interval(s, n)
    return f"{s}/{n} ({lo:.2f}-{hi:.2f})"


def report(result: RLResult) -> str:
    """The RESULTS.md body."""
    cfg, tp = result.config, result.throughput
    lines = [
        f"PPO (stable-baselines3, MultiInputPolicy with the PointNet extractor of `benchmarks/rl/policy.py`) on {cfg.n_envs} spawned env processes, "
        f"torch on {cfg.threads} thread; env kwargs {cfg.env_kwargs()} (train objects for training, val objects for evaluation); "
        f"success of the deterministic policy on the same val episodes (`reset(seed={EVAL_SEED} + i)`) before, during and after training; "
        f"random = uniform actions in the Box on those episodes. Mean return: GraspControl's dense terms plus its success bonus (Touch: success). "
        f"Curves: `{Path(cfg.out) / 'curves.png'}`, numbers: `{Path(cfg.out) / 'curves.json'}`.",
        "",
        f"Control-env throughput (`{CONTROL_ID}`, scores=gt, random actions, cached scenes, resets included, {cfg.throughput_steps} timed steps each; "
        f"the machine's 1-minute load average when each started: {tp['load_one']:.1f} and {tp['load_async']:.1f}, "
        "so other processes' load is in these figures):",
        "",
        f"| 1 process (steps/s) | AsyncVectorEnv({tp['workers']}) (steps/s) | ratio |",
        "|---:|---:|---:|",
        f"| {tp['one_process']:.1f} | {tp['async']:.1f} | {tp['ratio']:.2f}x |",
        "",
        "| run | env | scores | trained (env steps) | wall (s) | PPO success, final (95% CI) | random (95% CI) | PPO mean return | random mean return | successes at steps |",
        "|---|---|---|---:|---:|---|---|---:|---:|---|",
    ]
    for c in result.curves.values():
        curve = ", ".join(f"{s}: {n}" for s, n in zip(c.steps, c.successes, strict=True))
        lines.append(
            f"| {c.name} | {c.env_id} | {c.kwargs.get('scores', 'n/a')} | {c.steps[-1]} | {c.train_seconds:.0f} | "
            f"{_rate(c.successes[-1], c.episodes)} | {_rate(c.random_successes, c.episodes)} | "
            f"{c.returns[-1]:.2f} | {c.random_return:.2f} | {curve} |"
        )
    return "\n".join(lines)
