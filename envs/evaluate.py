"""Evaluate a policy on an affsim env: success rate with a 95% Wilson interval.

``affsim eval-policy --env affsim/Grasp-v0 --policy oracle --episodes 100 --split test``

``--policy predictor --predictor MODULE:FACTORY [--predictor-kwargs JSON]``
drives the planner with ``FACTORY(**kwargs)``: a Predictor, or an informed
reference (:class:`envs.predictor.InformedPredictor`, e.g.
``benchmarks.references:whole_object`` or ``:category_prior``) that is told
each episode's true category and affordance; the summary's ``informed`` says
which.

Episode ``i`` is ``env.reset(seed=cfg.seed + i)``, so the episodes (objects,
questions, poses, views) are the same for every policy and every number of
workers; ``workers > 1`` runs them in an ``AsyncVectorEnv``.  The summary and
one record per episode are written as JSON (atomically).
"""

from __future__ import annotations

import argparse
import importlib
import json
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers the ids)
from affsim.io import write_json
from affsim.sim.scoring import wilson_interval
from envs.commands import POLICIES
from envs.policies import PredictorPolicy, make_policy
from envs.predictor import InformedPredictor, Predictor, is_informed


@dataclass(frozen=True)
class EvalConfig:
    """``affsim eval-policy``."""

    env: str = "affsim/Grasp-v0"  # registered env id
    policy: str = "oracle"  # "random", "oracle" or "predictor"
    episodes: int = 100  # episodes to run
    split: str = "test"  # object split (overrides env_kwargs["split"])
    seed: int = 0  # episode i is reset(seed=seed + i); the policy is seeded with it too
    workers: int = 1  # sub-environments; > 1 runs an AsyncVectorEnv
    out: str | None = None  # JSON path; None: reports/eval/{env}_{policy}_{split}.json
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # further env kwargs (JSON values)
    predictor: str | None = None  # "module:factory" returning a Predictor (policy "predictor")
    predictor_kwargs: dict[str, Any] = field(default_factory=dict)  # the factory's kwargs (JSON)

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ValueError(f"policy must be one of {POLICIES}, got {self.policy!r}")
        if self.episodes <= 0:
            raise ValueError(f"episodes must be positive, got {self.episodes}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.seed < 0:
            raise ValueError(f"seed must be non-negative, got {self.seed}")
        if (self.policy == "predictor") != (self.predictor is not None):
            raise ValueError("give --predictor MODULE:FACTORY exactly when --policy predictor")
        if self.predictor_kwargs and self.predictor is None:
            raise ValueError(
                f"predictor_kwargs {self.predictor_kwargs!r} given without --predictor"
            )
        json.dumps(self.env_kwargs)  # kwargs must be JSON-serialisable: fail early if not
        json.dumps(self.predictor_kwargs)

    @property
    def out_path(self) -> Path:
        if self.out is not None:
            return Path(self.out)
        name = self.env.split("/")[-1]
        return Path("reports/eval") / f"{name}_{self.policy}_{self.split}.json"

    def make_kwargs(self) -> dict[str, Any]:
        return {**self.env_kwargs, "split": self.split}


@dataclass(frozen=True)
class EvalResult:
    """A finished evaluation (``summary`` is what the JSON holds besides the records)."""

    summary: dict[str, Any]
    records: list[dict[str, Any]]
    out: Path


def _rate(records: list[dict[str, Any]]) -> dict[str, Any]:
    n, k = len(records), sum(bool(r["success"]) for r in records)
    lo, hi = wilson_interval(k, n)
    return {"episodes": n, "successes": k, "success_rate": k / n if n else 0.0, "ci95": [lo, hi]}


def load_predictor(
    spec: str, kwargs: dict[str, Any] | None = None
) -> Predictor | InformedPredictor:
    """Call ``module:factory(**kwargs)`` and return the (possibly informed) predictor it makes."""
    module, _, attr = spec.partition(":")
    if not module or not attr:
        raise ValueError(f"--predictor must be MODULE:FACTORY, got {spec!r}")
    obj = getattr(importlib.import_module(module), attr)(**(kwargs or {}))
    if not isinstance(obj, Predictor) and not is_informed(obj):
        raise ValueError(
            f"{spec}() returned {type(obj).__name__}, which is neither a Predictor nor an "
            "InformedPredictor"
        )
    return obj


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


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
)


