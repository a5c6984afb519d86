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
import hashlib
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv
from torch import nn
from tqdm import tqdm

from affsim import envs
from affsim.benchmarks.results import RESULTS, update_section
from affsim.envs.actions import WORKSPACE_MARGIN, WORKSPACE_SCALE
from affsim.envs.grasp_control import GRIPPER_KEYS
from affsim.envs.wrappers import EncodeInstruction
from affsim.io import atomic_path, write_json
from affsim.sim.scoring import wilson_interval

CONTROL_ID = "affsim/GraspControl-v0"
# Small, cached episodes: two categories with both tasks, few objects per split
# (RLConfig.objects_per_split, all kept compiled), one camera, 512 points.  Training uses the train objects,
# evaluation the val objects.
ENV_KWARGS: dict[str, Any] = {
    "categories": ["Mug", "Knife"],
    "max_cached_scenes": 16,
    "n_points": 512,
    "n_cameras": 1,
}
EVAL_SEED = 10_000  # evaluation episode i is reset(seed=EVAL_SEED + i)
REL_SCALE = 0.1  # m: points relative to the TCP are divided by this (unit ~ a hand's reach)


@dataclass(frozen=True)
class Run:
    """One trained policy: an env, its extra kwargs and PPO's rollout settings."""

    name: str
    env_id: str
    kwargs: dict[str, Any]
    label: str
    n_steps: int  # rollout steps per env between updates
    batch_size: int
    gamma: float


RUNS: dict[str, Run] = {
    # One-step episodes: gamma is irrelevant, short rollouts update often.
    "touch": Run("touch", "affsim/Touch-v0", {}, "Touch-v0 (points)", 32, 32, 0.99),
    "grasp": Run(
        "grasp", CONTROL_ID, {"scores": "none"}, "GraspControl-v0, no scores", 128, 64, 0.98
    ),
    "grasp_gt": Run(
        "grasp_gt", CONTROL_ID, {"scores": "gt"}, "GraspControl-v0, scores=gt", 128, 64, 0.98
    ),
}


@dataclass(frozen=True)
class RLConfig:
    """``python -m affsim.benchmarks.rl``."""

    seed: int = 0  # seeds PPO (torch, numpy), the training envs and the random policy
    touch_steps: int = 1024  # env steps (= episodes) of training on Touch-v0
    grasp_steps: int = 10240  # env steps of training on GraspControl-v0, per run
    evals: int = 4  # success evaluations during training (plus one before it)
    touch_eval_episodes: int = 50  # evaluation episodes (val objects), Touch-v0
    grasp_eval_episodes: int = 20  # evaluation episodes (val objects), GraspControl-v0
    n_envs: int = 2  # training env processes (1: in this process)
    objects_per_split: int = 8  # objects per category in each split (all kept compiled)
    throughput_steps: int = 500  # timed control-env steps per throughput measurement
    runs: tuple[str, ...] = tuple(RUNS)  # which runs, of RUNS
    threads: int = 1  # torch threads of the learner (fixed: results do not depend on the machine)
    out: str = "reports/rl"  # curves.png and curves.json go here
    results: str = str(RESULTS)  # the RESULTS.md to update ("" : none)
    progress: bool = True  # tqdm bars

    def __post_init__(self) -> None:
        for name in (
            "touch_steps",
            "grasp_steps",
            "evals",
            "n_envs",
            "threads",
            "objects_per_split",
        ):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        for name in ("touch_eval_episodes", "grasp_eval_episodes", "throughput_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        object.__setattr__(self, "runs", tuple(self.runs))
        bad = [r for r in self.runs if r not in RUNS]
        if bad or not self.runs:
            raise ValueError(f"runs must be some of {list(RUNS)}, got {list(self.runs)!r}")

    def env_kwargs(self) -> dict[str, Any]:
        """The kwargs shared by every env of the benchmark."""
        return {**ENV_KWARGS, "objects_per_split": self.objects_per_split}

    def budget(self, run: Run) -> int:
        return self.touch_steps if run.env_id != CONTROL_ID else self.grasp_steps

    def eval_episodes(self, run: Run) -> int:
        return self.touch_eval_episodes if run.env_id != CONTROL_ID else self.grasp_eval_episodes


@dataclass
class Curve:
    """Success of one run against env steps, and the random policy's on the same episodes."""

    name: str
    label: str
    env_id: str
    kwargs: dict[str, Any]
    budget: int
    episodes: int
    steps: list[int] = field(default_factory=list)
    successes: list[int] = field(default_factory=list)
    returns: list[float] = field(default_factory=list)  # mean episode return at each evaluation
    random_successes: int = 0
    random_return: float = 0.0
    train_seconds: float = 0.0
    policy_digest: str = ""  # SHA-256 (first 16 hex) of the trained policy's parameters


@dataclass
class RLResult:
    """What a run of the benchmark measured."""

    config: RLConfig
    curves: dict[str, Curve]
    throughput: dict[str, float]
    files: list[str]


# ---------------------------------------------------------------- the policy


class PointNetExtractor(BaseFeaturesExtractor):
    """PointNet features of an affsim observation: points [+ scores] [+ gripper state].

    Per point: its position in the episode's workspace frame (the cloud's box
    grown as in :class:`affsim.envs.actions.Workspace`, so it matches the action
    coordinates of Touch-v0), with a gripper also its offset from the TCP
    (``/ REL_SCALE``), with scores also its score.  A shared MLP, then max
    pooling (and, with scores, a score-weighted mean: the region's own
    summary), then the gripper state (TCP in workspace frame, approach,
    closing axis, opening / 8 cm).

    Args:
        observation_space: the (EncodeInstruction-wrapped) Dict space.
        width: hidden width of the per-point MLP (its output is 2 x width).
        features_dim: output size.
    """

    def __init__(
        self, observation_space: spaces.Dict, width: int = 32, features_dim: int = 64
    ) -> None:
        super().__init__(observation_space, features_dim)
        keys = set(observation_space.spaces)
        self.gripper = set(GRIPPER_KEYS) <= keys
        self.scores = "scores" in keys
        if self.gripper:
            self.max_opening = float(observation_space["gripper_opening"].high[0])
        in_ch = 3 + 3 * self.gripper + self.scores
        self.point_mlp = nn.Sequential(
            nn.Linear(in_ch, width), nn.ReLU(), nn.Linear(width, 2 * width), nn.ReLU()
        )
        pooled = 2 * width * (1 + self.scores)
        self.head = nn.Sequential(nn.Linear(pooled + 10 * self.gripper, features_dim), nn.ReLU())

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """``obs["points"]`` (B, N, 3) [, scores (B, N), gripper_*] -> (B, features_dim)."""
        p = obs["points"]
        lo, hi = p.amin(dim=1, keepdim=True), p.amax(dim=1, keepdim=True)
        centre = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo) * WORKSPACE_SCALE + WORKSPACE_MARGIN
        feats = [(p - centre) / half]
        if self.gripper:
            tcp = obs["gripper_position"].unsqueeze(1)
            feats.append((p - tcp) / REL_SCALE)
        if self.scores:
            feats.append(obs["scores"].unsqueeze(-1))
        x = self.point_mlp(torch.cat(feats, dim=-1))  # (B, N, 2w)
        pooled = [x.amax(dim=1)]
        if self.scores:
            w = obs["scores"].unsqueeze(-1)
            pooled.append((w * x).sum(dim=1) / w.sum(dim=1).clamp_min(1e-6))
        if self.gripper:
            tcp = obs["gripper_position"]
            pooled += [
                (tcp - centre[:, 0]) / half[:, 0],
                obs["gripper_approach"],
                obs["gripper_closing_axis"],
                obs["gripper_opening"] / self.max_opening,
            ]
        return self.head(torch.cat(pooled, dim=-1))


