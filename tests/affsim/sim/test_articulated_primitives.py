"""Pull and push on articulated scenes, in real physics: parts move, fixed bases block, nothing blows up.

Every case is set up from the object's own geometry (its joints' axes and
anchors, its parts' bounds), so that a family's proportions may change
without the cases losing their meaning.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from affsim import vocab
from affsim.objects import make_object
from affsim.sim.articulated import PullResult, pull, push
from affsim.sim.grasp_pose import GraspPose, hand_rotation
from affsim.sim.handle_planner import plan_handle_grasps
from affsim.sim.links import joint_values, range_excess, set_joint_values
from affsim.sim.primitives import touch
from affsim.sim.scene import Scene, SceneConfig
from affsim.sim.sensors import CameraConfig, PointCloudSensor

ARTICULATED = SceneConfig(articulated=True)
DEG = np.pi / 180.0
# Where the appliances stand: off the table's centre and turned, so that no
# case passes only because the object frame is the world frame.
PLACE = (np.array([0.05, -0.03, 0.0]), 0.7)


def _scene(obj, values: dict[str, float] | None = None) -> Scene:
    s = Scene(obj, ARTICULATED)
    s.place_object(*PLACE)
    set_joint_values(s, values if values is not None else {j.name: j.rest for j in obj.joints})
    return s


def _world_dir(scene: Scene, v) -> np.ndarray:
    _, r = scene.object_pose()
    return r @ np.asarray(v, dtype=float)


def _base_parts(obj) -> set[str]:
    moving = {p for j in obj.joints for p in j.parts}
    return {p.name for p in obj.parts} - moving


# ----------------------------------------------------------------- counterbalance


@pytest.mark.parametrize("seed", [0, 3])
def test_a_counterbalanced_dishwasher_door_stays_where_it_is_left(seed: int) -> None:
    obj = make_object("Dishwasher", seed)
    (joint,) = obj.joints
    assert joint.counterbalanced
    # Without its springs the same door (same meshes, masses and damping) drops open.
    falls = replace(obj, joints=tuple(replace(j, counterbalanced=False) for j in obj.joints))
    for q0 in (joint.rest, 0.3):
        kept = _scene(obj, {"door": q0})
        kept.step(round(2.0 / kept.model.opt.timestep))  # 2 s
        assert joint_values(kept)["door"] == pytest.approx(q0, abs=1.0 * DEG)
        assert not kept.blowup()
        dropped = _scene(falls, {"door": q0})
        dropped.step(round(2.0 / dropped.model.opt.timestep))
        # a 0.3 rad door falls to its stop; one balanced upright is nudged off and falls too
        assert joint_values(dropped)["door"] > q0 + 30 * DEG
        assert range_excess(dropped)["door"] < 1.0 * DEG  # at its stop, not thrown past it


# ----------------------------------------------------------------------- pull


@pytest.fixture(scope="module")
def sensor() -> PointCloudSensor:
    return PointCloudSensor(CameraConfig(n_cameras=3, n_points=4096))


# Seeds whose first candidate lands on the handle at several placements and yaws.
@pytest.mark.parametrize("seed", [0, 5])
def test_pulling_the_planned_handle_grasp_opens_a_dishwasher(seed: int, sensor) -> None:
    obj = make_object("Dishwasher", seed)
    (joint,) = obj.joints
    scene = _scene(obj)
    rng = np.random.default_rng(seed)
    cloud = sensor.observe(scene, rng)
    gt = cloud.labels[:, vocab.AFFORDANCE_INDEX["open"]].astype(np.float32)
    cands = plan_handle_grasps(cloud.points, gt, rng=rng, viewpoints=cloud.camera_positions)
    assert cands, "the planner found no handle grasp on a dishwasher's handle"
    base0 = scene.object_frame.xpos.copy()
    res = pull(scene, cands[0].pose)
    assert isinstance(res, PullResult)
    assert res.blowup == "" and res.stop == "distance", (res.stop, res.blowup)
    assert res.joints_before == {"door": pytest.approx(joint.rest, abs=1e-6)}
    assert res.joints_after == joint_values(scene)  # the result reports the scene's end state
    assert res.joints_after["door"] - res.joints_before["door"] > 30 * DEG
    assert range_excess(scene)["door"] < 1.0 * DEG
    region = {p.name for p in obj.parts if "open" in p.affordances}
    assert res.first_contact is not None and res.first_contact.part_name in region
    assert "open" in res.first_contact.affordances
    assert res.held and {c.finger for c in res.contacts} == {0, 1}
    assert not res.approach_blocked and not res.pushed
    assert res.travel >= 0.5 - 0.01  # PullConfig.pull_distance, measured on the hand's path
    traj = res.trajectory
    assert len(traj["tcp"]) > 10 and np.all(np.isfinite(traj["tcp"]))
    # the hand ends out in front of where it grasped: it pulled, along the door's arc
    assert float((traj["tcp"][-1] - cands[0].pose.position) @ -cands[0].pose.approach) > 0.2
    assert np.allclose(scene.object_frame.xpos, base0, atol=1e-9)  # the fixed base stood still


def _dishwasher_side(seed: int = 0):
    """A shut dishwasher, the body's bounds (object frame) and the world directions of its +x side."""
    obj = make_object("Dishwasher", seed)
    scene = _scene(obj)
    lo, hi = obj.part("body").mesh.bounds
    return obj, scene, lo, hi