def _record(episode: int, seed: int, info: dict[str, Any], plan) -> dict[str, Any]:
    rec = {"episode": episode, "seed": seed}
    rec.update({k: _jsonable(info[k]) for k in RECORD_KEYS if k in info})
    rec["planned"] = bool(plan.planned)
    return rec


def _unbatch(batched: Any, i: int) -> Any:
    """Sub-environment ``i``'s entry of a vector env's obs or info."""
    if isinstance(batched, dict):
        return {k: _unbatch(v, i) for k, v in batched.items() if not k.startswith("_")}
    if isinstance(batched, (tuple, list)):
        return batched[i]
    if isinstance(batched, np.ndarray):
        v = batched[i]
        return v.item() if isinstance(v, np.generic) else v
    return batched


def _act_all(policy, obs: list[dict], infos: list[dict]) -> tuple[np.ndarray, list]:
    """Actions and plan infos for a batch (one predict_batch call for a PredictorPolicy)."""
    if isinstance(policy, PredictorPolicy):
        return policy.act_batch(obs, infos), list(policy.last_batch)
    actions, plans = [], []
    for o, i in zip(obs, infos, strict=True):
        actions.append(policy(o, i))
        plans.append(policy.last)
    return np.stack(actions), plans


def run(cfg: EvalConfig) -> EvalResult:
    """Run the evaluation, write the JSON, return the result."""
    kwargs = cfg.make_kwargs()
    probe = gym.make(cfg.env, **kwargs)  # builds no scene until reset
    predictor = load_predictor(cfg.predictor, cfg.predictor_kwargs) if cfg.predictor else None
    policy = make_policy(cfg.policy, probe, seed=cfg.seed, predictor=predictor)
    records: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    if cfg.workers == 1:
        env = probe
        for i in range(cfg.episodes):
            obs, info = env.reset(seed=cfg.seed + i)
            action = policy(obs, info)
            _, _, _, _, step_info = env.step(action)
            records.append(_record(i, cfg.seed + i, step_info, policy.last))
        env.close()
    else:
        probe.close()
        # Every step ends every episode, and each batch is reset with explicit seeds.
        # Spawned workers: a forked child of a process that has rendered can hang in EGL.
        venv = gym.make_vec(
            cfg.env,
            num_envs=cfg.workers,
            vectorization_mode="async",
            vector_kwargs={
                "autoreset_mode": gym.vector.AutoresetMode.DISABLED,
                "context": "spawn",
                "shared_memory": False,  # gymnasium 1.4 returns a stale Text from shared memory
            },
            **kwargs,
        )
        try:
            for start in range(0, cfg.episodes, cfg.workers):
                seeds = [cfg.seed + start + j for j in range(cfg.workers)]
                obs_b, info_b = venv.reset(seed=seeds)
                obs = [_unbatch(obs_b, j) for j in range(cfg.workers)]
                infos = [_unbatch(info_b, j) for j in range(cfg.workers)]
                actions, plans = _act_all(policy, obs, infos)
                _, _, _, _, step_b = venv.step(actions.astype(np.float32))
                for j in range(min(cfg.workers, cfg.episodes - start)):
                    records.append(_record(start + j, seeds[j], _unbatch(step_b, j), plans[j]))
        finally:
            venv.close()
    seconds = time.perf_counter() - t0
    summary = _summarise(cfg, records, seconds)
    # Told the true category and affordance (an informed reference), not a question reader.
    summary["informed"] = bool(getattr(policy, "informed", False))
    out = write_json(cfg.out_path, {**summary, "records": records})
    return EvalResult(summary, records, Path(out))


