"""Evaluate a policy on an affsim env: success rate with a 95% Wilson interval.

``affsim eval-policy --env affsim/Grasp-v0 --policy oracle --episodes 100 --split test``

``--predictor MODULE:FACTORY [--predictor-kwargs JSON]`` (``--policy
predictor`` is implied) drives the planner with ``FACTORY(**kwargs)``: a
Predictor, or an informed reference
(:class:`affsim.envs.predictor.InformedPredictor`, e.g.
``affsim.benchmarks.references:whole_object`` or ``:category_prior``) that is told
each episode's true category and affordance; the summary's ``informed`` says
which.  ``MODULE`` is found on ``sys.path`` or in the current directory, or is
a file: ``./mypred.py:Factory`` (:mod:`affsim.plugins`).  From Python,
``evaluate_policy("affsim/Touch-v0", predictor=obj, episodes=10)`` takes the
object itself.

Episode ``i`` is ``env.reset(seed=cfg.seed + i)``, so the episodes (objects,
questions, poses, views) are the same for every policy and every number of
workers; ``workers > 1`` runs them in an ``AsyncVectorEnv``.  A tqdm bar shows
episodes/s and the running success; each finished episode's record is
appended to ``OUT.jsonl`` beside the summary (:mod:`affsim.envs.episode_log`), and
``resume=True`` (``--resume``) continues a stopped run from it with the
records an uninterrupted run gives.  The summary and every record are written
as JSON (atomically) at the end.

Outputs are named by what made them (:attr:`EvalConfig.out_path`):
``reports/eval/{env}_{policy}_{split}_seed{seed}.json`` where ``policy`` is
``oracle``, ``random`` or ``predictor-{name}`` (``predictor-mypred.Factory``),
with ``_{instruction_split}`` added when it is not the default.  An existing
output is never replaced silently: ``overwrite=True`` (``--overwrite``)
replaces it, ``resume=True`` continues it, and otherwise it is a
``FileExistsError`` naming both.

With ``workers > 1``, a worker of the vector env that dies (killed, out of
memory) or stops answering loses nothing: the finished records are in the
JSONL already, and the unfinished batch is run again in a fresh vector env
(the same seeds and the same policy draws, so the records are the ones an
uninterrupted run gives), up to ``worker_retries`` times in a row; after that
:class:`WorkerDied` names ``--resume``.

The config lives in :mod:`affsim.envs.eval_config` and the episode loop in
:mod:`affsim.envs.eval_episodes`; this module checks the inputs, runs the
episodes, summarises the records and holds the CLI's entry points.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from affsim import envs  # noqa: F401  (registers the ids)
from affsim.envs.episode_log import EpisodeLog
from affsim.envs.eval_config import EvalConfig, default_instruction_split, safe_name
from affsim.envs.eval_episodes import RECORD_KEYS, Progress, WorkerDied, run_episodes
from affsim.envs.policies import make_policy
from affsim.envs.predictor import InformedPredictor, Predictor, is_informed
from affsim.envs.registration import ENV_IDS, ONE_STEP_ENV_IDS
from affsim.io import jsonable, write_json
from affsim.plugins import call_factory
from affsim.sim.scoring import wilson_interval

# The config lives in affsim.envs.eval_config and the episode loop in
# affsim.envs.eval_episodes; this module stays the public home of both.
__all__ = [
    "RECORD_KEYS",
    "EvalConfig",
    "EvalResult",
    "WorkerDied",
    "check_env",
    "check_env_kwargs",
    "check_output",
    "config_from_args",
    "default_instruction_split",
    "evaluate_policy",
    "format_summary",
    "load_predictor",
    "main_from_args",
    "run",
    "safe_name",
]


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


def _check_predictor(obj: object, what: str) -> Predictor | InformedPredictor:
    # a class has the methods too: a factory left uncalled must not pass as a predictor
    if isinstance(obj, type) or (not isinstance(obj, Predictor) and not is_informed(obj)):
        raise ValueError(
            f"{what} is a {type(obj).__name__}, which is neither a Predictor nor an "
            "InformedPredictor (it needs predict and predict_batch, or predict_item)"
        )
    return obj


def load_predictor(
    spec: str, kwargs: dict[str, Any] | None = None
) -> Predictor | InformedPredictor:
    """Call ``FACTORY(**kwargs)`` of ``MODULE:FACTORY`` or ``PATH.py:FACTORY``; return what it makes.

    ``MODULE`` is imported from ``sys.path`` or the current directory; a file
    path (``./mypred.py``) is loaded as it is (:func:`affsim.plugins.resolve`).

    Raises:
        ValueError: the spec cannot be resolved, or the factory made neither a
            Predictor nor an InformedPredictor.
        FileNotFoundError: the file of a ``PATH.py:FACTORY`` spec does not exist.
    """
    return _check_predictor(call_factory(spec, kwargs), f"{spec}()'s result")


def _header(cfg: EvalConfig) -> dict[str, Any]:
    # what makes the records: a resumed run must match it (episodes and workers change none)
    # policy_rng: logs from before per-episode generators planned otherwise
    return jsonable(
        {**_settings(cfg), "env_kwargs": cfg.make_kwargs(), "policy_rng": "per-episode"}
    )


def _settings(cfg: EvalConfig) -> dict[str, Any]:
    """The run's identity as the summary and the records' header state it."""
    return {
        "env": cfg.env,
        "policy": cfg.policy,
        "predictor": cfg.predictor_name,
        "predictor_kwargs": cfg.predictor_kwargs,
        "split": cfg.split,
        "seed": cfg.seed,
    }


def run(cfg: EvalConfig, *, progress: bool | None = None) -> EvalResult:
    """Run the evaluation (or resume it), stream the records, write the JSON, return the result.

    Args:
        cfg: what to evaluate.
        progress: show the tqdm bar; None: ``cfg.progress``.
    """
    check_env(cfg.env)
    check_output(cfg)
    kwargs = cfg.make_kwargs()
    probe = gym.make(cfg.env, **kwargs)  # builds no scene until reset
    predictor = cfg.predictor
    if isinstance(predictor, str):
        predictor = load_predictor(predictor, cfg.predictor_kwargs)
    elif predictor is not None:
        _check_predictor(predictor, "predictor")
    policy = make_policy(cfg.policy, probe, seed=cfg.seed, predictor=predictor)
    # every episode is planned with its own generator: a resumed run needs no state
    log, kept, _ = EpisodeLog.open(cfg.records_path, _header(cfg), cfg.resume)
    kept = kept[: cfg.episodes]
    records: list[dict[str, Any]] = list(kept)
    resumed = len(records)
    bar = Progress(cfg, log, records, policy, cfg.progress if progress is None else progress)
    t0 = time.perf_counter()
    try:
        run_episodes(cfg, kwargs, probe, policy, bar, resumed)
    finally:
        bar.close()
    seconds = time.perf_counter() - t0
    summary = _summarise(cfg, records, seconds)
    summary["resumed_episodes"] = resumed  # episodes taken from the .jsonl, not run now
    ran = len(records) - resumed
    summary["episodes_per_second"] = ran / seconds if ran and seconds > 0 else None
    summary["records_jsonl"] = str(cfg.records_path)
    # Told the true category and affordance (an informed reference), not a question reader.
    summary["informed"] = bool(getattr(policy, "informed", False))
    out = write_json(cfg.out_path, {**summary, "records": records})
    return EvalResult(summary, records, Path(out))


def check_output(cfg: EvalConfig) -> None:
    """Refuse to replace an earlier run's output unless told (``overwrite``) or resuming.

    Raises:
        FileExistsError: ``cfg.out_path`` or its .jsonl exists, naming
            ``--overwrite`` and ``--resume``.
    """
    if cfg.overwrite or cfg.resume:
        return
    there = [p for p in (cfg.out_path, cfg.records_path) if p.exists()]
    if there:
        raise FileExistsError(
            f"{there[0]} exists (an earlier run's results): give --overwrite (overwrite=True) "
            "to replace it, --resume (resume=True) to continue a stopped run, or another --out"
        )


def evaluate_policy(
    env: str = "affsim/Grasp-v1",
    predictor: Any = None,
    *,
    progress: bool | None = None,
    **config: Any,
) -> EvalResult:
    """Evaluate a predictor object (or a policy by name) on an env: the Python ``eval-policy``.

    ``evaluate_policy("affsim/Touch-v0", predictor=MyPredictor(), episodes=10)``

    Args:
        env: a registered env id.
        predictor: a Predictor (``predict``, ``predict_batch``), an
            InformedPredictor, a ``"MODULE:FACTORY"``/``"PATH.py:FACTORY"``
            spec, or None for the policy named by ``policy`` (default oracle).
        progress: show the tqdm bar (None: ``config["progress"]``, default True).
        **config: any other :class:`EvalConfig` field (episodes, split, seed,
            workers, out, env_kwargs, predictor_kwargs, resume, policy).

    Returns:
        The :class:`EvalResult` (the JSON and the .jsonl are written too).
    """
    return run(EvalConfig(env=env, predictor=predictor, **config), progress=progress)


def _summarise(cfg: EvalConfig, records: list[dict[str, Any]], seconds: float) -> dict[str, Any]:
    by_cat: dict[str, list] = defaultdict(list)
    by_aff: dict[str, list] = defaultdict(list)
    for r in records:
        by_cat[r["category"]].append(r)
        by_aff[r["affordance"]].append(r)
    dists = [r["distance_to_region"] for r in records if r.get("distance_to_region") is not None]
    return {
        **_settings(cfg),
        "workers": cfg.workers,
        "env_kwargs": cfg.make_kwargs(),
        **_rate(records),
        "planned_rate": float(np.mean([r["planned"] for r in records])),
        "mean_distance_to_region": float(np.mean(dists)) if dists else None,
        "per_category": {c: _rate(v) for c, v in sorted(by_cat.items())},
        # episodes whose first draws hid the asked region (min_region_points), by category
        "redrawn": sum(r.get("redraws", 0) > 0 for r in records),
        "redrawn_per_category": {
            c: sum(r.get("redraws", 0) > 0 for r in v) for c, v in sorted(by_cat.items())
        },
        "per_affordance": {a: _rate(v) for a, v in sorted(by_aff.items())},
        **_articulated(records),
        "seconds": seconds,
        "episodes_per_second": len(records) / seconds if seconds > 0 else None,
    }


def _articulated(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Open-v0/Push-v0 summaries (records with ``joint_kind``); nothing for the other ids.

    ``per_joint_kind``: success by the kind of joint that moved most ("hinge",
    "slide"; "none" when no region joint was found); ``moved_enough_rate``: the
    share whose joint moved as far as success needs (the region aside);
    ``stops``: how many pulls or pushes ended for each reason.
    """
    moving = [r for r in records if "joint_kind" in r]
    if not moving:
        return {}
    by_kind: dict[str, list] = defaultdict(list)
    stops: dict[str, int] = defaultdict(int)
    for r in moving:
        by_kind[r["joint_kind"] or "none"].append(r)
        stops[str(r.get("stop") or "none")] += 1
    moved = [bool(r.get("terms", {}).get("moved_enough")) for r in moving]
    return {
        "per_joint_kind": {k: _rate(v) for k, v in sorted(by_kind.items())},
        "moved_enough_rate": float(np.mean(moved)),
        "stops": dict(sorted(stops.items())),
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
    redrawn = s.get("redrawn_per_category", {})
    for c, r in s["per_category"].items():
        clo, chi = r["ci95"]
        lines.append(
            f"  {c:<{width}}  {r['successes']:>4}/{r['episodes']:<4} {r['success_rate']:.3f}  ({clo:.3f}-{chi:.3f})"
            + (f"  {redrawn[c]} redrawn" if redrawn.get(c) else "")
        )
    if s.get("redrawn"):
        lines.append(f"{s['redrawn']} episodes redrawn: their first draws hid the asked region")
    if s.get("per_joint_kind"):
        lines.append(
            "per joint kind: "
            + ", ".join(
                f"{k} {r['successes']}/{r['episodes']}" for k, r in s["per_joint_kind"].items()
            )
            + f"; moved far enough {s['moved_enough_rate']:.3f}; stopped by "
            + ", ".join(f"{k} {n}" for k, n in s["stops"].items())
        )
    rate = s["episodes_per_second"]
    resumed = s.get("resumed_episodes") or 0
    lines.append(
        (f"{rate:.2f} episodes/s" if rate is not None else "no episodes run")
        + (f" ({resumed} resumed from {s['records_jsonl']})" if resumed else "")
        + f"; wrote {result.out}"
    )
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
    try:
        predictor_kwargs = json.loads(args.predictor_kwargs)
    except json.JSONDecodeError as err:
        raise ValueError(f"--predictor-kwargs is not valid JSON: {err}") from None
    if not isinstance(predictor_kwargs, dict):
        raise ValueError(f"--predictor-kwargs must be a JSON object, got {args.predictor_kwargs!r}")
    return EvalConfig(
        env=args.env,
        policy=args.policy,
        resume=bool(getattr(args, "resume", False)),
        overwrite=bool(getattr(args, "overwrite", False)),
        instruction_split=args.instruction_split or None,
        progress=not getattr(args, "no_progress", False),
        episodes=args.episodes,
        split=args.split,
        seed=args.seed,
        workers=args.workers,
        backend=getattr(args, "backend", "local"),
        address=getattr(args, "address", None),
        out=args.out,
        env_kwargs=kwargs,
        predictor=args.predictor,
        predictor_kwargs=predictor_kwargs,
    )


def check_env(env_id: str) -> None:
    """``env_id`` must be a registered one-step env: else a ``ValueError`` saying what to use."""
    if not isinstance(env_id, str) or env_id not in gym.registry:
        ids = sorted(i for i in gym.registry if i.startswith("affsim/")) or list(ENV_IDS)
        raise ValueError(
            f"--env {env_id!r} is not a registered env id; the affsim ids are: {', '.join(ids)}"
        )
    if env_id in ENV_IDS and env_id not in ONE_STEP_ENV_IDS:
        raise ValueError(
            f"--env {env_id} is a multi-step control env (an RL agent moves the gripper step by "
            "step), and eval-policy's policies plan one whole action per episode: use --env "
            "affsim/Grasp-v1 (the same grasp-and-lift task in one step) or affsim/Touch-v1; "
            "train and evaluate RL agents on GraspControl-v0 with python -m affsim.benchmarks.rl"
        )


def check_env_kwargs(cfg: EvalConfig) -> None:
    """Make ``cfg.env`` with its kwargs once: a bad one is a ``ValueError`` naming ``--env-kwargs``.

    The env's own error (a ``TypeError`` for an unknown kwarg, listing the
    valid ones, or a value of the wrong type) says what is wrong; the CLI
    prints it as one line instead of a traceback.  Builds no scene.
    """
    check_env(cfg.env)
    try:
        gym.make(cfg.env, **cfg.make_kwargs()).close()
    except (TypeError, ValueError, gym.error.Error) as err:
        # gymnasium re-raises a TypeError with "... was raised from the environment
        # creator for ID with kwargs (...)": the kwargs are named here already
        message = str(err).split(" was raised from the environment creator")[0]
        raise ValueError(f"--env {cfg.env} --env-kwargs {cfg.env_kwargs}: {message}") from None


def main_from_args(args: argparse.Namespace) -> str:
    """Run ``affsim eval-policy``; returns what to print."""
    cfg = config_from_args(args)
    check_env_kwargs(cfg)
    return format_summary(run(cfg))
