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
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import re
import sys
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector.async_vector_env import AsyncState
from tqdm import tqdm

from affsim import envs  # noqa: F401  (registers the ids)
from affsim.envs.episode_log import EpisodeLog
from affsim.envs.policies import POLICIES, PredictorPolicy, make_policy
from affsim.envs.predictor import InformedPredictor, Predictor, is_informed
from affsim.envs.registration import ASYNC_VECTOR_KWARGS, ENV_IDS, ONE_STEP_ENV_IDS
from affsim.io import jsonable, write_json
from affsim.plugins import call_factory, predictor_label, spec_name
from affsim.sim.scoring import wilson_interval


@dataclass(frozen=True)
class EvalConfig:
    """``affsim eval-policy``."""

    env: str = "affsim/Grasp-v1"  # registered env id
    policy: str | None = (
        None  # "random", "oracle" or "predictor"; None: predictor if given, else oracle
    )
    episodes: int = 100  # episodes to run
    split: str = "test"  # object split (overrides env_kwargs["split"])
    seed: int = 0  # episode i is reset(seed=seed + i); the policy is seeded with it too
    workers: int = 1  # sub-environments; > 1 runs an AsyncVectorEnv
    # JSON path; None: reports/eval/{env}_{policy}_{split}_seed{seed}.json (see out_path)
    out: str | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # further env kwargs (JSON values)
    # "MODULE:FACTORY" or "PATH.py:FACTORY" returning a Predictor, or a Predictor
    # (or InformedPredictor) object itself (policy "predictor")
    predictor: Any = None
    predictor_kwargs: dict[str, Any] = field(default_factory=dict)  # the factory's kwargs (JSON)
    resume: bool = False  # continue the records in out_path's .jsonl (same settings) if any
    overwrite: bool = False  # replace an existing out_path (else an existing one is an error)
    progress: bool = True  # a tqdm bar on stderr: episodes/s and the running success
    # Questions: train/closed/paraphrase/open; None: env_kwargs' if given, else
    # closed (the held-out questions; train on the train split), as eval-seg.
    instruction_split: str | None = None
    # workers > 1: fresh vector envs tried for one batch whose worker died, before giving up
    worker_retries: int = 2
    worker_timeout_s: float = 900.0  # a worker silent this long (reset or step) counts as dead

    def __post_init__(self) -> None:
        if self.policy is None:
            object.__setattr__(self, "policy", "oracle" if self.predictor is None else "predictor")
        if self.policy not in POLICIES:
            raise ValueError(f"policy must be one of {POLICIES}, got {self.policy!r}")
        if self.episodes <= 0:
            raise ValueError(f"episodes must be positive, got {self.episodes}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.seed < 0:
            raise ValueError(f"seed must be non-negative, got {self.seed}")
        if (self.policy == "predictor") != (self.predictor is not None):
            raise ValueError(
                f"give --predictor MODULE:FACTORY exactly when --policy predictor (got --policy "
                f"{self.policy} and --predictor {self.predictor_name})"
            )
        if isinstance(self.predictor, str) and not self.predictor:
            raise ValueError("predictor must be a non-empty MODULE:FACTORY string, got ''")
        if self.predictor_kwargs and self.predictor is None:
            raise ValueError(
                f"predictor_kwargs {self.predictor_kwargs!r} given without --predictor"
            )
        if self.predictor_kwargs and not isinstance(self.predictor, str):
            raise ValueError(
                f"predictor_kwargs {self.predictor_kwargs!r} need a MODULE:FACTORY predictor, "
                "not an object"
            )
        if self.resume and self.overwrite:
            raise ValueError("give --resume (continue OUT) or --overwrite (replace it), not both")
        if self.worker_retries < 0:
            raise ValueError(f"worker_retries must be >= 0, got {self.worker_retries}")
        if not self.worker_timeout_s > 0:
            raise ValueError(f"worker_timeout_s must be positive, got {self.worker_timeout_s}")
        given = self.env_kwargs.get("instruction_split")
        if self.instruction_split is not None and given not in (None, self.instruction_split):
            raise ValueError(
                f"instruction_split {self.instruction_split!r} and env_kwargs' "
                f"instruction_split {given!r} differ: give one"
            )
        json.dumps(self.env_kwargs)  # kwargs must be JSON-serialisable: fail early if not
        json.dumps(self.predictor_kwargs)

    @property
    def questions(self) -> str:
        """The instruction split asked: given, or closed (train on the train split)."""
        given = self.instruction_split or self.env_kwargs.get("instruction_split")
        return given or default_instruction_split(self.split)

    @property
    def policy_name(self) -> str:
        """``oracle``, ``random`` or ``predictor-NAME`` (a spec's ``module.Factory``), for file names."""
        if self.policy != "predictor":
            return str(self.policy)
        p = self.predictor
        return "predictor-" + (spec_name(p) if isinstance(p, str) else predictor_label(p))

    @property
    def out_path(self) -> Path:
        """The summary JSON: ``out``, or a name of env, policy, split, seed (and questions)."""
        if self.out is not None:
            return Path(self.out)
        parts = [self.env.split("/")[-1], self.policy_name, self.split, f"seed{self.seed}"]
        if self.questions != default_instruction_split(self.split):
            parts.append(self.questions)
        return Path("reports/eval") / f"{'_'.join(safe_name(p) for p in parts)}.json"

    @property
    def records_path(self) -> Path:
        """The JSONL the records stream to, beside the summary."""
        return self.out_path.with_suffix(".jsonl")

    @property
    def predictor_name(self) -> str | None:
        """The spec as given, or a predictor object's name (its ``name``, else a short repr)."""
        if self.predictor is None or isinstance(self.predictor, str):
            return self.predictor
        return predictor_label(self.predictor)

    def make_kwargs(self) -> dict[str, Any]:
        return {**self.env_kwargs, "split": self.split, "instruction_split": self.questions}


def default_instruction_split(split: str) -> str:
    """The questions both evaluators ask by default: closed, or train on the train split."""
    return "train" if split == "train" else "closed"


def safe_name(text: str) -> str:
    """``text`` with every run of characters other than letters, digits, ``.``, ``-``, ``_`` as ``_``."""
    return re.sub(r"[^\w.-]+", "_", text).strip("_.") or "eval"


class WorkerDied(RuntimeError):
    """A worker of the vector env died again and again on the same batch (message names --resume)."""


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
)


