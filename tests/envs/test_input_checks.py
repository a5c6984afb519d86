"""Env kwargs, reset options and actions are checked up front, with errors that say what is accepted."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from affsim.envs import ENV_IDS
from affsim.envs.grasp_control_config import ControlConfig
from tests.envs.helpers import SMALL_ARTICULATED

ALL_IDS = ENV_IDS  # every registered id (importing affsim.envs registers them)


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


SMALL = {"categories": ["Mug"], "n_points": 256, "n_cameras": 1}


def small(env_id: str) -> dict:
    """SMALL, or an articulated id's own small settings (their categories have no mugs)."""
    return {**SMALL_ARTICULATED[env_id], "n_points": 256} if env_id in SMALL_ARTICULATED else SMALL


@pytest.mark.parametrize("env_id", ALL_IDS)
@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"depth_noise": math.nan}, ValueError, r"depth_noise .*<= 0\.1 m, got nan"),
        ({"depth_noise": math.inf}, ValueError, "depth_noise"),
        ({"depth_noise": 1.0}, ValueError, "depth_noise"),
        ({"dropout": math.nan}, ValueError, "dropout"),
        ({"n_points": 10**9}, ValueError, r"n_points must be a whole number in 1\.\.65536"),
        ({"n_points": 1.5}, TypeError, r"n_points must be a whole number .*got 1\.5 \(float\)"),
        ({"n_points": "512"}, TypeError, r"n_points .*got '512' \(str\)"),
        ({"n_points": True}, TypeError, r"n_points .*got True \(bool\)"),
        ({"n_cameras": 2.0}, TypeError, "n_cameras"),
        ({"objects_per_split": 2.5}, TypeError, r"objects_per_split .*1\.\.1000000, got 2\.5"),
        ({"observe_rgb": "no"}, TypeError, r"observe_rgb must be true or false, got 'no'"),
        ({"observe_depth": 1}, TypeError, "observe_depth"),
        ({"observe_normals": None}, TypeError, "observe_normals"),
        ({"camera_height": 1000}, ValueError, r"camera_height .*16\.\.960"),
        ({"render_height": 1280}, ValueError, r"render_height .*16\.\.960"),
        ({"render_width": "640"}, TypeError, "render_width"),
        ({"max_cached_scenes": 0.5}, TypeError, "max_cached_scenes"),
        ({"elevation": [30, math.nan]}, ValueError, "elevation"),
        ({"elevation": 30}, ValueError, "elevation"),
        ({"placement_range": "0.1"}, TypeError, "placement_range"),
    ],
)
def test_bad_kwargs_are_clear_errors(env_id: str, kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        gym.make(env_id, **kwargs)


def test_the_sensor_bounds_its_own_fields() -> None:
    from affsim.sim.sensors import CameraConfig

    with pytest.raises(ValueError, match="n_points"):
        CameraConfig(n_points=10**9)
    with pytest.raises(ValueError, match="depth_noise"):
        CameraConfig(depth_noise=math.nan)
    with pytest.raises(TypeError, match="width"):
        CameraConfig(width=320.5)


def test_good_kwargs_are_normalised_to_plain_types() -> None:
    cfg = gym.make("affsim/Touch-v0", n_points=np.int64(512), observe_rgb=np.bool_(True))
    c = cfg.unwrapped.config
    assert type(c.n_points) is int and type(c.observe_rgb) is bool and c.n_points == 512


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_actions_must_have_exactly_the_space_shape(env_id: str) -> None:
    env = gym.make(env_id, **small(env_id)).unwrapped
    env.reset(seed=0)
    (d,) = env.action_space.shape
    for shape in ((1, d), (d, 1), (d + 1,), ()):
        with pytest.raises(ValueError, match=rf"exactly the action space's shape \({d},\)"):
            env.step(np.zeros(shape, dtype=np.float32))
    if d % 2 == 0:  # a (2, d/2) array holds d values but is not a (d,) action
        with pytest.raises(ValueError, match="shape"):
            env.step(np.zeros((2, d // 2), dtype=np.float32))
    with pytest.raises(TypeError, match="action"):
        env.step(["a"] * d)
    env.close()


def test_decoding_refuses_a_reshaped_action() -> None:
    from affsim.envs.actions import Workspace, decode_touch

    ws = Workspace(np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match=r"shape \(6,\).*got shape \(2, 3\)"):
        decode_touch(np.zeros((2, 3)), ws)


@pytest.mark.parametrize("env_id", ALL_IDS)
@pytest.mark.parametrize(
    ("options", "error", "match"),
    [
        ({"object_index": 1.7}, TypeError, r"reset option 'object_index' .*0\.\.9, got 1\.7"),
        ({"object_index": 10}, ValueError, r"reset option 'object_index' .*0\.\.9, got 10"),
        ({"object_index": True}, TypeError, "'object_index'"),
        ({"question": 5}, TypeError, r"reset option 'question' must be a string.*got 5"),
        ({"question": ""}, ValueError, "reset option 'question'"),
        ({"question": "caf\u00e9?"}, ValueError, "reset option 'question'"),
        ({"category": 5}, TypeError, r"reset option 'category' .*\(Mug\), got 5"),
        ({"category": "Spaceship"}, ValueError, r"reset option 'category' .*got 'Spaceship'"),
        ({"category": "Knife"}, ValueError, r"reset option 'category' .*\(Mug\), got 'Knife'"),
        ({"affordance": "cut"}, ValueError, r"reset option 'affordance' .*for Mug.*got 'cut'"),
        ({"affordance": ["grasp"]}, TypeError, "reset option 'affordance'"),
        ({"colour": "red"}, ValueError, "unknown reset options"),
    ],
)
def test_bad_reset_options_name_the_option(
    env_id: str, options: dict, error: type, match: str
) -> None:
    settings = small(env_id)
    env = gym.make(env_id, **settings, objects_per_split=10).unwrapped
    # The messages name the env's own categories (Mug here, a microwave on Open-v0).
    with pytest.raises(error, match=match.replace("Mug", settings["categories"][0])):
        env.reset(seed=0, options=options)


def test_reset_options_must_be_a_dict() -> None:
    env = gym.make("affsim/Touch-v0", **SMALL).unwrapped
    with pytest.raises(TypeError, match="reset options must be a dict"):
        env.reset(seed=0, options=["category"])  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("env_kwargs", "match"),
    [('{"foo": 1}', r"\['foo'\]; valid: .*n_points"), ('{"n_points": "512"}', "n_points")],
)
def test_eval_policy_bad_env_kwargs_is_one_line_exit_2(
    env_kwargs: str, match: str, capsys, tmp_path
) -> None:
    import re

    from affsim.cli import main

    argv = ["eval-policy", "--env-kwargs", env_kwargs, "--episodes", "1"]
    assert main([*argv, "-o", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert err.startswith("affsim eval-policy: error: ") and re.search(match, err)
    assert not (tmp_path / "x.json").exists()
