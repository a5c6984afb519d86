"""Articulated scenes (SceneConfig(articulated=True)): links on their joints, rendered where they are."""

from __future__ import annotations

import pickle

import mujoco
import numpy as np
import pytest
from scipy.spatial import cKDTree

from affsim.objects import make_object
from affsim.objects.joints import pose_joint
from affsim.sim.scene import Scene, SceneConfig
from affsim.sim.scene_model import object_inputs
from affsim.sim.sensors import CameraConfig, PointCloudSensor

ARTICULATED = SceneConfig(articulated=True)


@pytest.fixture(scope="module")
def microwave():
    return make_object("Microwave", 0)  # drawn with its door open 1.06 rad


def _door(scene: Scene):
    return scene.data.joint("object/joint/door")


def test_rigid_scenes_are_unchanged_by_default(microwave) -> None:
    assert object_inputs(microwave).links == ()
    rigid = Scene(microwave)
    assert rigid.model.njnt == 4  # the object's and the hand's free joints, two fingers
    assert rigid.model.joint(0).name == "object/free"


def test_a_door_starts_where_its_meshes_are_and_a_torque_shuts_it_to_its_limit(microwave) -> None:
    scene = Scene(microwave, ARTICULATED)
    (joint,) = microwave.joints
    scene.place_object(np.zeros(3), 0.3)
    door = _door(scene)
    assert float(door.qpos[0]) == pytest.approx(joint.value, abs=1e-6)  # settling left it there
    base0 = scene.object_frame.xpos.copy()
    m, d = scene.model, scene.data
    dof = m.jnt_dofadr[m.joint("object/joint/door").id]
    for _ in range(1500):  # 3 s of a 3 N m closing torque
        d.qfrc_applied[dof] = -3.0
        mujoco.mj_step(m, d)
    assert float(door.qpos[0]) == pytest.approx(joint.range[0], abs=np.deg2rad(1.0))  # at the stop
    assert np.linalg.norm(scene.object_frame.xpos - base0) < 0.01  # the case stayed put
    # the sensor renders the door where it now is, labelled as the door
    cloud = PointCloudSensor(CameraConfig(n_cameras=2, n_points=2048)).observe(scene, np.random.default_rng(0))
    ids = [microwave.part_names.index(p) for p in joint.parts]
    seen = scene.to_object(cloud.points[np.isin(cloud.part_ids, ids)])
    assert len(seen) > 100
    shut = pose_joint(microwave, "door", float(np.clip(door.qpos[0], *joint.range)))  # soft limit: 0.06 deg past
    surface = np.concatenate([shut.part(p).mesh.sample(4000, seed=0) for p in joint.parts])
    assert np.median(cKDTree(surface).query(seen)[0]) < 0.005
    opened = np.concatenate([microwave.part(p).mesh.sample(4000, seed=0) for p in joint.parts])
    assert np.median(cKDTree(opened).query(seen)[0]) > 0.02  # not where the meshes were built


def test_an_articulated_scene_pickles_with_its_joint_state(microwave) -> None:
    scene = Scene(microwave, ARTICULATED)
    scene.place_object(np.zeros(3), 0.0)
    _door(scene).qpos[0] = 0.4
    mujoco.mj_forward(scene.model, scene.data)
    copy = pickle.loads(pickle.dumps(scene))
    assert float(_door(copy).qpos[0]) == pytest.approx(0.4)
    scene.step(50)
    copy.step(50)
    assert np.array_equal(scene.data.qpos, copy.data.qpos)


def test_appliance_bases_stand_fixed_where_placed_and_others_stay_free(microwave) -> None:
    scene = Scene(microwave, ARTICULATED)
    assert scene.object_joint is None and scene.object_mocap >= 0
    scene.place_object(np.array([0.1, -0.2, 0.0]), 0.5)
    xpos = scene.object_frame.xpos.copy()
    assert np.allclose(xpos[:2], [0.1, -0.2], atol=1e-6)
    m, d = scene.model, scene.data
    base = scene.object_body
    for _ in range(500):  # 1 s of a 200 N shove on the case
        d.xfrc_applied[base, :3] = [200.0, 0.0, 0.0]
        mujoco.mj_step(m, d)
    assert np.allclose(scene.object_frame.xpos, xpos, atol=1e-9)
    laptop = Scene(make_object("Laptop", 0), ARTICULATED)
    assert laptop.object_joint is not None and laptop.model.joint("object/joint/lid") is not None
    free = Scene(microwave, SceneConfig(articulated=True, fixed_base=()))
    assert free.object_joint is not None
    with pytest.raises(TypeError, match="fixed_base takes a tuple"):
        SceneConfig(fixed_base="Microwave")
