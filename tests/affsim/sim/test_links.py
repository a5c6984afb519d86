"""affsim.sim.links: an articulated scene's joints read and set by name, and the clear errors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from affsim.objects import make_object
from affsim.sim.links import (
    joint_values,
    object_joint,
    range_excess,
    set_joint_values,
    sim_joint_name,
)
from affsim.sim.scene import Scene, SceneConfig

ARTICULATED = SceneConfig(articulated=True)


@pytest.fixture(scope="module")
def microwave():
    return make_object("Microwave", 0)  # drawn with its door open 1.06 rad


@pytest.fixture
def scene(microwave) -> Scene:
    s = Scene(microwave, ARTICULATED)
    s.place_object(np.array([0.05, -0.02, 0.0]), 0.6)
    return s


def _link_turn(scene: Scene, joint) -> float:
    """The angle the link body is turned from its base about the joint's axis (from the bodies' frames)."""
    base = scene.object_frame.xmat.reshape(3, 3)
    link = scene.data.body(f"object/link/{joint.name}").xmat.reshape(3, 3)
    rel = base.T @ link  # the link in the base's frame: a rotation about the joint's axis
    axis = np.asarray(joint.axis)
    # sin and cos of the turn from the rotation's skew part and trace
    s = 0.5 * np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]]) @ axis
    c = 0.5 * (np.trace(rel) - 1.0)
    return float(np.arctan2(s, c))


def test_values_round_trip_and_move_the_link_in_the_simulation(scene: Scene, microwave) -> None:
    (joint,) = microwave.joints
    # it starts where its meshes are
    assert joint_values(scene) == {"door": pytest.approx(joint.value, abs=1e-6)}
    for q in (0.0, 0.35, joint.range[1]):
        set_joint_values(scene, {"door": q})
        assert joint_values(scene) == {"door": pytest.approx(q, abs=1e-12)}
        # the simulated link itself turned (its body frame, recomputed), not just a number stored:
        # the link's meshes sit at ``value``, so its body is turned by q - value from the base
        assert _link_turn(scene, joint) == pytest.approx(q - joint.value, abs=1e-9)
        assert float(scene.data.joint(sim_joint_name("door")).qvel[0]) == 0.0  # set at rest
    # A set door stays there: the next steps start from it (a closed door under its own weight stays shut).
    set_joint_values(scene, {"door": 0.0})
    scene.step(200)
    assert abs(joint_values(scene)["door"]) < np.deg2rad(1.0)
    assert object_joint(scene, "door") is joint


def test_the_link_pose_matches_the_object_frame_rotation(microwave) -> None:
    # The same check through the object's own kinematics: the handle's mesh posed by the joint's
    # transform, put in the world, lies where the simulated link carries it.
    (joint,) = microwave.joints
    s = Scene(microwave, ARTICULATED)
    s.place_object(np.zeros(3), 1.1)
    q = 0.2
    set_joint_values(s, {"door": q})
    m = joint.transform(q)
    handle = microwave.part("handle").mesh.vertices[:50]
    expected = s.to_world(handle @ m[:3, :3].T + m[:3, 3])
    link = s.data.body("object/link/door")
    # the link's frame is the object's frame at ``value``
    sim = handle @ link.xmat.reshape(3, 3).T + link.xpos
    assert np.allclose(sim, expected, atol=1e-9)


def test_a_static_object_has_no_joint_to_set() -> None:
    mug = Scene(make_object("Mug", 0), ARTICULATED)
    mug.place_object(np.zeros(3), 0.0)
    assert joint_values(mug) == {} and range_excess(mug) == {}
    with pytest.raises(ValueError, match=r"Mug \(seed 0\) has no joints: it is a static object"):
        set_joint_values(mug, {"door": 0.0})
    with pytest.raises(ValueError, match="static object"):
        object_joint(mug, "lid")


def test_an_unknown_joint_name_lists_the_joints(scene: Scene) -> None:
    before = scene.data.qpos.copy()
    with pytest.raises(ValueError, match=r"has no joint 'lid'; its joints: \['door'\]"):
        set_joint_values(scene, {"lid": 0.1})
    assert np.array_equal(scene.data.qpos, before)  # nothing was set


def test_a_rigid_scene_says_to_build_it_articulated(microwave) -> None:
    rigid = Scene(microwave)  # SceneConfig() simulates no joints
    rigid.place_object(np.zeros(3), 0.0)
    assert joint_values(rigid) == {}
    with pytest.raises(
        ValueError, match=r"built rigid: build it with SceneConfig\(articulated=True\)"
    ):
        set_joint_values(rigid, {"door": 0.0})


@pytest.mark.parametrize("q", [-0.05, 1.95, float("nan"), float("inf")])
def test_a_value_outside_the_range_is_refused_and_quoted(scene: Scene, q: float) -> None:
    before = joint_values(scene)
    with pytest.raises(
        ValueError, match=r"joint 'door': value .* is outside its range \[0.0, 1.9\] rad"
    ):
        set_joint_values(scene, {"door": q})
    assert joint_values(scene) == before


def test_range_excess_is_zero_inside_and_measures_how_far_past(scene: Scene, microwave) -> None:
    (joint,) = microwave.joints
    lo, hi = joint.range
    for q in (lo, 0.5 * (lo + hi), hi):
        set_joint_values(scene, {"door": q})
        assert range_excess(scene) == {"door": 0.0}
    view = scene.data.joint(sim_joint_name("door"))
    for q, past in ((hi + 0.3, 0.3), (lo - 0.05, 0.05)):
        view.qpos[0] = q  # forced past the stop, as a blow-up would throw it
        mujoco.mj_forward(scene.model, scene.data)
        assert range_excess(scene)["door"] == pytest.approx(past, abs=1e-12)
    # pressed against its stop, the soft limit lets it sit only a little past
    set_joint_values(scene, {"door": 0.1})
    m, d = scene.model, scene.data
    dof = m.jnt_dofadr[m.joint(sim_joint_name("door")).id]
    for _ in range(500):
        d.qfrc_applied[dof] = -3.0
        mujoco.mj_step(m, d)
    d.qfrc_applied[dof] = 0.0
    assert 0.0 <= range_excess(scene)["door"] < np.deg2rad(0.5)
