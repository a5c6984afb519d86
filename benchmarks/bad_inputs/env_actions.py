"""The "env actions" group: NaN, infinite, misshapen and wrongly typed actions
for every env, steps before reset and after the episode ended, out-of-range and
integer actions (valid: checked against the clipped or float action)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from affsim.benchmarks.bad_inputs.base import SMALL, Case, add_case, must_raise


def _env(env_id: str, **kw):
    import gymnasium as gym

    import affsim.envs  # noqa: F401

    env = gym.make(env_id, **{**SMALL, **kw})
    env.reset(seed=0)
    return env


ONE_STEP = ("affsim/Touch-v0", "affsim/Grasp-v0")


def _same_info(a: dict, b: dict) -> bool:
    """Two step infos equal in every key (arrays by value)."""
    if set(a) != set(b):
        return False
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, dict) and isinstance(y, dict):
            if not _same_info(x, y):
                return False
        elif isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True):
                return False
        elif x != y and not (isinstance(x, float) and math.isnan(x) and math.isnan(y)):
            return False
    return True


ALL_IDS = (*ONE_STEP, "affsim/GraspControl-v0")


def add_cases() -> None:
    """Add the env actions cases to ``CASES``."""

    def bad(d: int):
        return {
            "nan": lambda: np.full(d, np.nan, np.float32),
            "inf": lambda: np.r_[np.inf, np.zeros(d - 1)].astype(np.float32),
            "too_long": lambda: np.zeros(d + 1, np.float32),
            "batched": lambda: np.zeros((1, d), np.float32),
            "scalar": lambda: np.float32(0.0),
            "strings": lambda: ["a"] * d,
            "none": lambda: None,
            "dict": lambda: {"point": [0, 0, 0]},
            "complex": lambda: np.zeros(d, np.complex64) + 1j,
        }

    matches = {
        "nan": "finite",
        "inf": "finite",
        "too_long": "shape",
        "batched": "shape",
        "scalar": "shape",
        "strings": "action",
        "none": "action",
        "dict": "action",
        "complex": "action",
    }
    for env_id in ALL_IDS:
        short = env_id.split("/")[1]
        for key in matches:

            def fn(work: Path, env_id=env_id, key=key):
                env = _env(env_id)
                d = env.action_space.shape[0]
                return must_raise(lambda: env.step(bad(d)[key]()))

            add_case(Case(f"{short}: action {key}", "env actions", fn, matches[key]))

    for env_id in ONE_STEP:
        short = env_id.split("/")[1]

        def clipped(work: Path, env_id=env_id):
            # Documented: values outside [-1, 1] are clipped, so 5.0 acts as 1.0.
            a = _env(env_id)
            b = _env(env_id)
            d = a.action_space.shape[0]
            big = np.full(d, 5.0, np.float32)
            one = np.ones(d, np.float32)
            ra, rb = a.step(big), b.step(one)
            same = ra[1] == rb[1] and _same_info(ra[4], rb[4])
            return bool(same), f"reward {ra[1]} and info equal to those of the clipped action"

        add_case(Case(f"{short}: action out of range (clipped)", "env actions", clipped))

        def before_reset(work: Path, env_id=env_id):
            import gymnasium as gym

            import affsim.envs  # noqa: F401

            env = gym.make(env_id, **SMALL)
            return must_raise(lambda: env.step(env.action_space.sample()))

        add_case(Case(f"{short}: step before reset", "env actions", before_reset, "reset"))

        def after_done(work: Path, env_id=env_id):
            env = _env(env_id)
            env.step(env.action_space.sample())
            return must_raise(lambda: env.step(env.action_space.sample()))

        add_case(Case(f"{short}: step after the episode ended", "env actions", after_done, "reset"))

        def int_action(work: Path, env_id=env_id):
            a, b = _env(env_id), _env(env_id)
            d = a.action_space.shape[0]
            ra = a.step(np.zeros(d, np.int64))
            rb = b.step(np.zeros(d, np.float32))
            return bool(ra[1] == rb[1]), "integer zeros act as float zeros"

        add_case(Case(f"{short}: integer action array", "env actions", int_action))
