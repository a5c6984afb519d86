"""The touch probe stops at the table and refuses strokes that start inside geometry (issue 23)."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.objects import make_object
from affsim.sim.primitives import BELOW_TABLE, ENCLOSED, INSIDE_OBJECT, touch
from affsim.sim.scene import Scene
from affsim.sim.scoring import score_touch

UP, DOWN = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])


def _closed_fridge() -> tuple[Scene, np.ndarray]:
    """A shut refrigerator (seed 0) and a point 5 cm above the middle of a shelf inside it."""
    fridge = make_object("Refrigerator", 0)
    assert fridge.params["variant"].endswith("/closed")
    scene = Scene(fridge)
    scene.place_object(np.zeros(3), 0.3)
    shelves = fridge.part("shelves").mesh.vertices
    z = np.unique(np.round(shelves[:, 2], 3))
    top = z[len(z) // 2]
    slab = shelves[np.abs(shelves[:, 2] - top) < 2e-3]
    inside = np.array([*slab[:, :2].mean(axis=0), top + 0.05])
    return scene, scene.to_world(inside[None])[0]


def test_a_stroke_from_under_the_table_does_not_reach_the_mug(mug_scene: Scene) -> None:
    pos, _ = mug_scene.object_pose()
    res = touch(mug_scene, np.array([pos[0], pos[1], -0.1]), UP)
    assert res.start_blocked == BELOW_TABLE
    assert not res.hit and res.contact is None
    assert res.hit_table  # the tip meets the table's underside first
    assert not score_touch(res, "wrap_grasp") and not score_touch(res, "contain")


def test_a_stroke_down_onto_the_bare_table_hits_the_table(mug_scene: Scene) -> None:
    res = touch(mug_scene, np.array([0.3, 0.3, 0.2]), DOWN)
    assert res.hit_table and not res.hit and res.start_blocked == ""
    radius = mug_scene.cfg.gripper.probe_radius
    assert res.distance == pytest.approx(0.2 - radius, abs=1e-6)
    # a slanted stroke meets the table where its tip sphere reaches z = radius
    slant = np.array([1.0, 0.0, -1.0]) / np.sqrt(2)
    res = touch(mug_scene, np.array([0.3, 0.3, 0.1]), slant)
    assert res.hit_table and res.distance == pytest.approx((0.1 - radius) * np.sqrt(2), abs=1e-6)


def test_the_table_stops_the_probe_before_the_object_beyond_it(mug_scene: Scene) -> None:
    pos, _ = mug_scene.object_pose()
    # from beside the mug, slanting down: the table comes before the mug's foot
    start = np.array([pos[0] - 0.15, pos[1], 0.03])
    res = touch(mug_scene, start, np.array([1.0, 0.0, -0.3]))
    assert res.hit_table and not res.hit


def test_a_stroke_above_the_table_still_touches_the_mug(mug_scene: Scene) -> None:
    pos, _ = mug_scene.object_pose()
    res = touch(mug_scene, np.array([pos[0], pos[1], 0.3]), DOWN)
    assert res.hit and res.start_blocked == "" and not res.hit_table


def test_a_stroke_starting_in_a_shut_refrigerator_fails() -> None:
    scene, inside = _closed_fridge()
    res = touch(scene, inside, DOWN)
    assert res.start_blocked == ENCLOSED
    assert not res.hit and res.contact is not None and res.contact.part_name == "shelves"
    assert not score_touch(res, "contain")


def test_a_stroke_into_an_open_refrigerator_is_clear() -> None:
    fridge = make_object("Refrigerator", 2)
    assert fridge.params["variant"].endswith("/open")
    scene = Scene(fridge)
    scene.place_object(np.zeros(3), 0.0)
    shelves = fridge.part("shelves").mesh.vertices
    top = shelves[:, 2].max()
    slab = shelves[np.abs(shelves[:, 2] - top) < 2e-3]
    res = touch(scene, np.array([*slab[:, :2].mean(axis=0), top + 0.05]), DOWN)
    assert res.hit and res.start_blocked == "" and score_touch(res, "contain")


def test_a_stroke_starting_inside_the_object_fails(box_scene: Scene) -> None:
    res = touch(box_scene, np.array([0.0, 0.0, 0.03]), DOWN)
    assert res.start_blocked in (INSIDE_OBJECT, ENCLOSED)
    assert not res.hit and not score_touch(res, "grasp")
