"""Scene's named state accessors on real MuJoCo scenes: hand, fingers, table, blow-ups, grasps."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from affsim.sim import gripper as grip
from affsim.sim.grasp_pose import GraspPose, hand_rotation
from affsim.sim.gripper import mat_to_quat
from affsim.sim.primitives import GraspConfig, finger_contacts, grasp
from affsim.sim.scene import BLOWUPS, HAND_JOINT, INSTABILITY_WARNINGS, Scene
from tests.affsim.sim.helpers import handle_grasp

FAST = GraspConfig(hold_time=0.4)
DOWN = mat_to_quat(hand_rotation([0, 0, -1], [0, 1, 0]))  # top-down hand


@pytest.fixture
def in_tmp_path(tmp_path, monkeypatch) -> None:
    """Run in a temporary folder: MuJoCo logs each warning to ./MUJOCO_LOG.TXT."""
    monkeypatch.chdir(tmp_path)


def _mocap(scene: Scene, body: str) -> tuple[np.ndarray, np.ndarray]:
    i = scene.model.body(body).mocapid[0]
    return scene.data.mocap_pos[i], scene.data.mocap_quat[i]


def test_set_hand_pose_reads_back_through_named_views(box_scene: Scene) -> None:
    d = box_scene.data
    pos = np.array([0.1, -0.05, 0.2])
    box_scene.set_hand_pose(pos, DOWN, teleport=True)
    mujoco.mj_forward(box_scene.model, d)
    joint = d.joint(HAND_JOINT)
    assert np.array_equal(joint.qpos, np.concatenate([pos, DOWN])) and not joint.qvel.any()
    assert np.allclose(d.body(grip.HAND).xpos, pos) and np.allclose(d.body(grip.HAND).xquat, DOWN)
    mocap_pos, mocap_quat = _mocap(box_scene, grip.MOCAP)
    assert np.array_equal(mocap_pos, pos) and np.array_equal(mocap_quat, DOWN)
    got_pos, got_quat = box_scene.hand_pose()
    assert np.allclose(got_pos, pos) and np.allclose(got_quat, DOWN)
    # A command only moves the mocap body; quat=None keeps the orientation.
    box_scene.set_hand_pose(pos + 0.01)
    assert np.array_equal(joint.qpos[:3], pos) and np.array_equal(mocap_pos, pos + 0.01)
    assert np.array_equal(mocap_quat, DOWN)


def test_set_fingers_and_reset_hand(box_scene: Scene) -> None:
    d = box_scene.data
    parked = box_scene.state()
    box_scene.set_fingers(0.01, teleport=True)
    for j, a in zip(grip.FINGER_JOINTS, grip.ACTUATORS, strict=True):
        assert d.joint(j).qpos[0] == 0.01 and d.actuator(a).ctrl[0] == 0.01
    assert box_scene.finger_gap() == 0.02
    squeeze = box_scene.cfg.dynamics.squeeze_target
    box_scene.set_fingers(squeeze)  # a target only: the joints stay
    assert all(d.actuator(a).ctrl[0] == squeeze for a in grip.ACTUATORS)
    assert box_scene.finger_gap() == 0.02
    # reset_hand is the hand's start state; park_tools is it at the park pose.
    box_scene.reset_hand(np.array([0.0, 0.0, 0.3]), DOWN, 0.06)
    assert box_scene.finger_gap() == pytest.approx(0.06)
    assert all(d.actuator(a).ctrl[0] == 0.03 for a in grip.ACTUATORS)
    box_scene.park_tools()
    again = box_scene.state()
    for key in ("qpos", "qvel", "ctrl", "mocap_pos", "mocap_quat"):
        assert np.array_equal(again[key], parked[key]), key


def test_touches_table(box_scene: Scene) -> None:
    m, d = box_scene.model, box_scene.data
    assert box_scene.touches_table()  # settled on it
    box_scene.object_joint.qpos[2] += 0.1
    mujoco.mj_forward(m, d)
    assert not box_scene.touches_table()
    # The hand's fingertips pressed into the table are not the object on it.
    tip = box_scene.cfg.gripper.fingertip_z
    box_scene.set_hand_pose(np.array([0.3, 0.3, tip - 0.003]), DOWN, teleport=True)
    mujoco.mj_forward(m, d)
    pairs = [{int(d.contact[i].geom1), int(d.contact[i].geom2)} for i in range(d.ncon)]
    assert any(box_scene.table_geom in p and p & set(box_scene.gripper_geoms) for p in pairs)
    assert not box_scene.touches_table()


def test_blowup_reports_each_cause(box_scene: Scene) -> None:
    m, d, obj = box_scene.model, box_scene.data, box_scene.object_joint
    assert box_scene.blowup() == ""
    start = box_scene.state()
    obj.qvel[2] = 1e3
    assert box_scene.blowup() == "velocity"
    box_scene.set_state(start)
    obj.qpos[0] = np.nan
    assert box_scene.blowup() == "nan"
    box_scene.set_state(start)
    obj.qpos[2] = -0.03  # 3 cm into the table
    mujoco.mj_forward(m, d)
    assert box_scene.blowup() == "penetration"
    box_scene.set_state(start)
    for warning, name in INSTABILITY_WARNINGS:
        d.warning[warning].number = 1  # a forced counter
        assert box_scene.blowup() == name and name in BLOWUPS
        d.warning[warning].number = 0
    assert box_scene.blowup() == ""


@pytest.mark.parametrize(
    ("spoil", "name"),
    [
        (lambda s: s.object_joint.qpos.__setitem__(0, np.nan), "bad_qpos"),
        (lambda s: s.object_joint.qvel.__setitem__(2, 1e12), "bad_qvel"),
        (lambda s: s.object_frame.xfrc_applied.__setitem__(2, 1e30), "bad_qacc"),
    ],
)
def test_mujoco_auto_reset_is_a_blowup(
    box_scene: Scene, spoil, name: str, in_tmp_path: None
) -> None:
    # mj_step resets the data on a bad value: the state looks sane afterwards,
    # only MuJoCo's warning counter remembers.
    spoil(box_scene)
    mujoco.mj_step(box_scene.model, box_scene.data)
    d = box_scene.data
    assert np.all(np.isfinite(d.qpos)) and np.abs(d.qvel).max() < 1.0
    assert box_scene.blowup() == name
    box_scene.place_object(np.zeros(3), 0.0)  # a reset clears the counters
    assert box_scene.blowup() == ""


def test_grasp_reports_a_blowup_only_mujoco_saw(box_scene: Scene, in_tmp_path: None) -> None:
    # The first step resets the data (the hand to its park pose): a grasp in the air
    # there goes on calmly, with nothing but the warning counter to tell.
    box_scene.object_frame.xfrc_applied[2] = 1e30
    pose = GraspPose(np.array(grip.PARK_HAND), hand_rotation([0, 0, -1], [0, 1, 0]), 0.06)
    res = grasp(box_scene, pose, FAST)
    assert res.blowup == "bad_qacc" and not res.success and res.phase == "approach"


def test_grasp_outcome_matches_the_grasp(mug_scene: Scene) -> None:
    rest = float(mug_scene.object_com()[2])
    at_rest = mug_scene.grasp_outcome(rest, FAST.min_lift)
    assert not at_rest.lifted and not at_rest.held and not at_rest.success
    assert at_rest.lift_height == 0.0 and at_rest.contacts == ()
    res = grasp(mug_scene, handle_grasp(mug_scene), FAST)
    out = mug_scene.grasp_outcome(rest, FAST.min_lift)
    assert res.success and out.success and out.lifted and out.held
    assert out.lift_height == res.lift_height
    assert [c.part_name for c in out.contacts] == [c.part_name for c in res.final_contacts]
    assert {c.finger for c in out.contacts} == {0, 1}
    assert [c.finger for c in finger_contacts(mug_scene)] == [c.finger for c in out.contacts]
    # Risen but not held: the fingers open away from it, the mug hangs in the air.
    mug_scene.set_fingers(mug_scene.cfg.gripper.max_opening / 2, teleport=True)
    mug_scene.set_hand_pose(np.array([0.5, 0.5, 0.5]), teleport=True)
    mujoco.mj_forward(mug_scene.model, mug_scene.data)
    loose = mug_scene.grasp_outcome(rest, FAST.min_lift)
    assert loose.lifted and not loose.held and not loose.success and loose.contacts == ()
