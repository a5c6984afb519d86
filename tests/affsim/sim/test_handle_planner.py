"""The handle planner on a door's real observed cloud: it grasps the handle, approached into the leaf.

Ground truth for the checks comes from the object (its pose, its parts'
labels on the cloud), never from the planner's own outputs.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from affsim import vocab
from affsim.objects import make_object
from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.handle_planner import HANDLE_TERMS, HandlePlannerConfig, plan_handle_grasps
from affsim.sim.links import set_joint_values
from affsim.sim.scene import Scene, SceneConfig
from affsim.sim.sensors import CameraConfig, PointCloudSensor

# Doors whose handles a 4096-point, 3-camera cloud shows well: a bar on a flat leaf,
# a lever on a glazed one (its glazing beads stand proud of the leaf too), a knob.
SEEDS = (1, 2, 3)


def _observe(seed: int):
    obj = make_object("Door", seed)
    scene = Scene(obj, SceneConfig(articulated=True))
    rng = np.random.default_rng(seed)
    scene.place_object(np.array([0.03, -0.02, 0.0]), float(rng.uniform(0, 2 * np.pi)))
    set_joint_values(scene, {"leaf": 0.0})  # shut, in its frame
    cloud = PointCloudSensor(CameraConfig(n_cameras=3, n_points=4096)).observe(scene, rng)
    return obj, scene, cloud


@pytest.fixture(scope="module", params=SEEDS)
def door(request):
    return _observe(request.param)


def _scores(cloud, affordance: str) -> np.ndarray:
    return cloud.labels[:, vocab.AFFORDANCE_INDEX[affordance]].astype(np.float32)


def _plan(cloud, scores: np.ndarray, seed: int = 0):
    return plan_handle_grasps(
        cloud.points, scores, rng=np.random.default_rng(seed), viewpoints=cloud.camera_positions
    )


def test_the_best_grasp_approaches_the_handle_square_to_the_leaf(door) -> None:
    obj, scene, cloud = door
    scores = _scores(cloud, "open")  # a door's handle is what opens it
    handle_id = obj.part_names.index("handle")
    handle = cloud.points[cloud.part_ids == handle_id]
    assert len(handle) >= 20 and np.all(scores[cloud.part_ids == handle_id] == 1.0)
    cands = _plan(cloud, scores)
    assert cands
    best = cands[0]
    # The shut leaf lies in the object's xz plane: its normal is the object's y, in the world.
    _, rot = scene.object_pose()
    normal = rot @ np.array([0.0, 1.0, 0.0])
    angle = np.degrees(np.arccos(min(1.0, abs(float(best.pose.approach @ normal)))))
    # (square within the tilt a 4096-point cloud's estimated normals leave: 12-20 degrees seen)
    assert angle < 25.0, angle
    # ... and it approaches the leaf from the side its handle stands out of, into it:
    # from the TCP back along the approach is open space in front of the face
    side = np.sign(float((best.pose.position - scene.to_world(np.zeros((1, 3)))[0]) @ normal))
    assert float(best.pose.approach @ normal) * side < 0
    # The TCP is in the handle, not on the leaf beside it: within a handle's size of its observed points.
    assert float(cKDTree(handle).query(best.pose.position)[0]) < 0.035
    # The pads close across the handle, in the leaf's plane.
    assert abs(float(best.pose.closing_axis @ normal)) < np.sin(np.radians(20.0))
    spec = GripperSpec()
    assert 0.0 < best.pose.width <= spec.max_opening
    assert set(best.terms) == set(HANDLE_TERMS) and best.predicted_pure
    assert scores[best.contact_indices[0]] >= 0.5  # planned from a region point
    assert len(cands) <= HandlePlannerConfig().k


def test_grasps_follow_the_region_not_the_geometry(door) -> None:
    # Scored on the leaf only ('push'), the handle is out of the region: a planner that
    # grasped whatever stands proud would still grasp it (and the test above shows it
    # does, from the same cloud, when the handle is the region).
    obj, _, cloud = door
    scores = _scores(cloud, "push")
    handle = cloud.points[cloud.part_ids == obj.part_names.index("handle")]
    assert np.all(scores[cloud.part_ids == obj.part_names.index("handle")] == 0.0)
    region = cloud.points[scores >= 0.5]
    reach = GripperSpec().max_opening
    for c in _plan(cloud, scores):  # a glazed leaf's glazing beads stand proud: grasps there may be
        assert scores[c.contact_indices[0]] >= 0.5
        assert float(cKDTree(handle).query(c.pose.position)[0]) > 0.1  # nowhere near the handle
        # at the region, within the hand's span of it
        assert float(cKDTree(region).query(c.pose.position)[0]) < reach


def test_same_inputs_same_grasps(door) -> None:
    _, _, cloud = door
    a, b = _plan(cloud, _scores(cloud, "open"), 7), _plan(cloud, _scores(cloud, "open"), 7)
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.pose.position, y.pose.position) and x.quality == y.quality


def _sheet_and_bar(rng: np.random.Generator):
    """A 40 x 40 cm sheet of points at y = 0.3 facing -y, and a 2 cm bar 4 cm in front of it
    (its seen half), with their normals: (sheet points, sheet normals, bar points, bar normals)."""
    xz = rng.uniform(-0.2, 0.2, size=(3000, 2))
    sheet = np.column_stack([xz[:, 0], np.full(3000, 0.3), 0.5 + xz[:, 1]])
    sheet_n = np.tile([0.0, -1.0, 0.0], (3000, 1))
    t, z = rng.uniform(0, 2 * np.pi, 600), rng.uniform(0.4, 0.6, 600)
    bar_n = np.column_stack([np.cos(t), np.sin(t), np.zeros(600)])
    bar = np.column_stack([0.01 * np.cos(t), 0.26 + 0.01 * np.sin(t), z])
    seen = bar_n[:, 1] < 0
    return sheet, sheet_n, bar[seen], bar_n[seen]


def test_a_bar_standing_off_a_sheet_is_grasped_and_the_bare_sheet_is_not() -> None:
    sheet, sheet_n, bar, bar_n = _sheet_and_bar(np.random.default_rng(0))
    flat = plan_handle_grasps(
        sheet.astype(np.float32),
        np.ones(len(sheet), np.float32),
        rng=np.random.default_rng(0),
        normals=sheet_n,
    )
    assert flat == []  # nothing stands off the face: no handle
    points = np.vstack([sheet, bar]).astype(np.float32)
    cands = plan_handle_grasps(
        points,
        np.ones(len(points), np.float32),
        rng=np.random.default_rng(0),
        normals=np.vstack([sheet_n, bar_n]),
    )
    assert cands
    for c in cands:
        into = float(c.pose.approach @ [0.0, 1.0, 0.0])
        assert np.degrees(np.arccos(min(1.0, into))) < 10.0  # into the sheet
        assert abs(float(c.pose.closing_axis[2])) < 0.2  # across the vertical bar
        # the TCP behind the bar's front, in front of the sheet, on the bar's line
        assert 0.25 < float(c.pose.position[1]) < 0.3 and abs(float(c.pose.position[0])) < 0.01
        assert 0.4 <= float(c.pose.position[2]) <= 0.6


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"face_quantile": 0.0}, r"face_quantile must be in \(0, 1\), got 0.0"),
        ({"face_quantile": 1.0}, r"face_quantile must be in \(0, 1\), got 1.0"),
        ({"threshold": 0.0}, r"threshold must be in \(0, 1\], got 0.0"),
        ({"threshold": 1.5}, r"threshold must be in \(0, 1\], got 1.5"),
        ({"face_radius": 0.0}, "face_radius"),
        ({"min_proud": -0.01}, "min_proud"),
        ({"n_samples": 0}, "n_samples"),
        ({"k": 0}, "k"),
    ],
)
def test_bad_config_is_refused_and_quoted(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        HandlePlannerConfig(**kwargs)
