"""The hand's box tests against an observed cloud: the capped clearance is the
uncapped one, clipped, and a known distance comes out exactly."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.hand_geometry import clearance, hand_boxes, hand_frame

SPEC = GripperSpec()


def _poses(rng: np.random.Generator, k: int):
    q = rng.normal(size=(k, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    rot = np.stack(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    ).transpose(2, 0, 1)
    return rng.uniform(-0.1, 0.1, (k, 3)), rot, rng.uniform(0.01, SPEC.max_opening, k)


@pytest.mark.parametrize("seed", range(4))
def test_capped_clearance_is_the_uncapped_one_clipped(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = rng.uniform(-0.4, 0.4, (400, 3))
    tcp, rot, width = _poses(rng, 40)
    boxes = hand_boxes(SPEC, width, 0.05, 0.002)
    full = clearance(p, tcp, rot, boxes, width, SPEC)
    assert np.isfinite(full).all() and (full < 0.05).any() and (full > 0.002).any()
    for cap in (0.002, 0.01, 0.05):
        capped = clearance(p, tcp, rot, boxes, width, SPEC, cap, hand_frame(p, tcp, rot))
        np.testing.assert_array_equal(capped, np.minimum(full, cap))


def test_clearance_of_one_point_beside_a_finger() -> None:
    # A point 3 cm past the +y finger's tip (the finger spans |y| 2-3.2 cm).
    width = np.array([0.04])
    boxes = hand_boxes(SPEC, width, 0.0, 0.0)
    z_mid = 0.5 * (SPEC.palm_face_z + SPEC.fingertip_z)
    p = np.array([[0.0, 0.026, SPEC.fingertip_z + 0.03]])
    tcp, rot = np.zeros((1, 3)), np.eye(3)[None]
    assert clearance(p, tcp, rot, boxes, width, SPEC)[0] == pytest.approx(0.03, abs=1e-6)
    assert clearance(p, tcp, rot, boxes, width, SPEC, 0.01)[0] == 0.01
    # between the pads: the grasped object, no obstacle
    inside = np.array([[0.0, 0.0, z_mid]])
    assert clearance(inside, tcp, rot, boxes, width, SPEC)[0] == np.inf


def test_hand_frame_is_the_stacked_product_to_the_bit() -> None:
    rng = np.random.default_rng(5)
    p = rng.uniform(-0.2, 0.2, (2000, 3))
    tcp, rot, _ = _poses(rng, 37)
    rot32 = rot.astype(np.float32)
    stacked = np.matmul(p.astype(np.float32)[None], rot32) - np.matmul(
        tcp.astype(np.float32)[:, None], rot32
    )
    np.testing.assert_array_equal(hand_frame(p, tcp, rot), stacked)
