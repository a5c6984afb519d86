"""Scene, sensors and primitives on a two-part box and a mug."""

from __future__ import annotations

import pickle
from dataclasses import replace

import numpy as np
from scipy.spatial import cKDTree

from affsim.objects import make_object
from affsim.sim.grasp_pose import GraspPose, hand_rotation
from affsim.sim.primitives import GraspConfig, grasp, touch
from affsim.sim.scene import Scene, compile_model
from affsim.sim.sensors import CameraConfig, PointCloudSensor
from tests.affsim.sim.helpers import handle_grasp, two_part_box

FAST = GraspConfig(hold_time=0.4)


def test_scene_names_geoms_after_parts_and_sets_mass(box_scene: Scene) -> None:
    m = box_scene.model
    names = {m.geom(g).name for g in range(m.ngeom) if box_scene.geom_part[g] >= 0}
    assert {"object/base/0", "object/lid/0", "object/visual/base", "object/visual/lid"} <= names
    expected = box_scene.obj.mass_properties.mass
    assert np.isclose(m.body("object").mass[0], expected)
    assert np.isclose(expected, 0.04 * 0.04 * 0.06 * 1050.0, rtol=1e-6)
    # the object rests on the table after settling
    pos, rot = box_scene.object_pose()
    assert abs(pos[2]) < 2e-3 and rot[2, 2] > 0.999


def test_models_are_cached_per_object() -> None:
    obj = make_object("Mug", 3)
    assert compile_model(obj) is compile_model(make_object("Mug", 3))
    assert compile_model(obj) is not compile_model(make_object("Mug", 4))


def test_touch_maps_contact_to_part(box_scene: Scene) -> None:
    top = touch(box_scene, np.array([0.0, 0.0, 0.3]), np.array([0.0, 0.0, -1.0]))
    assert top.hit and top.contact.part_name == "lid" and top.contact.affordances == ("open",)
    assert abs(top.contact.position[2] - 0.06) < 3e-3
    side = touch(box_scene, np.array([0.3, 0.0, 0.01]), np.array([-1.0, 0.0, 0.0]))
    assert side.hit and side.contact.part_name == "base" and side.contact.affordances == ("grasp",)
    miss = touch(box_scene, np.array([0.3, 0.3, 0.3]), np.array([0.0, 0.0, 1.0]))
    assert not miss.hit and miss.contact is None


def test_touch_on_the_blade_reports_cut() -> None:
    knife = make_object("Knife", 2)
    scene = Scene(knife)
    scene.place_object(np.zeros(3), 0.0)
    blade = scene.to_world(knife.part("blade").mesh.vertices)
    target = blade.mean(axis=0)
    res = touch(scene, target + np.array([0.0, 0.0, 0.2]), np.array([0.0, 0.0, -1.0]))
    assert res.hit and res.contact.part_name == "blade"
    assert "cut" in res.contact.affordances


def test_rendered_point_labels_agree_with_the_object(mug_scene: Scene) -> None:
    sensor = PointCloudSensor(CameraConfig(n_cameras=3, n_points=1024))
    pc = sensor.observe(mug_scene, np.random.default_rng(0))
    assert pc.points.shape == (1024, 3) and pc.points.dtype == np.float32
    assert pc.labels.shape == (1024, 18)
    obj = mug_scene.obj
    surface = obj.sample_points(30000, np.random.default_rng(1))
    world = mug_scene.to_world(surface.xyz)
    dist, idx = cKDTree(world).query(pc.points)
    assert np.percentile(dist, 99) < 4e-3, "points lie on the object's surface"
    assert (surface.part_ids[idx] == pc.part_ids).mean() > 0.97, (
        "labels match the nearest surface label"
    )
    assert np.array_equal(pc.labels, obj.part_label_matrix[pc.part_ids])
    assert pc.points[:, 2].min() > -2e-3, "no table points"


