"""The configuration of ``affsim eval-policy``: :class:`EvalConfig` and its names.

The one job of this module: what an evaluation is asked to run (env, policy,
predictor, episodes, split, seed, workers, outputs), validated, and the file
names its outputs get.  :mod:`affsim.envs.evaluate` runs it and re-exports
everything here.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from affsim.envs.policies import POLICIES
from affsim.plugins import predictor_label, spec_name
from affsim.ray_backend import BACKENDS, check_backend

__all__ = ["BACKENDS", "EvalConfig", "default_instruction_split", "safe_name"]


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
    # "local" (this process or an AsyncVectorEnv of `workers`) or "ray" (seeded
    # chunks of episodes as Ray tasks on `workers` CPUs: envs/eval_ray.py); the
    # same records either way
    backend: str = "local"
    # ray: None starts a local Ray with `workers` CPUs; "auto" or "ray://HOST:PORT"
    # joins a running cluster
    address: str | None = None

    def __post_init__(self) -> None:
        if self.policy is None:
            object.__setattr__(self, "policy", "oracle" if self.predictor is None else "predictor")
        if self.policy not in POLICIES:
            raise ValueError(f"policy must be one of {POLICIES}, got {self.policy!r}")
        if self.episodes <= 0:
            raise ValueError(f"episodes must be positive, got {self.episodes}")
        check_backend(self.backend, self.address, self.workers)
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