# ------------------------------------------------------------------ the envs


def make_env(env_id: str, split: str, kwargs: dict[str, Any]) -> gym.Env:
    """The env as SB3 takes it: the instruction Text as ASCII codes."""
    return EncodeInstruction(gym.make(env_id, split=split, **kwargs))


class _EnvFactory:
    """A picklable env constructor for spawned SubprocVecEnv workers (importing this
    module there imports ``envs``, which registers the ids)."""

    def __init__(self, env_id: str, kwargs: dict[str, Any]) -> None:
        self.env_id, self.kwargs = env_id, kwargs

    def __call__(self) -> gym.Env:
        return make_env(self.env_id, "train", self.kwargs)


def make_train_env(run: Run, kwargs: dict[str, Any], n_envs: int) -> VecEnv:
    fns = [_EnvFactory(run.env_id, kwargs) for _ in range(n_envs)]
    if n_envs == 1:
        return DummyVecEnv(fns)
    # Spawned, not forked: a forked child of a process that has rendered (EGL) can hang.
    return SubprocVecEnv(fns, start_method="spawn")


def evaluate(env: gym.Env, act, episodes: int) -> tuple[int, float]:
    """(successes, mean return) of ``act(obs) -> action`` on episodes ``reset(seed=EVAL_SEED + i)``."""
    wins, total = 0, 0.0
    for i in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED + i)
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += float(reward)
            if terminated or truncated:
                break
        wins += bool(info["success"])
    return wins, total / episodes


class _Progress(BaseCallback):
    """A tqdm bar over env steps, and the success evaluations at fixed steps."""

    def __init__(self, checkpoints: list[int], on_eval, bar: tqdm) -> None:
        super().__init__()
        self.checkpoints, self.on_eval, self.bar = list(checkpoints), on_eval, bar

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        if self.checkpoints and self.num_timesteps >= self.checkpoints[0]:
            self.checkpoints.pop(0)
            self.on_eval(self.num_timesteps)
        return True