def test_same_seed_same_cloud_and_sensor_pickles(mug_scene: Scene) -> None:
    sensor = PointCloudSensor(
        CameraConfig(n_cameras=2, n_points=512, depth_noise=0.001, dropout=0.1)
    )
    a = sensor.observe(mug_scene, np.random.default_rng(7))
    b = pickle.loads(pickle.dumps(sensor)).observe(mug_scene, np.random.default_rng(7))
    assert np.array_equal(a.points, b.points) and np.array_equal(a.labels, b.labels)
    c = sensor.observe(mug_scene, np.random.default_rng(8))
    assert not np.array_equal(a.points, c.points)


def test_grasp_at_the_handle_lifts_the_mug(mug_scene: Scene) -> None:
    res = grasp(mug_scene, handle_grasp(mug_scene), FAST)
    assert res.success and res.lifted and res.held and not res.blowup
    assert res.lift_height > 0.03
    assert res.contacts and {c.part_name for c in res.contacts} == {"handle"}
    assert all(c.affordances == ("grasp",) for c in res.contacts)
    assert res.trajectory["tcp"].shape[1] == 3 and len(res.trajectory["time"]) > 10


def test_grasp_in_the_air_fails(mug_scene: Scene) -> None:
    air = GraspPose(np.array([0.3, 0.3, 0.15]), hand_rotation([0, 0, -1], [0, 1, 0]), 0.06)
    res = grasp(mug_scene, air, FAST)
    assert not res.success and not res.contacts and not res.lifted


def test_same_state_same_outcome(mug_scene: Scene) -> None:
    start = mug_scene.state()
    pose = handle_grasp(mug_scene)
    a = grasp(mug_scene, pose, FAST)
    mug_scene.set_state(start)
    b = grasp(mug_scene, pose, FAST)
    assert a.success == b.success and np.array_equal(
        a.trajectory["object_pos"], b.trajectory["object_pos"]
    )


def test_scene_pickles_with_its_state(mug_scene: Scene) -> None:
    clone = pickle.loads(pickle.dumps(mug_scene))
    assert np.array_equal(clone.data.qpos, mug_scene.data.qpos)
    assert np.allclose(clone.object_pose()[0], mug_scene.object_pose()[0])


def test_blowup_is_reported_not_raised() -> None:
    scene = Scene(two_part_box())
    scene.place_object(np.zeros(3), 0.0)
    scene.object_joint.qvel[:3] = [0, 0, 1e6]
    res = grasp(
        scene,
        GraspPose(np.array([0.0, 0.0, 0.03]), hand_rotation([0, 0, -1], [0, 1, 0]), 0.06),
        FAST,
    )
    assert res.blowup in ("velocity", "nan", "penetration") and not res.success


def test_closing_squeezes_at_the_force_limit(mug_scene: Scene) -> None:
    # A position target of "closed" would squeeze a 5 mm handle with only
    # kp * 2.5 mm; the ramp past closed must reach the actuators' force limit.
    res = grasp(mug_scene, handle_grasp(mug_scene), FAST)
    assert res.success
    d, limit = mug_scene.data, mug_scene.cfg.dynamics.finger_force
    force = np.abs(d.actuator_force[mug_scene.actuators])
    assert np.allclose(force, limit, rtol=0.02), (force, limit)


def test_an_object_still_on_the_table_is_lifted_further(mug_scene: Scene) -> None:
    # With no planned lift the mug stays on the table; the stepped extra lift
    # (up to max_lift_height) must carry it off, and no extra lift must not.
    start = mug_scene.state()
    pose = handle_grasp(mug_scene)
    none = replace(FAST, lift_height=0.0, max_lift_height=0.0)
    stepped = replace(FAST, lift_height=0.0, max_lift_height=0.10)
    low = grasp(mug_scene, pose, none)
    mug_scene.set_state(start)
    high = grasp(mug_scene, pose, stepped)
    assert not low.lifted and low.held
    assert high.success and high.lift_height > 0.03
