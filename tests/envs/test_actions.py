"""Action codecs: round trips, clipping, defaults."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.envs.actions import (
    Workspace,
    decode_grasp,
    decode_touch,
    encode_grasp,
    encode_touch,
    unit,
)
from affsim.sim.grasp_pose import pose_from_approach_yaw

WS = Workspace.from_points(np.array([[0.0, 0.0, 0.0], [0.1, 0.2, 0.3]]))


def test_workspace_grows_the_bounding_box() -> None:
    assert np.allclose(WS.centre, [0.05, 0.1, 0.15])
    assert np.all(WS.low < 0.0) and np.all(WS.high > [0.1, 0.2, 0.3])
    assert np.allclose(WS.to_world(WS.to_normalised([0.02, 0.03, 0.04])), [0.02, 0.03, 0.04])
    with pytest.raises(ValueError, match="shape"):
        Workspace.from_points(np.zeros((0, 3)))


def test_touch_round_trip_and_clipping() -> None:
    point, direction = np.array([0.03, 0.1, 0.2]), np.array([0.0, 1.0, -1.0])
    a = encode_touch(point, direction, WS)
    assert a.dtype == np.float32 and a.shape == (6,) and np.all(np.abs(a) <= 1)
    p, d = decode_touch(a, WS)
    assert np.allclose(p, point, atol=1e-6) and np.allclose(d, direction / np.sqrt(2), atol=1e-6)
    far, _ = decode_touch(encode_touch(np.array([5.0, 0.1, 0.2]), direction, WS), WS)
    assert np.isclose(far[0], WS.high[0])


def test_zero_direction_means_straight_down() -> None:
    _, d = decode_touch(np.zeros(6, dtype=np.float32), WS)
    assert np.allclose(d, [0, 0, -1])
    assert np.allclose(unit(np.array([np.nan, 0, 0])), [0, 0, -1])


@pytest.mark.parametrize("approach", [[0, 0, -1], [1, 0, 0], [0.3, -0.5, -0.8]])
def test_grasp_round_trip(approach: list[float]) -> None:
    pose = pose_from_approach_yaw(np.array([0.05, 0.1, 0.1]), np.array(approach), 0.7, 0.05)
    a = encode_grasp(pose, WS, 0.08)
    assert a.shape == (8,) and np.all(np.abs(a) <= 1)
    back = decode_grasp(a, WS, 0.08)
    assert np.allclose(back.position, pose.position, atol=1e-6)
    assert np.allclose(back.rotation, pose.rotation, atol=1e-5)
    assert np.isclose(back.width, 0.05, atol=1e-6)


def test_bad_actions_are_rejected() -> None:
    with pytest.raises(ValueError, match="6 values"):
        decode_touch(np.zeros(5), WS)
    with pytest.raises(ValueError, match="finite"):
        decode_grasp(np.full(8, np.nan), WS, 0.08)
