"""The settings of ``python -m affsim.benchmarks.rl``: the runs, the envs' kwargs and PPO's."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from affsim.benchmarks.results import RESULTS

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
class PPOSettings:
    """PPO's settings that every run shares (rollout lengths are per :class:`Run`)."""

    n_epochs: int = 4  # passes over each rollout
    learning_rate: float = 3e-4
    gae_lambda: float = 0.95
    pi_layers: tuple[int, ...] = (64, 64)  # policy head after the features
    vf_layers: tuple[int, ...] = (64, 64)  # value head after the features
    width: int = 32  # the PointNet's per-point MLP width (its output is 2 x width)
    features_dim: int = 64  # the PointNet's output size

    def policy_kwargs(self, extractor: type) -> dict[str, Any]:
        """SB3's ``policy_kwargs`` with ``extractor`` as the features extractor."""
        return {
            "features_extractor_class": extractor,
            "features_extractor_kwargs": {"width": self.width, "features_dim": self.features_dim},
            "net_arch": {"pi": list(self.pi_layers), "vf": list(self.vf_layers)},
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
    ppo: PPOSettings = field(default_factory=lambda: PPOSettings())  # the learner's settings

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
