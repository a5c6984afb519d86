"""Running the episodes of ``affsim eval-policy`` and streaming their records.

The one job of this module: run episodes ``start .. cfg.episodes - 1`` of an
:class:`affsim.envs.eval_config.EvalConfig`, in one env or in batches of an
``AsyncVectorEnv`` (a batch whose worker died runs again in a fresh one, with
the same seeds), turn each finished episode into its record and hand it to
:class:`Progress` (the tqdm bar and the JSONL log).

Every episode is planned with its own generator
(:func:`affsim.envs.policies.episode_rng` of the run's seed and the
episode's), so its record does not depend on the episodes before it, on the
number of workers or on a resume.  In a vector env the workers plan
(:mod:`affsim.envs.worker_planner`); a model scores the batch in this
process first.
:mod:`affsim.envs.evaluate` builds the policy, calls :func:`run_episodes` and
summarises the records.
"""

from __future__ import annotations

import multiprocessing
import sys
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector.async_vector_env import AsyncState
from tqdm import tqdm

from affsim.envs.episode_log import EpisodeLog
from affsim.envs.eval_config import EvalConfig
from affsim.envs.policies import PredictorPolicy, RandomPolicy
from affsim.envs.registration import ASYNC_VECTOR_KWARGS
from affsim.envs.worker_planner import planner_wrapper
from affsim.io import jsonable

__all__ = [
    "ARTICULATED_RECORD_KEYS",
    "RECORD_KEYS",
    "Progress",
    "WorkerDied",
    "episode_record",
    "make_vector_env",
    "run_episodes",
    "unbatch",
]


class WorkerDied(RuntimeError):
    """A worker of the vector env died again and again on the same batch (message names --resume)."""


# What affsim/Open-v0 and Push-v0 add to a record: the region's joint that moved
# most (name, hinge or slide, start and end values, how far it moved and had to,
# radians or metres), why the pull or push stopped, and whether a pull pushed
# instead.  No other id's step info has these keys, so their records keep theirs.
ARTICULATED_RECORD_KEYS = (
    "joint",
    "joint_kind",
    "joint_start",
    "joint_end",
    "joint_motion",
    "required_motion",
    "stop",
    "pushed",
)
RECORD_KEYS = (
    "category",
    "affordance",
    "object_seed",
    "question",
    "success",
    "terms",
    "distance_to_region",
    "part",
    "blowup",
    "start_blocked",
    "redraws",
    *ARTICULATED_RECORD_KEYS,
)


def episode_record(episode: int, seed: int, info: dict[str, Any], plan) -> dict[str, Any]:
    """An episode's record: its index and seed, the step info's :data:`RECORD_KEYS`, planned."""
    rec = {"episode": episode, "seed": seed}
    rec.update({k: jsonable(info[k]) for k in RECORD_KEYS if k in info})
    rec["planned"] = bool(plan.planned)
    return rec


def unbatch(batched: Any, i: int) -> Any:
    """Sub-environment ``i``'s entry of a vector env's obs or info."""
    if isinstance(batched, dict):
        return {k: unbatch(v, i) for k, v in batched.items() if not k.startswith("_")}
    if isinstance(batched, (tuple, list)):
        return batched[i]
    if isinstance(batched, np.ndarray):
        v = batched[i]
        return v.item() if isinstance(v, np.generic) else v
    return batched


class Progress:
    """The tqdm bar (episodes/s, running success) and the streamed records."""

    def __init__(self, cfg: EvalConfig, log: EpisodeLog, records: list, policy, show: bool):
        self.log, self.records, self.policy = log, records, policy
        self.successes = sum(bool(r["success"]) for r in records)
        self.bar = tqdm(
            total=cfg.episodes,
            initial=len(records),
            unit=" episodes",  # "1.50 episodes/s"
            desc=cfg.env.split("/")[-1],
            disable=not show,
            dynamic_ncols=True,
            # episodes/s even below one a second (tqdm's default turns it into s/episode)
            bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}, "
            "{rate_noinv_fmt}{postfix}]",
        )
        self._postfix()

    def _postfix(self) -> None:
        n = len(self.records)
        if n:
            self.bar.set_postfix_str(
                f"success {self.successes / n:.3f} ({self.successes}/{n})", refresh=False
            )

    def add(self, new: list[dict[str, Any]]) -> None:
        self.records.extend(new)
        self.successes += sum(bool(r["success"]) for r in new)
        # no generator state to keep: every episode is planned with its own
        self.log.write(new, len(self.records), None)
        self._postfix()
        self.bar.update(len(new))

    def close(self) -> None:
        self.bar.close()
        self.log.close()


def run_episodes(cfg: EvalConfig, kwargs: dict, probe, policy, bar: Progress, start: int) -> None:
    """Run episodes ``start .. cfg.episodes - 1``, handing each finished one to ``bar``."""
    if start >= cfg.episodes:
        probe.close()
        return
    if cfg.backend == "ray":
        from affsim.envs.eval_ray import ray_episodes  # Ray is an optional extra

        probe.close()
        ray_episodes(cfg, kwargs, bar, start)
    elif cfg.workers == 1:
        env = probe
        try:
            for i in range(start, cfg.episodes):
                obs, info = env.reset(seed=cfg.seed + i)
                policy.seed_episode(cfg.seed + i)
                action = policy(obs, info)
                _, _, _, _, step_info = env.step(action)
                bar.add([episode_record(i, cfg.seed + i, step_info, policy.last)])
        finally:
            env.close()
    else:
        probe.close()
        _vector_episodes(cfg, kwargs, policy, bar, start)