def _record(episode: int, seed: int, info: dict[str, Any], plan) -> dict[str, Any]:
    rec = {"episode": episode, "seed": seed}
    rec.update({k: jsonable(info[k]) for k in RECORD_KEYS if k in info})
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


def _header(cfg: EvalConfig) -> dict[str, Any]:
    # what makes the records: a resumed run must match it (episodes and workers change none)
    return jsonable({**_settings(cfg), "env_kwargs": cfg.make_kwargs()})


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


class _Progress:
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
        rng = getattr(self.policy, "rng", None)
        self.log.write(new, len(self.records), rng.bit_generator.state if rng else None)
        self._postfix()
        self.bar.update(len(new))

    def close(self) -> None:
        self.bar.close()
        self.log.close()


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
    log, kept, rng_state = EpisodeLog.open(cfg.records_path, _header(cfg), cfg.resume)
    kept = kept[: cfg.episodes]
    if rng_state is not None and getattr(policy, "rng", None) is not None:
        policy.rng.bit_generator.state = rng_state  # draws as if episodes 0..k-1 had run here
    records: list[dict[str, Any]] = list(kept)
    resumed = len(records)
    bar = _Progress(cfg, log, records, policy, cfg.progress if progress is None else progress)
    t0 = time.perf_counter()
    try:
        _episodes(cfg, kwargs, probe, policy, bar, resumed)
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


def _episodes(cfg: EvalConfig, kwargs: dict, probe, policy, bar: _Progress, start: int) -> None:
    """Run episodes ``start .. cfg.episodes - 1``, handing each finished one to ``bar``."""
    if start >= cfg.episodes:
        probe.close()
        return
    if cfg.workers == 1:
        env = probe
        try:
            for i in range(start, cfg.episodes):
                obs, info = env.reset(seed=cfg.seed + i)
                action = policy(obs, info)
                _, _, _, _, step_info = env.step(action)
                bar.add([_record(i, cfg.seed + i, step_info, policy.last)])
        finally:
            env.close()
    else:
        probe.close()
        _vector_episodes(cfg, kwargs, policy, bar, start)


# What a dead worker looks like from the parent: its pipe closed (EOF, reset), or silence.
_WORKER_FAILURES = (EOFError, ConnectionError, BrokenPipeError, multiprocessing.TimeoutError)


def _make_vector_env(cfg: EvalConfig, kwargs: dict) -> gym.vector.VectorEnv:
    # Every step ends every episode, and each batch is reset with explicit seeds.
    return gym.make_vec(
        cfg.env,
        num_envs=cfg.workers,
        vectorization_mode="async",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.DISABLED, **ASYNC_VECTOR_KWARGS},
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


def _vector_episodes(cfg: EvalConfig, kwargs: dict, policy, bar: _Progress, start: int) -> None:
    """Episodes ``start ..`` in batches of ``cfg.workers``; a dead worker's batch is run again."""
    rng = getattr(policy, "rng", None)
    first, failures = start, 0
    venv = _make_vector_env(cfg, kwargs)
    try:
        while first < cfg.episodes:
            # the policy's draws before this batch: a retried batch plans exactly as the first try
            state = rng.bit_generator.state if rng is not None else None
            try:
                bar.add(_batch(cfg, venv, policy, first))
            except _WORKER_FAILURES as err:
                who = _dead_workers(venv)
                _shut(venv, failed=True)
                if rng is not None:
                    rng.bit_generator.state = state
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
                venv = _make_vector_env(cfg, kwargs)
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
    obs = [_unbatch(obs_b, j) for j in range(m)]
    infos = [_unbatch(info_b, j) for j in range(m)]
    # only the m real episodes are planned: the policy's generator then
    # draws what one worker's run would, and a resumed run continues it
    actions, plans = _act_all(policy, obs, infos)
    pad = np.repeat(actions[:1], cfg.workers - m, axis=0)
    venv.step_async(np.concatenate([actions, pad]).astype(np.float32))
    _, _, _, _, step_b = venv.step_wait(timeout=cfg.worker_timeout_s)
    return [_record(first + j, seeds[j], _unbatch(step_b, j), plans[j]) for j in range(m)]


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
    redrawn = s.get("redrawn_per_category", {})
    for c, r in s["per_category"].items():
        clo, chi = r["ci95"]
        lines.append(
            f"  {c:<{width}}  {r['successes']:>4}/{r['episodes']:<4} {r['success_rate']:.3f}  ({clo:.3f}-{chi:.3f})"
            + (f"  {redrawn[c]} redrawn" if redrawn.get(c) else "")
        )
    if s.get("redrawn"):
        lines.append(f"{s['redrawn']} episodes redrawn: their first draws hid the asked region")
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