def test_a_pregrasp_inside_the_fixed_base_is_refused_without_stepping() -> None:
    _, scene, lo, hi = _dishwasher_side()
    mid = 0.5 * (lo + hi)
    # the pre-grasp TCP 5 mm inside the side wall, approaching on inward
    pre = scene.to_world(np.array([[hi[0] - 0.005, mid[1], mid[2]]]))[0]
    approach = _world_dir(scene, [-1.0, 0.0, 0.0])
    pose = GraspPose(
        pre + 0.10 * approach, hand_rotation(approach, _world_dir(scene, [0, 0, 1.0])), 0.06
    )
    t0 = float(scene.data.time)
    before = joint_values(scene)
    res = pull(scene, pose)
    assert res.stop == "start_blocked" and res.blowup == ""
    assert res.joints_before == res.joints_after == before == joint_values(scene)
    assert res.first_contact is None and not res.held and res.travel == 0.0
    assert float(scene.data.time) == t0  # nothing was simulated
    assert np.all(np.isfinite(scene.data.qpos))


def test_a_grasp_aimed_deep_into_the_cabinet_is_held_back_at_its_wall() -> None:
    obj, scene, lo, hi = _dishwasher_side()
    mid = 0.5 * (lo + hi)
    # aimed 8 cm behind the side wall: the pre-grasp 2 cm clear of it, the hand driven into it
    target = scene.to_world(np.array([[hi[0] - 0.08, mid[1], mid[2]]]))[0]
    approach = _world_dir(scene, [-1.0, 0.0, 0.0])
    pose = GraspPose(target, hand_rotation(approach, _world_dir(scene, [0, 0, 1.0])), 0.06)
    res = pull(scene, pose)
    assert res.approach_blocked and res.blowup == "" and res.stop != "blowup"
    assert res.first_contact is not None and res.first_contact.part_name in _base_parts(obj)
    # the guarded approach stopped the hand at the wall: the TCP never got more than
    # 2 cm inside (a hand dragged on to its target would be 8 cm in, or blow up)
    tcp = scene.to_object(res.trajectory["tcp"])
    assert np.all(np.isfinite(tcp)) and tcp[:, 0].min() > hi[0] - 0.02
    # the door was not touched
    assert abs(res.joints_after["door"] - res.joints_before["door"]) < 2 * DEG


# ----------------------------------------------------------------------- push


