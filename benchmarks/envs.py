"""Environment throughput: episodes per second, one process vs AsyncVectorEnv(2).

Run: ``python -m affsim.benchmarks.envs [--episodes 40] [--workers 2]``.

Episode ``i`` is ``reset(seed=i)`` and one step with a random action drawn
from ``default_rng(i)``, in both modes, so both run exactly the same
episodes and the figures are the environment's own cost:
building or reusing the object's scene, settling it, rendering and fusing the
point cloud, and the physics of the action.  Two settings per env:

* ``fresh objects``: the defaults (every episode draws one of 1000 objects per
  category, so nearly every reset builds and compiles a new scene);
* ``cached objects``: Mugs only, ``objects_per_split=4`` (each of the 4 is
  visited once before timing, so every scene comes from the per-env cache and
  a reset only resets the state).

The vector env is ``affsim.envs.make_vec`` (spawned workers) with explicit seeds per
batch, so both modes run exactly the same episodes (seeds 0..n-1); its
start-up is not timed.  Both processes compete for the same 2 cores, and
rendering is software (Mesa EGL), so the ratio depends heavily on what else
the machine is doing: run it on an idle machine.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from affsim import envs
from affsim.benchmarks.results import update_section
from affsim.envs.config import EnvConfig

_DEFAULTS = EnvConfig()

ENV_IDS = ("affsim/Touch-v0", "affsim/Grasp-v0")
SETTINGS: dict[str, dict[str, Any]] = {
    "fresh objects": {},
    "cached objects": {"categories": ["Mug"], "objects_per_split": 4},
}


def action(env_space: gym.spaces.Box, seed: int) -> np.ndarray:
    """The random action of episode ``seed`` (the same in both modes)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, size=env_space.shape).astype(np.float32)


def single_process(env_id: str, episodes: int, kwargs: dict[str, Any]) -> float:
    """Episodes per second of one env in this process (after one warm-up episode per object)."""
    env = gym.make(env_id, **kwargs)
    for k in range(kwargs.get("objects_per_split", 1)):
        env.reset(seed=10_000 + k, options={"object_index": k})
        env.step(action(env.action_space, 10_000 + k))
    t = time.perf_counter()
    for i in range(episodes):
        env.reset(seed=i)
        env.step(action(env.action_space, i))
    dt = time.perf_counter() - t
    env.close()
    return episodes / dt


def vectorised(env_id: str, episodes: int, workers: int, kwargs: dict[str, Any]) -> float:
    """Episodes per second of AsyncVectorEnv(workers) on the same episodes (seeds 0..n-1)."""
    # Explicit seeds per batch (autoreset off) so both modes run exactly the same episodes.
    venv = envs.make_vec(
        env_id,
        workers,
        "async",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.DISABLED},
        **kwargs,
    )
    space = venv.single_action_space
    for k in range(kwargs.get("objects_per_split", 1)):
        seeds = [10_000 + k + 100 * w for w in range(workers)]
        venv.reset(seed=seeds, options={"object_index": k})
        venv.step(np.stack([action(space, s) for s in seeds]))
    t = time.perf_counter()
    for start in range(0, episodes, workers):
        seeds = [start + w for w in range(workers)]
        venv.reset(seed=seeds)
        venv.step(np.stack([action(space, s) for s in seeds]))
    dt = time.perf_counter() - t
    venv.close()
    return len(range(0, episodes, workers)) * workers / dt


@dataclass(frozen=True)
class EnvsBenchConfig:
    """``python -m affsim.benchmarks.envs``."""

    episodes: int = 40  # timed episodes per measurement
    workers: int = 2  # vector-env workers

    def __post_init__(self) -> None:
        if self.episodes < 1 or self.workers < 1:
            raise ValueError(f"episodes and workers must be >= 1, got {self}")

    @property
    def command(self) -> str:
        return (
            f"python -m affsim.benchmarks.envs --episodes {self.episodes} --workers {self.workers}"
        )


@dataclass(frozen=True)
class EnvsBenchRow:
    """Episodes per second of one env and setting, in one process and vectorised."""

    env_id: str
    setting: str
    one_process: float
    vectorised: float

    @property
    def ratio(self) -> float:
        return self.vectorised / self.one_process


def run(cfg: EnvsBenchConfig, *, verbose: bool = True) -> list[EnvsBenchRow]:
    """Time every env id of :data:`ENV_IDS` in every setting of :data:`SETTINGS`."""
    rows = []
    for env_id in ENV_IDS:
        for name, kwargs in SETTINGS.items():
            one = single_process(env_id, cfg.episodes, kwargs)
            vec = vectorised(env_id, cfg.episodes, cfg.workers, kwargs)
            rows.append(EnvsBenchRow(env_id, name, one, vec))
            if verbose:
                print(
                    f"{env_id:18s} {name:15s} 1 proc {one:6.2f}/s  async({cfg.workers}) {vec:6.2f}/s"
                )
    return rows


def report(cfg: EnvsBenchConfig, rows: list[EnvsBenchRow]) -> str:
    """The RESULTS.md body."""
    lines = [
        f"| env | objects | 1 process (episodes/s) | AsyncVectorEnv({cfg.workers}) (episodes/s) | ratio |",
        "|---|---|---:|---:|---:|",
    ]
    lines += [
        f"| {r.env_id} | {r.setting} | {r.one_process:.2f} | {r.vectorised:.2f} | {r.ratio:.2f}x |"
        for r in rows
    ]
    return (
        f"One episode = reset(seed=i) + one step with a random action from default_rng(i), the same episodes in both modes; default kwargs ({_DEFAULTS.n_points} points, "
        f"{_DEFAULTS.n_cameras} cameras, all categories of the task); {cfg.episodes} timed episodes per cell after "
        f"warm-up; 'cached objects' is Mugs with `objects_per_split=4`, all cached. "
        "Measured on an otherwise idle machine (rendering is software EGL on the same "
        "2 cores, so load from other processes lowers the ratio).\n\n" + "\n".join(lines)
    )


def main(argv: list[str] | None = None) -> None:
    d = EnvsBenchConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--episodes", type=int, default=d.episodes, help="timed episodes per measurement"
    )
    p.add_argument("--workers", type=int, default=d.workers, help="vector-env workers")
    a = p.parse_args(argv)
    cfg = EnvsBenchConfig(episodes=a.episodes, workers=a.workers)
    body = report(cfg, run(cfg))
    print(body)
    update_section("envs", "Environments: episodes per second", cfg.command, body)


if __name__ == "__main__":
    main()
