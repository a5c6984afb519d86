"""Touch-v0 refuses strokes from under the table or inside an object (issue 23)."""

from __future__ import annotations

import numpy as np
import pytest

from affsim import vocab
from tests.envs.helpers import make

UP, DOWN = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])


def _stroke(env, point: np.ndarray, direction: np.ndarray) -> dict:
    _, _, _, _, info = env.step(env.unwrapped.encode_action(point, direction))
    return info


def test_a_stroke_from_under_the_table_at_a_mugs_underside_fails() -> None:
    env = make("affsim/Touch-v0", categories=["Mug"], n_points=256)
    try:
        for seed in range(3):
            env.reset(seed=seed, options={"affordance": "wrap_grasp"})
            pos, _ = env.unwrapped._episode.entry.scene.object_pose()
            info = _stroke(env, np.array([pos[0], pos[1], 0.005]), UP)
            assert not info["success"] and not info["terms"]["start_clear"]
            assert info["start_blocked"] == "below_table"
            assert not info["terms"]["hit_object"] and info["part"] == ""
    finally:
        env.close()


def test_a_stroke_down_onto_the_bare_table_reports_the_table() -> None:
    env = make("affsim/Touch-v0", categories=["Mug"], n_points=256)
    try:
        env.reset(seed=0)
        ws = env.unwrapped.workspace
        corner = ws.centre + ws.half_extent * np.array([0.95, 0.95, 0.0])
        corner[2] = 0.05
        info = _stroke(env, corner, DOWN)
        assert info["terms"]["hit_table"] and not info["terms"]["hit_object"]
        assert info["terms"]["start_clear"] and not info["success"]
        assert info["contact_position"][2] == pytest.approx(0.004, abs=1e-6)  # the tip's centre
    finally:
        env.close()


def test_a_stroke_inside_a_shut_refrigerator_fails() -> None:
    env = make("affsim/Touch-v0", categories=["Refrigerator"], n_points=256)
    try:
        _, info = env.reset(seed=0, options={"affordance": "contain", "object_index": 0})
        scene = env.unwrapped._episode.entry.scene
        assert scene.obj.params["variant"].endswith("/closed")
        shelves = scene.obj.part("shelves").mesh.vertices
        z = np.unique(np.round(shelves[:, 2], 3))
        top = z[len(z) // 2]
        slab = shelves[np.abs(shelves[:, 2] - top) < 2e-3]
        # aimed down at a shelf: the start (10 cm above it) lies inside the shut cabinet
        aim = scene.to_world(np.array([[*slab[:, :2].mean(axis=0), top]]))[0]
        info = _stroke(env, aim, DOWN)
        assert info["start_blocked"] == "enclosed"
        assert not info["success"] and not info["terms"]["start_clear"]
    finally:
        env.close()


@pytest.mark.slow
def test_no_category_succeeds_from_under_the_table() -> None:
    env = make("affsim/Touch-v0", categories=list(vocab.CATEGORIES), n_points=128)
    try:
        for k, category in enumerate(vocab.CATEGORIES):
            obs, info = env.reset(seed=k, options={"category": category})
            pts = obs["points"]
            mask = info["gt_mask"] if info["gt_mask"].any() else np.ones(len(pts), bool)
            low = pts[mask][np.argmin(pts[mask][:, 2])].astype(np.float64)
            # aim up at the region's lowest observed point: the start is 10 cm below it
            low[2] = min(low[2], 0.05)
            info = _stroke(env, low, UP)
            assert not info["success"], category
            assert info["start_blocked"] == "below_table", category
            assert not info["terms"]["hit_object"], category
    finally:
        env.close()