def _summarise(cfg: EvalConfig, records: list[dict[str, Any]], seconds: float) -> dict[str, Any]:
    by_cat: dict[str, list] = defaultdict(list)
    by_aff: dict[str, list] = defaultdict(list)
    for r in records:
        by_cat[r["category"]].append(r)
        by_aff[r["affordance"]].append(r)
    dists = [r["distance_to_region"] for r in records if r.get("distance_to_region") is not None]
    return {
        "env": cfg.env,
        "policy": cfg.policy,
        "predictor": cfg.predictor,
        "predictor_kwargs": cfg.predictor_kwargs,
        "split": cfg.split,
        "seed": cfg.seed,
        "workers": cfg.workers,
        "env_kwargs": cfg.make_kwargs(),
        **_rate(records),
        "planned_rate": float(np.mean([r["planned"] for r in records])),
        "mean_distance_to_region": float(np.mean(dists)) if dists else None,
        "per_category": {c: _rate(v) for c, v in sorted(by_cat.items())},
        "per_affordance": {a: _rate(v) for a, v in sorted(by_aff.items())},
        "seconds": seconds,
        "episodes_per_second": len(records) / seconds if seconds > 0 else None,
    }


def format_summary(result: EvalResult) -> str:
    """The printed report: overall rate with its 95% interval, then per category."""
    s = result.summary
    lo, hi = s["ci95"]
    lines = [
        f"{s['env']}  policy={s['policy']}  split={s['split']}  episodes={s['episodes']}",
        *(
            ["informed reference: told each episode's true category and affordance"]
            if s.get("informed")
            else []
        ),
        f"success {s['success_rate']:.3f}  (95% Wilson CI {lo:.3f}-{hi:.3f}; {s['successes']}/{s['episodes']})",
        "per category:",
    ]
    width = max(len(c) for c in s["per_category"])
    for c, r in s["per_category"].items():
        clo, chi = r["ci95"]
        lines.append(
            f"  {c:<{width}}  {r['successes']:>4}/{r['episodes']:<4} {r['success_rate']:.3f}  ({clo:.3f}-{chi:.3f})"
        )
    lines.append(f"{s['episodes_per_second']:.2f} episodes/s; wrote {result.out}")
    return "\n".join(lines)


# ------------------------------------------------------------------ the CLI
# (the arguments are defined in envs.commands, which the affsim CLI loads)


def config_from_args(args: argparse.Namespace) -> EvalConfig:
    """The EvalConfig of parsed ``eval-policy`` arguments."""
    try:
        kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as err:
        raise ValueError(f"--env-kwargs is not valid JSON: {err}") from None
    if not isinstance(kwargs, dict):
        raise ValueError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
    if args.categories:
        kwargs["categories"] = [c for c in args.categories.split(",") if c]
    if args.instruction_split:
        kwargs["instruction_split"] = args.instruction_split
    try:
        predictor_kwargs = json.loads(args.predictor_kwargs)
    except json.JSONDecodeError as err:
        raise ValueError(f"--predictor-kwargs is not valid JSON: {err}") from None
    if not isinstance(predictor_kwargs, dict):
        raise ValueError(f"--predictor-kwargs must be a JSON object, got {args.predictor_kwargs!r}")
    return EvalConfig(
        env=args.env,
        policy=args.policy,
        episodes=args.episodes,
        split=args.split,
        seed=args.seed,
        workers=args.workers,
        out=args.out,
        env_kwargs=kwargs,
        predictor=args.predictor,
        predictor_kwargs=predictor_kwargs,
    )


def check_env_kwargs(cfg: EvalConfig) -> None:
    """Make ``cfg.env`` with its kwargs once: a bad one is a ``ValueError`` naming ``--env-kwargs``.

    The env's own error (a ``TypeError`` for an unknown kwarg, listing the
    valid ones, or a value of the wrong type) says what is wrong; the CLI
    prints it as one line instead of a traceback.  Builds no scene.
    """
    try:
        gym.make(cfg.env, **cfg.make_kwargs()).close()
    except (TypeError, gym.error.Error) as err:
        raise ValueError(f"--env {cfg.env} --env-kwargs {cfg.env_kwargs}: {err}") from None


def main_from_args(args: argparse.Namespace) -> str:
    """Run ``affsim eval-policy``; returns what to print."""
    cfg = config_from_args(args)
    check_env_kwargs(cfg)
    return format_summary(run(cfg))
