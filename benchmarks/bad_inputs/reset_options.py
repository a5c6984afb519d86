"""The "reset options" group: bad ``reset`` options and seeds for Touch-v0 and Grasp-v0."""

from __future__ import annotations

from pathlib import Path

from affsim.benchmarks.bad_inputs.base import SMALL, Case, add_case, must_raise
from affsim.benchmarks.bad_inputs.env_actions import ONE_STEP

OPTION_CASES: list[tuple[str, object, str]] = [
    ("object_index 1.7", {"object_index": 1.7}, "object_index"),
    ("object_index 10 of 10", {"object_index": 10}, "object_index"),
    ("object_index -1", {"object_index": -1}, "object_index"),
    ("object_index True", {"object_index": True}, "object_index"),
    ("question 5", {"question": 5}, "question"),
    ("question empty", {"question": ""}, "question"),
    ("question non-ASCII", {"question": "caf\u00e9?"}, "question"),
    ("question too long", {"question": "x" * 300}, "question"),
    ("category unknown", {"category": "Spaceship"}, "category"),
    ("category not configured", {"category": "Knife"}, "category"),
    ("affordance not of the category", {"affordance": "cut"}, "affordance"),
    ("affordance list", {"affordance": ["grasp"]}, "affordance"),
    ("unknown option", {"colour": "red"}, "colour"),
    ("options a list", ["category"], "options"),
]


def add_cases() -> None:
    """Add the reset options cases to ``CASES``."""

    for env_id in ONE_STEP:
        short = env_id.split("/")[1]
        for label, options, match in OPTION_CASES:

            def fn(work: Path, env_id=env_id, options=options):
                import gymnasium as gym

                import affsim.envs  # noqa: F401

                env = gym.make(env_id, **SMALL, objects_per_split=10)
                return must_raise(lambda: env.reset(seed=0, options=options))

            add_case(Case(f"{short}: {label}", "reset options", fn, match))
        for label, seed, match in (
            ("seed -1", -1, "seed"),
            ("seed 'a'", "a", "seed"),
            ("seed 1.5", 1.5, "seed"),
        ):

            def fn(work: Path, env_id=env_id, seed=seed):
                import gymnasium as gym

                import affsim.envs  # noqa: F401

                env = gym.make(env_id, **SMALL)
                return must_raise(lambda: env.reset(seed=seed))

            add_case(Case(f"{short}: reset {label}", "reset options", fn, match))
