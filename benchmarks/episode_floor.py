"""A fresh oracle episode against its physical floor, measured side by side.

Run: ``python -m affsim.benchmarks.episode_floor [--env affsim/Grasp-v0] [--episodes 12]``.

For each fresh episode (default kwargs, seeds 1000+; every seed draws a new
object) the whole episode is timed (``reset`` + the oracle's plan + ``step``),
then what no implementation can skip, on the same episode's object:

* **compile**: ``MjSpec.compile()`` of the episode's scene spec (the spec's
  construction in Python not counted);
* **renders**: one raw depth render (``mujoco.Renderer``, warm, 320x240) of
  each sensor camera in its episode pose;
* **physics**: the time spent inside the episode's own ``mj_step`` calls
  (each timed around the C call), i.e. the same steps in the same states
  without the Python that drives them.

Floor = compile + renders + physics; the table gives the episode over its
floor (median over episodes) and the share of each part.  The first episode
(imports, GL start-up) is not timed.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np

from affsim import envs  # noqa: F401  (registers the ids)
from affsim.benchmarks.results import update_section
from affsim.envs.policies import OraclePolicy
from affsim.sim.scene_model import build_spec

__all__ = ["FloorConfig", "FloorRow", "measure", "report"]


@dataclass(frozen=True)
class FloorConfig:
    """``python -m affsim.benchmarks.episode_floor``."""

    env: str = "affsim/Grasp-v0"
    episodes: int = 12
    first_seed: int = 1000

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")

    @property
    def command(self) -> str:
        return f"python -m affsim.benchmarks.episode_floor --env {self.env} --episodes {self.episodes}"


@dataclass(frozen=True)
class FloorRow:
    """One episode: its wall time and its floor's parts (seconds)."""

    seed: int
    episode: float
    compile: float
    renders: float
    physics: float
    steps: int

    @property
    def floor(self) -> float:
        return self.compile + self.renders + self.physics


class _StepCounter:
    """Counts and times mj_step calls (the module attribute every affsim caller
    goes through): ``count`` steps, ``seconds`` inside the C calls."""

    def __init__(self) -> None:
        self.count, self.seconds, self._real = 0, 0.0, mujoco.mj_step

    def __call__(self, m, d, *args, **kwargs):
        self.count += int(kwargs.get("nstep", args[0] if args else 1))
        t = time.perf_counter()
        out = self._real(m, d, *args, **kwargs)
        self.seconds += time.perf_counter() - t
        return out

    def __enter__(self) -> _StepCounter:
        mujoco.mj_step = self
        return self

    def __exit__(self, *exc) -> None:
        mujoco.mj_step = self._real


def _floor_parts(scene, cams: list[int], height: int, width: int) -> tuple[float, float]:
    spec = build_spec(scene.obj, scene.cfg)
    t = time.perf_counter()
    spec.compile()
    compile_s = time.perf_counter() - t
    renderer = mujoco.Renderer(scene.model, height, width)
    renderer.enable_depth_rendering()
    renderer.update_scene(scene.data, camera=cams[0])
    renderer.render()  # warm: GL state is built on first use
    t = time.perf_counter()
    for cid in cams:
        renderer.update_scene(scene.data, camera=cid)
        renderer.render()
    renders_s = time.perf_counter() - t
    renderer.close()
    return compile_s, renders_s


def measure(cfg: FloorConfig) -> list[FloorRow]:
    env = gym.make(cfg.env)
    base = env.unwrapped
    policy = OraclePolicy(env, seed=0)
    rows = []
    for k, seed in enumerate(range(cfg.first_seed - 1, cfg.first_seed + cfg.episodes)):
        with _StepCounter() as counter:
            t = time.perf_counter()
            obs, info = env.reset(seed=seed)
            policy.seed_episode(seed)
            env.step(policy(obs, info))
            episode_s = time.perf_counter() - t
        if k == 0:
            continue  # imports and GL start-up
        scene = base._episode.entry.scene
        cams = [int(c) for c in scene.cameras]
        cam = base._sampler.sensor.cfg  # the episode's own camera size
        parts = _floor_parts(scene, cams, cam.height, cam.width)
        rows.append(FloorRow(seed, episode_s, *parts, counter.seconds, counter.count))
    env.close()
    return rows


def report(cfg: FloorConfig, rows: list[FloorRow], load: float) -> str:
    med = lambda f: float(np.median([f(r) for r in rows]))  # noqa: E731
    lines = [
        f"{cfg.env}, oracle policy, default kwargs, {len(rows)} fresh episodes (seeds "
        f"{rows[0].seed}-{rows[-1].seed}); load average at the start {load:.2f} "
        f"({os.cpu_count()} cores).  Medians.",
        "",
        "| what | seconds | share of the floor |",
        "|---|---:|---:|",
        f"| compile (`MjSpec.compile`) | {med(lambda r: r.compile):.3f} | {med(lambda r: r.compile / r.floor):.0%} |",
        f"| renders (one raw depth render per camera) | {med(lambda r: r.renders):.3f} | {med(lambda r: r.renders / r.floor):.0%} |",
        f"| physics (the episode's {med(lambda r: r.steps):.0f} mj_step calls, C time) | {med(lambda r: r.physics):.3f} | {med(lambda r: r.physics / r.floor):.0%} |",
        f"| **floor** | {med(lambda r: r.floor):.3f} | 100% |",
        f"| **episode** (reset + plan + step) | {med(lambda r: r.episode):.3f} | "
        f"{med(lambda r: r.episode / r.floor):.2f}x the floor |",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    d = FloorConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default=d.env, help="a Touch or Grasp id (default %(default)s)")
    p.add_argument("--episodes", type=int, default=d.episodes, help="timed fresh episodes")
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    cfg = FloorConfig(env=a.env, episodes=a.episodes)
    load = os.getloadavg()[0]
    body = report(cfg, measure(cfg), load)
    print(body)
    if not a.no_results:
        update_section(
            f"episode-floor-{cfg.env.split('/')[-1]}",
            f"Speed: a fresh {cfg.env.split('/')[-1]} episode against its floor",
            cfg.command,
            body,
        )


if __name__ == "__main__":
    main()
