"""Env kwargs, reset options and actions are checked up front, with errors that say what is accepted."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)
from envs.grasp_control import ControlConfig

ALL_IDS = ("affsim/Touch-v0", "affsim/Grasp-v0", "affsim/GraspControl-v0")


@pytest.mark.parametrize("env_id", ALL_IDS)
@pytest.mark.parametrize("name", ["touch_standoff", "touch_reach"])
@pytest.mark.parametrize("value", [math.inf, math.nan, 5.0, 0.0, -0.1])
def test_touch_distances_are_bounded_at_construction(env_id: str, name: str, value: float) -> None:
    # inf made step() sweep forever; 5 m took seconds per step.
    with pytest.raises(ValueError, match=rf"{name} must be .*0 < {name} <= 0\.5 m, got {value!r}"):
        gym.make(env_id, **{name: value})


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_touch_distances_at_the_bound_are_accepted(env_id: str) -> None:
    env = gym.make(env_id, touch_standoff=0.5, touch_reach=0.5)
    assert env.unwrapped.config.touch_standoff == 0.5


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("max_translation", math.inf),
        ("max_translation", 1.0),
        ("max_lead", math.nan),
        ("start_height", 3.0),
        ("start_jitter", math.inf),
        ("lift_target", math.inf),
        ("reach_scale", math.nan),
        ("min_lift", 2.0),
        ("hold_time", math.inf),
        ("max_rotation", 10.0),
        ("success_bonus", math.inf),
        ("reach_weight", math.nan),
    ],
)
def test_control_numbers_are_finite_and_bounded(name: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"{name} must be a finite number .*got {value!r}"):
        ControlConfig(**{name: value})
    with pytest.raises(ValueError, match=name):
        gym.make("affsim/GraspControl-v0", **{name: value})


def test_touch_primitive_refuses_an_endless_sweep() -> None:
    from affsim.sim.primitives import touch

    # Checked before the scene is used: an infinite sweep would never return.
    for bad in (math.inf, math.nan, 0.0):
        with pytest.raises(ValueError, match="max_distance"):
            touch(None, [0, 0, 0], [0, 0, -1], max_distance=bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="step"):
        touch(None, [0, 0, 0], [0, 0, -1], step=0.0)  # type: ignore[arg-type]


@pytest.mark.parametrize("env_id", ALL_IDS)
@pytest.mark.parametrize("value", [5.0, 0.41, math.nan, math.inf, -0.01])
def test_placement_range_stays_on_the_table(env_id: str, value: float) -> None:
    # At 5 m the object fell off the table; NaN was a numpy OverflowError at reset.
    with pytest.raises(ValueError, match=r"placement_range .*<= 0\.4 m.*half-extent is 1\.5 m"):
        gym.make(env_id, placement_range=value)


def test_the_widest_placement_keeps_the_object_on_the_table() -> None:
    env = gym.make(
        "affsim/Grasp-v0", categories=["Mug"], n_points=256, n_cameras=1, placement_range=0.4
    ).unwrapped
    _, info = env.reset(seed=3)
    pos, _ = env.scene.object_pose()
    assert abs(pos[2]) < 0.01 and np.allclose(pos[:2], info["object_position"][:2], atol=0.01)
    assert np.all(np.abs(info["object_position"][:2]) <= 0.4)