# What a dead worker looks like from the parent: its pipe closed (EOF, reset), or silence.
_WORKER_FAILURES = (EOFError, ConnectionError, BrokenPipeError, multiprocessing.TimeoutError)


def worker_policy(policy) -> str:
    """What the workers plan with (:data:`affsim.envs.worker_planner.WORKER_POLICIES`)."""
    if isinstance(policy, PredictorPolicy):
        return "scores"  # the model scores here, in one batch; the workers plan
    return "random" if isinstance(policy, RandomPolicy) else "oracle"


def make_vector_env(cfg: EvalConfig, kwargs: dict, policy) -> gym.vector.VectorEnv:
    """The ``cfg.workers``-worker AsyncVectorEnv of ``cfg.env`` whose workers
    plan (:class:`affsim.envs.worker_planner.WorkerPlanner`); made anew after a
    worker dies."""
    # Every step ends every episode, and each batch is reset with explicit seeds.
    return gym.make_vec(
        cfg.env,
        num_envs=cfg.workers,
        vectorization_mode="async",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.DISABLED, **ASYNC_VECTOR_KWARGS},
        wrappers=[planner_wrapper(worker_policy(policy), seed=policy.seed)],
        **kwargs,
    )


def _dead_workers(venv) -> str:
    codes = [(i, p.exitcode) for i, p in enumerate(getattr(venv, "processes", ()))]
    dead = [f"worker {i} (exit code {c})" for i, c in codes if c is not None]
    return ", ".join(dead) or "a worker (no answer)"


def _shut(venv, failed: bool = False) -> None:
    """Close a vector env; one whose worker died without waiting on any pipe."""
    if failed and hasattr(venv, "_state"):
        # Gymnasium's close would first wait for the pending reset/step answer,
        # which a dead worker's pipe turns into an EOFError (and a warning).
        venv._state = AsyncState.DEFAULT
    try:
        venv.close(terminate=failed)
    except Exception:  # a dead pipe can fail the close itself; the processes still go
        for p in getattr(venv, "processes", ()):
            if p.is_alive():
                p.kill()
            p.join(timeout=10)
        venv.closed = True  # else its __del__ tries again, at exit, with a traceback


def _vector_episodes(cfg: EvalConfig, kwargs: dict, policy, bar: Progress, start: int) -> None:
    """Episodes ``start ..`` in batches of ``cfg.workers``; a dead worker's batch is run again."""
    first, failures = start, 0
    venv = make_vector_env(cfg, kwargs, policy)
    try:
        while first < cfg.episodes:
            try:
                bar.add(_batch(cfg, venv, policy, first))
            except _WORKER_FAILURES as err:
                who = _dead_workers(venv)
                _shut(venv, failed=True)
                failures += 1
                last = min(first + cfg.workers, cfg.episodes) - 1
                if failures > cfg.worker_retries:
                    raise WorkerDied(
                        f"{who} of the {cfg.workers}-worker vector env died at episodes "
                        f"{first}-{last} ({failures} tries, {type(err).__name__}); the "
                        f"{first} finished episodes are in {cfg.records_path}: run the same "
                        "command with --resume to continue"
                    ) from err
                tqdm.write(
                    f"affsim eval-policy: {who} died at episodes {first}-{last}; running them "
                    f"again in a fresh vector env (try {failures + 1} of {cfg.worker_retries + 1})",
                    file=sys.stderr,
                )
                venv = make_vector_env(cfg, kwargs, policy)
                continue
            first, failures = first + cfg.workers, 0
    finally:
        _shut(venv)


def _batch(cfg: EvalConfig, venv, policy, first: int) -> list[dict[str, Any]]:
    """One batch: episodes ``first .. first + workers - 1`` (fewer at the end), their records."""
    seeds = [cfg.seed + first + j for j in range(cfg.workers)]
    m = min(cfg.workers, cfg.episodes - first)
    venv.reset_async(seed=seeds)
    obs_b, info_b = venv.reset_wait(timeout=cfg.worker_timeout_s)
    if isinstance(policy, PredictorPolicy):
        # the m real episodes in one batch; a padding worker plans on zeros
        obs = [unbatch(obs_b, j) for j in range(m)]
        scores = list(policy.score_batch(obs, [unbatch(info_b, j) for j in range(m)]))
        venv.set_attr("pending_scores", scores + [np.zeros_like(scores[0])] * (cfg.workers - m))
    venv.call_async("plan")
    planned = venv.call_wait(timeout=cfg.worker_timeout_s)
    actions = np.stack([a for a, _ in planned]).astype(np.float32)
    plans = [p for _, p in planned]
    venv.step_async(actions)
    _, _, _, _, step_b = venv.step_wait(timeout=cfg.worker_timeout_s)
    return [episode_record(first + j, seeds[j], unbatch(step_b, j), plans[j]) for j in range(m)]
