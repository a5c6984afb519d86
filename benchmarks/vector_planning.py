"""Oracle episodes per second: one process vs AsyncVectorEnv(2), planning in
the main process vs in the workers.

Run: ``python -m affsim.benchmarks.vector_planning [--episodes 24] [--workers 2]``.

Episode ``i`` is ``reset(seed=i)``, the oracle's plan drawn from
:func:`affsim.envs.policies.episode_rng` (policy seed 0, episode seed ``i``)
and the step, with the env's default kwargs (fresh objects) in three modes:

* ``1 process``: one env, the policy in this process;
* ``vector, main plans``: ``affsim.envs.make_vec`` with ``--workers``
  workers; the workers reset and step in parallel, this process plans each
  episode in turn (how a policy object is used with a vector env);
* ``vector, workers plan``: the same, each worker wrapped in
  :class:`affsim.envs.worker_planner.WorkerPlanner` and asked for its plan by
  ``venv.call("plan")``, so the planning runs in parallel too.

All three run the same episodes with the same plans: the outcomes (success
and score terms) are compared and the table says whether they agree.  Rendering
is software EGL on the same cores, so run it on an idle machine.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from affsim import envs
from affsim.benchmarks.results import update_section
from affsim.envs.eval_episodes import unbatch
from affsim.envs.policies import OraclePolicy
from affsim.envs.worker_planner import planner_wrapper

ENV_IDS = ("affsim/Touch-v1", "affsim/Grasp-v1")
MODES = ("1 process", "vector, main plans", "vector, workers plan")
WARMUP_SEED = 10_000  # one untimed episode per worker first (imports, GL, caches)


@dataclass(frozen=True)
class VectorPlanningConfig:
    """``python -m affsim.benchmarks.vector_planning``."""

    episodes: int = 24  # timed episodes per env and mode
    workers: int = 2
    env_kwargs: tuple[tuple[str, Any], ...] = ()  # (tests: smaller clouds) the CLI keeps defaults

    def __post_init__(self) -> None:
        if self.episodes < 1 or self.workers < 2:
            raise ValueError(f"episodes must be >= 1 and workers >= 2, got {self}")

    @property
    def command(self) -> str:
        return (
            "python -m affsim.benchmarks.vector_planning "
            f"--episodes {self.episodes} --workers {self.workers}"
        )


def _outcome(info: dict) -> tuple:
    return bool(info["success"]), tuple(sorted(info["terms"].items()))


def one_process(env_id: str, episodes: int, kwargs: dict) -> tuple[float, list[tuple]]:
    """Episodes per second and outcomes of one env planned in this process."""
    env = gym.make(env_id, **kwargs)
    policy = OraclePolicy(env, seed=0)
    outcomes = []
    for i in [WARMUP_SEED, *range(episodes)]:
        if i == 0:
            t = time.perf_counter()
        obs, info = env.reset(seed=i)
        policy.seed_episode(i)
        _, _, _, _, step_info = env.step(policy(obs, info))
        if i != WARMUP_SEED:
            outcomes.append(_outcome(step_info))
    dt = time.perf_counter() - t
    env.close()
    return episodes / dt, outcomes


def vectorised(
    env_id: str, episodes: int, workers: int, in_workers: bool, kwargs: dict
) -> tuple[float, list]:
    """Episodes per second and outcomes of an AsyncVectorEnv, planning here or in the workers."""
    wrappers = [planner_wrapper("oracle", seed=0)] if in_workers else None
    venv = envs.make_vec(
        env_id,
        workers,
        "async",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.DISABLED},
        wrappers=wrappers,
        **kwargs,
    )
    probe = gym.make(env_id, **kwargs)  # builds no scene: the policy's gripper and task
    policy = OraclePolicy(probe, seed=0)  # plans here when the workers do not
    starts = [-1, *range(0, episodes, workers)]  # -1: the warm-up batch
    outcomes = []
    for start in starts:
        if start == 0:
            t = time.perf_counter()
        seeds = (
            [WARMUP_SEED + w for w in range(workers)]
            if start < 0
            else [start + w for w in range(workers)]
        )
        obs, infos = venv.reset(seed=seeds)
        if in_workers:
            actions = np.stack([a for a, _ in venv.call("plan")])
        else:
            actions = []
            for j, s in enumerate(seeds):
                policy.seed_episode(s)
                actions.append(policy(unbatch(obs, j), unbatch(infos, j)))
            actions = np.stack(actions)
        _, _, _, _, step_infos = venv.step(actions.astype(np.float32))
        if start >= 0:
            for j in range(workers):
                if start + j < episodes:
                    outcomes.append(_outcome(unbatch(step_infos, j)))
    dt = time.perf_counter() - t
    venv.close()
    probe.close()
    return len(starts[1:]) * workers / dt, outcomes


@dataclass(frozen=True)
class Row:
    env_id: str
    rates: dict[str, float]  # mode -> episodes per second
    same_outcomes: bool


def run(cfg: VectorPlanningConfig, *, verbose: bool = True) -> list[Row]:
    rows = []
    for env_id in ENV_IDS:
        kw = dict(cfg.env_kwargs)
        one, ref = one_process(env_id, cfg.episodes, kw)
        main, out_main = vectorised(env_id, cfg.episodes, cfg.workers, False, kw)
        workers, out_workers = vectorised(env_id, cfg.episodes, cfg.workers, True, kw)
        rates = dict(zip(MODES, (one, main, workers), strict=True))
        rows.append(Row(env_id, rates, ref == out_main == out_workers))
        if verbose:
            print(env_id, " ".join(f"{m}: {r:.2f}/s" for m, r in rates.items()), flush=True)
    return rows


def report(cfg: VectorPlanningConfig, rows: list[Row], load: float) -> str:
    head = " | ".join(f"{m} (episodes/s)" for m in MODES)
    lines = [
        f"| env | {head} | main plans / 1 process | workers plan / 1 process | same outcomes |",
        "|---|" + "---:|" * (len(MODES) + 2) + "---|",
    ]
    for r in rows:
        one = r.rates[MODES[0]]
        cells = " | ".join(f"{r.rates[m]:.2f}" for m in MODES)
        lines.append(
            f"| {r.env_id} | {cells} | {r.rates[MODES[1]] / one:.2f}x | "
            f"{r.rates[MODES[2]] / one:.2f}x | {'yes' if r.same_outcomes else 'NO'} |"
        )
    return (
        f"Oracle policy, default kwargs (fresh objects), {cfg.episodes} timed episodes per cell "
        f"(seeds 0..{cfg.episodes - 1}) after one warm-up episode per worker; "
        f"AsyncVectorEnv({cfg.workers}) through `affsim.envs.make_vec`; load average at the "
        f"start {load:.2f} ({os.cpu_count()} cores).  Same outcomes: every episode's success and "
        "score terms equal in the three modes.\n\n" + "\n".join(lines)
    )


def main(argv: list[str] | None = None) -> None:
    d = VectorPlanningConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=d.episodes, help="timed episodes per cell")
    p.add_argument("--workers", type=int, default=d.workers, help="vector-env workers (>= 2)")
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    cfg = VectorPlanningConfig(episodes=a.episodes, workers=a.workers)
    load = os.getloadavg()[0]
    body = report(cfg, run(cfg), load)
    print(body)
    if not a.no_results:
        update_section(
            "vector-planning", "Vector envs: planning in the workers", cfg.command, body
        )


if __name__ == "__main__":
    main()