def train(run: Run, cfg: RLConfig) -> Curve:
    """PPO on ``run`` for its budget; the success curve on the val episodes."""
    budget = cfg.budget(run)
    n_steps = max(8, min(run.n_steps, budget // cfg.n_envs))
    batch = min(run.batch_size, n_steps * cfg.n_envs)
    curve = Curve(run.name, run.label, run.env_id, run.kwargs, budget, cfg.eval_episodes(run))
    kwargs = {**cfg.env_kwargs(), **run.kwargs}
    eval_env = make_env(run.env_id, "val", kwargs)
    rng = np.random.default_rng(cfg.seed)
    space = eval_env.action_space
    curve.random_successes, curve.random_return = evaluate(
        eval_env, lambda _o: rng.uniform(-1.0, 1.0, space.shape).astype(np.float32), curve.episodes
    )
    venv = make_train_env(run, kwargs, cfg.n_envs)
    model = PPO(
        "MultiInputPolicy",
        venv,
        n_steps=n_steps,
        batch_size=batch,
        n_epochs=4,
        learning_rate=3e-4,
        gamma=run.gamma,
        gae_lambda=0.95,
        policy_kwargs={
            "features_extractor_class": PointNetExtractor,
            "net_arch": {"pi": [64, 64], "vf": [64, 64]},
        },
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )

    def on_eval(step: int) -> None:
        act = lambda o: model.predict(o, deterministic=True)[0]  # noqa: E731
        wins, ret = evaluate(eval_env, act, curve.episodes)
        curve.steps.append(int(step))
        curve.successes.append(wins)
        curve.returns.append(ret)

    on_eval(0)
    checkpoints = [round(budget * (k + 1) / cfg.evals) for k in range(cfg.evals)]
    with tqdm(total=budget, desc=run.name, unit="step", disable=not cfg.progress) as bar:
        t = time.perf_counter()
        # Evaluation time counts in train_seconds too; it is small next to the rollouts.
        model.learn(budget, callback=_Progress(checkpoints[:-1], on_eval, bar))
        curve.train_seconds = time.perf_counter() - t
    if not curve.steps or curve.steps[-1] != model.num_timesteps:
        on_eval(model.num_timesteps)  # the final policy (learn rounds up to whole rollouts)
    params = b"".join(p.detach().cpu().numpy().tobytes() for p in model.policy.parameters())
    curve.policy_digest = hashlib.sha256(params).hexdigest()[:16]
    venv.close()
    eval_env.close()
    return curve


# ------------------------------------------------------------ the throughput


def throughput(
    env_kwargs: dict[str, Any], steps: int, seed: int, workers: int = 2, progress: bool = True
) -> dict[str, float]:
    """GraspControl-v0 (scores="gt") steps/s with random actions: one process vs AsyncVectorEnv.

    Every object is visited once before timing, so both modes time cached
    scenes; resets (one per 50 steps or at success) are part of the cost.
    A vector autoreset step (NEXT_STEP: it resets, the action is ignored) is
    not counted as an env step.
    """
    kwargs = {**env_kwargs, "scores": "gt"}
    n_obj = kwargs["objects_per_split"]
    rng = np.random.default_rng(seed)
    env = gym.make(CONTROL_ID, **kwargs)
    for k in range(n_obj):
        for cat in kwargs["categories"]:
            env.reset(seed=seed + k, options={"object_index": k, "category": cat})
    env.reset(seed=seed)
    load_one = os.getloadavg()[0]
    t = time.perf_counter()
    for _ in tqdm(range(steps), desc="1 process", disable=not progress):
        _o, _r, term, trunc, _i = env.step(rng.uniform(-1, 1, 5).astype(np.float32))
        if term or trunc:
            env.reset()
    one = steps / (time.perf_counter() - t)
    env.close()

    venv = envs.make_vec(CONTROL_ID, workers, "async", **kwargs)
    for k in range(n_obj):
        for cat in kwargs["categories"]:
            venv.reset(
                seed=[seed + k + 100 * w for w in range(workers)],
                options={"object_index": k, "category": cat},
            )
    venv.reset(seed=[seed + w for w in range(workers)])
    resetting = np.zeros(workers, dtype=bool)
    counted = 0
    load_async = os.getloadavg()[0]
    bar = tqdm(total=steps, desc=f"AsyncVectorEnv({workers})", disable=not progress)
    t = time.perf_counter()
    while counted < steps:
        _o, _r, term, trunc, _i = venv.step(rng.uniform(-1, 1, (workers, 5)).astype(np.float32))
        n = int((~resetting).sum())
        counted += n
        bar.update(n)
        resetting = term | trunc
    vec = counted / (time.perf_counter() - t)
    bar.close()
    venv.close()
    return {
        "one_process": one,
        "async": vec,
        "ratio": vec / one,
        "workers": workers,
        "load_one": load_one,
        "load_async": load_async,
    }


# ---------------------------------------------------------------- reporting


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
        f"PPO (stable-baselines3, MultiInputPolicy with the PointNet extractor of `benchmarks/rl.py`) on {cfg.n_envs} spawned env processes, "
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
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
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


if __name__ == "__main__":
    main()
