"""The "env kwargs" group: bad ``gym.make`` keyword arguments for Touch-v0 and Grasp-v0."""

from __future__ import annotations

import math
from pathlib import Path

from affsim.benchmarks.bad_inputs.base import Case, add_case, must_raise
from affsim.benchmarks.bad_inputs.env_actions import ONE_STEP

KWARG_CASES: list[tuple[str, dict, str]] = [
    ("unknown kwarg", {"colour": "red"}, "colour"),
    ("n_points 1e9", {"n_points": 10**9}, "n_points"),
    ("n_points 0", {"n_points": 0}, "n_points"),
    ("n_points 1.5", {"n_points": 1.5}, "n_points"),
    ("n_points '512'", {"n_points": "512"}, "n_points"),
    ("n_points True", {"n_points": True}, "n_points"),
    ("n_cameras 0", {"n_cameras": 0}, "n_cameras"),
    ("n_cameras 100", {"n_cameras": 100}, "n_cameras"),
    ("categories unknown", {"categories": ["Spaceship"]}, "Spaceship"),
    ("categories number", {"categories": 5}, "categories"),
    ("affordances unknown", {"affordances": ["fly"]}, "fly"),
    ("split dev", {"split": "dev"}, "split"),
    ("objects_per_split 0", {"objects_per_split": 0}, "objects_per_split"),
    ("objects_per_split 2.5", {"objects_per_split": 2.5}, "objects_per_split"),
    ("instruction_split x", {"instruction_split": "x"}, "instruction_split"),
    ("style x", {"style": "x"}, "style"),
    ("sampler x", {"sampler": "x"}, "sampler"),
    ("elevation nan", {"elevation": [30, math.nan]}, "elevation"),
    ("elevation scalar", {"elevation": 30}, "elevation"),
    ("elevation reversed", {"elevation": [70, 25]}, "elevation"),
    ("elevation 200 deg", {"elevation": [10, 200]}, "elevation"),
    ("depth_noise nan", {"depth_noise": math.nan}, "depth_noise"),
    ("depth_noise -1", {"depth_noise": -1.0}, "depth_noise"),
    ("dropout 1.5", {"dropout": 1.5}, "dropout"),
    ("camera_width 0", {"camera_width": 0}, "camera_width"),
    ("camera_height 1000", {"camera_height": 1000}, "camera_height"),
    ("placement_range 5", {"placement_range": 5.0}, "placement_range"),
    ("placement_range nan", {"placement_range": math.nan}, "placement_range"),
    ("touch_standoff inf", {"touch_standoff": math.inf}, "touch_standoff"),
    ("touch_reach 0", {"touch_reach": 0.0}, "touch_reach"),
    ("observe_rgb 'no'", {"observe_rgb": "no"}, "observe_rgb"),
    ("max_cached_scenes 0", {"max_cached_scenes": 0}, "max_cached_scenes"),
    ("render_mode bogus", {"render_mode": "bogus"}, "render_mode"),
    ("task kwarg", {"task": "touch"}, "task"),
]


def add_cases() -> None:
    """Add the env kwargs cases to ``CASES``."""

    for env_id in ONE_STEP:
        short = env_id.split("/")[1]
        for label, kw, match in KWARG_CASES:

            def fn(work: Path, env_id=env_id, kw=kw):
                import gymnasium as gym

                import affsim.envs  # noqa: F401

                def make():
                    env = gym.make(env_id, **kw)
                    env.reset(seed=0)
                    return env

                return must_raise(make)

            add_case(Case(f"{short}: {label}", "env kwargs", fn, match))

    def grasp_only_category(work: Path):
        import gymnasium as gym

        import affsim.envs  # noqa: F401

        return must_raise(lambda: gym.make("affsim/Grasp-v0", categories=["Door"]))

    add_case(
        Case("Grasp-v0: a category with no grasp task", "env kwargs", grasp_only_category, "Door")
    )