def _leaf_stroke(obj, q: float, sense: float, standoff: float = 0.10):
    """(start, direction) in the object frame of a stroke onto the door leaf at joint value ``q``.

    It aims at a point 60% of the way from the hinge to the free edge, at
    three quarters of the leaf's height (clear of the handle), along
    ``sense`` times the direction that point moves when the leaf opens.
    """
    (joint,) = obj.joints
    lo, hi = obj.part("panel").mesh.bounds
    hinge_x = float(joint.anchor[0])
    free_x = hi[0] if abs(hi[0] - hinge_x) > abs(lo[0] - hinge_x) else lo[0]
    x = hinge_x + 0.6 * (free_x - hinge_x)
    z = lo[2] + 0.75 * (hi[2] - lo[2])
    # the leaf's motion at that point when it opens (right-hand rule about the axis), at q = value
    opening = np.cross(joint.axis, np.array([x, 0.0, z]) - joint.anchor)
    opening /= np.linalg.norm(opening)
    # the face the stroke lands on: the one the stroke comes from
    face_y = hi[1] if (-sense * opening)[1] > 0 else lo[1]
    aim = np.array([x, face_y, z])
    m = joint.transform(q)
    aim = m[:3, :3] @ aim + m[:3, 3]
    direction = m[:3, :3] @ (sense * opening)
    return aim - standoff * direction, direction


@pytest.mark.parametrize("sense", [1.0, -1.0], ids=["opening", "closing"])
def test_pushing_an_ajar_door_moves_its_leaf(sense: float) -> None:
    obj = make_object("Door", 0)
    (joint,) = obj.joints
    q0 = 0.6
    scene = _scene(obj, {joint.name: q0})
    start, direction = _leaf_stroke(obj, q0, sense)
    res = push(scene, scene.to_world(start[None])[0], _world_dir(scene, direction))
    assert res.blowup == "" and res.stop in ("distance", "force"), (res.stop, res.blowup)
    assert res.touch.hit and res.touch.contact is not None
    assert res.touch.contact.part_name == "panel" and "push" in res.touch.contact.affordances
    assert res.joints_before == {joint.name: pytest.approx(q0, abs=1e-9)}
    moved = res.joints_after[joint.name] - q0
    assert sense * moved > 10 * DEG  # the way it was pushed, past Push-v0's bar
    assert range_excess(scene)[joint.name] < 1.0 * DEG


def test_pushing_a_shut_door_against_its_stop_ends_on_the_force_limit() -> None:
    obj = make_object("Door", 0)
    (joint,) = obj.joints
    scene = _scene(obj, {joint.name: joint.range[0]})  # shut: at its lower stop
    # from the side it cannot open toward
    start, direction = _leaf_stroke(obj, joint.range[0], -1.0)
    res = push(scene, scene.to_world(start[None])[0], _world_dir(scene, direction))
    assert res.touch.hit and res.touch.contact.part_name == "panel"
    assert res.stop == "force" and res.blowup == ""
    assert res.travel < 0.2  # PushConfig.push_distance: it stopped early, at the force limit
    assert abs(res.joints_after[joint.name] - joint.range[0]) < 1.0 * DEG
    assert range_excess(scene)[joint.name] < 1.0 * DEG
    # the contrast: the same stroke on the face it opens away from moves it
    scene = _scene(obj, {joint.name: joint.range[0]})
    start, direction = _leaf_stroke(obj, joint.range[0], 1.0)
    res = push(scene, scene.to_world(start[None])[0], _world_dir(scene, direction))
    assert res.blowup == "" and res.joints_after[joint.name] > 10 * DEG


# ---------------------------------------------------------------------- touch


def test_touch_stops_at_a_fixed_base() -> None:
    obj = make_object("Microwave", 0)
    scene = _scene(obj)  # door shut
    assert len(scene.fixed_geoms) > 0  # the appliance's base is static
    lo, hi = obj.part("body").mesh.bounds
    mid = 0.5 * (lo + hi)
    standoff = 0.2
    # straight into the side wall of the case, at mid height and depth
    start = scene.to_world(np.array([[hi[0] + standoff, mid[1], mid[2]]]))[0]
    res = touch(scene, start, _world_dir(scene, [-1.0, 0.0, 0.0]), max_distance=0.4)
    assert res.hit and not res.hit_table and res.start_blocked == "" and res.blowup == ""
    assert res.contact is not None and res.contact.part_name in _base_parts(obj)
    assert res.contact.part_name == "body"
    radius = float(scene.model.geom_size[scene.probe_tip][0])
    # it stopped at the wall's face, not somewhere inside or beyond the case
    assert res.distance == pytest.approx(standoff - radius, abs=0.005)
    assert abs(scene.to_object(res.contact.position[None])[0][0] - hi[0]) < 0.005
