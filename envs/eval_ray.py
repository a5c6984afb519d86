"""``affsim eval-policy --backend ray``: episodes as Ray tasks, records in seed order.

The episodes ``start .. cfg.episodes - 1`` are cut into chunks of consecutive
seeds; each chunk is one Ray task (retried by Ray when its worker dies) that
runs its episodes exactly as the local backend does: ``reset(seed=cfg.seed +
i)``, the policy's :meth:`seed_episode` with the same seed, the plan, the step
and the record.  Every episode owns its generator, so a record does not
depend on which worker ran it or on the chunking: the records, and so the
summary, are the local backend's (tested).  Each Ray worker process builds its
env and policy once (a model loaded once per process, not per episode) and
keeps them for later chunks of the same run; nothing with a GL context is
pickled.  The chunks' records reach :class:`affsim.envs.eval_episodes.Progress`
in seed order, so the JSONL log and ``--resume`` work as they do locally.
"""

from __future__ import annotations

import math
import uuid
from typing import Any

import gymnasium as gym

from affsim.envs.eval_config import EvalConfig
from affsim.ray_backend import ray_session

__all__ = ["ray_episodes", "run_chunk"]

# The env and policy of this (worker) process, by the run they belong to.
_WORKER_STATE: dict[str, tuple[gym.Env, Any]] = {}


def _payload(cfg: EvalConfig, kwargs: dict) -> dict[str, Any]:
    """What a worker needs to build the run's env and policy (picklable)."""
    return {
        "env": cfg.env,
        "kwargs": kwargs,
        "policy": cfg.policy,
        "seed": cfg.seed,
        "predictor": cfg.predictor,  # a MODULE:FACTORY spec (loaded in the worker) or an object
        "predictor_kwargs": dict(cfg.predictor_kwargs),
        # this run's env and policy, never an earlier run's in the same Ray session
        # (a task suite's evaluations share one; id(cfg) can be reused once freed)
        "run": uuid.uuid4().hex,
    }


def _worker_state(payload: dict[str, Any]) -> tuple[gym.Env, Any]:
    from affsim.envs.evaluate import load_predictor
    from affsim.envs.policies import make_policy
    from affsim.envs.registration import register_envs

    state = _WORKER_STATE.get(payload["run"])
    if state is None:
        for env, _ in _WORKER_STATE.values():
            env.close()
        _WORKER_STATE.clear()
        register_envs()
        env = gym.make(payload["env"], **payload["kwargs"])
        predictor = payload["predictor"]
        if isinstance(predictor, str):
            predictor = load_predictor(predictor, payload["predictor_kwargs"])
        policy = make_policy(payload["policy"], env, seed=payload["seed"], predictor=predictor)
        state = _WORKER_STATE[payload["run"]] = (env, policy)
    return state


def run_chunk(payload: dict[str, Any], first: int, last: int) -> list[dict[str, Any]]:
    """The records of episodes ``first .. last - 1`` (what a Ray task runs)."""
    from affsim.envs.eval_episodes import episode_record

    env, policy = _worker_state(payload)
    records = []
    for i in range(first, last):
        seed = payload["seed"] + i
        obs, info = env.reset(seed=seed)
        policy.seed_episode(seed)
        action = policy(obs, info)
        _, _, _, _, step_info = env.step(action)
        records.append(episode_record(i, seed, step_info, policy.last))
    return records


def ray_episodes(cfg: EvalConfig, kwargs: dict, bar, start: int, chunk: int | None = None) -> None:
    """Run episodes ``start .. cfg.episodes - 1`` as Ray tasks, handing records to ``bar`` in order.

    Args:
        chunk: episodes per task; default: the rest split into about four
            tasks per worker (small enough to balance, large enough that a
            task's start-up is small beside its episodes).
    """
    with ray_session(cfg.workers, cfg.address) as ray:
        left = cfg.episodes - start
        size = chunk or max(1, math.ceil(left / (4 * cfg.workers)))
        task = ray.remote(num_cpus=1, max_retries=cfg.worker_retries)(run_chunk)
        payload = ray.put(_payload(cfg, kwargs))
        refs = [
            task.remote(payload, a, min(a + size, cfg.episodes))
            for a in range(start, cfg.episodes, size)
        ]
        for ref in refs:  # in seed order; the later tasks run meanwhile
            bar.add(ray.get(ref))
