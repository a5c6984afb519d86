"""One fused render pass gives what mujoco.Renderer's two passes (depth, segmentation) give."""

from __future__ import annotations

import pickle

import mujoco
import numpy as np
import pytest

from affsim.objects import make_object
from affsim.sim.label_render import LabelRenderer
from affsim.sim.scene import Scene
from affsim.sim.sensors import CameraConfig, PointCloudSensor


def _two_passes(scene: Scene, cid: int, h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """The reference: mujoco.Renderer, depth then segmentation (what the sensor did before)."""
    with mujoco.Renderer(scene.model, h, w) as r:
        r.enable_depth_rendering()
        r.update_scene(scene.data, camera=cid)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        depth = r.render().copy()
        r.disable_depth_rendering()
        r.enable_segmentation_rendering()
        r.update_scene(scene.data, camera=cid)
        seg = r.render()
    return depth, np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)


@pytest.mark.parametrize(("category", "seed"), [("Mug", 3), ("Chair", 1), ("Scissors", 0)])
def test_fused_pass_matches_two_renderer_passes(category: str, seed: int) -> None:
    scene = Scene(make_object(category, seed))
    scene.place_object(np.zeros(3), 0.4)
    cfg = CameraConfig(n_cameras=3)
    sensor = PointCloudSensor(cfg)
    positions, centre = sensor.viewpoints(scene, np.random.default_rng(seed))
    for k, pos in enumerate(positions):
        depth, geom = sensor.render_view(scene, k, pos, centre)
        ref_depth, ref_geom = _two_passes(scene, int(scene.cameras[k]), cfg.height, cfg.width)
        assert depth.dtype == np.float32 and geom.dtype == np.int32
        assert (geom >= 0).sum() > 500, "the object is in view"
        np.testing.assert_array_equal(geom, ref_geom)
        np.testing.assert_array_equal(depth, ref_depth)
    sensor.close()


def _fresh(scene: Scene, cam: int) -> tuple[np.ndarray, np.ndarray]:
    r = LabelRenderer(60, 80)
    try:
        return r.render(scene.model, scene.data, int(scene.cameras[cam]))
    finally:
        r.close()


def test_state_is_kept_per_model_and_bounded() -> None:
    scenes = [Scene(make_object("Mug", s)) for s in range(3)]
    sensor = PointCloudSensor(CameraConfig(n_cameras=2))
    for s in scenes:  # point two cameras at the object (render_view poses them)
        positions, centre = sensor.viewpoints(s, np.random.default_rng(0))
        for k, pos in enumerate(positions):
            sensor.render_view(s, k, pos, centre)
    sensor.close()
    view1 = [_fresh(s, 1) for s in scenes]
    assert not np.array_equal(_fresh(scenes[1], 0)[0], view1[1][0]), "two different views"
    r = LabelRenderer(60, 80, models=2)
    for s in scenes:
        r.render(s.model, s.data, int(s.cameras[0]))
    assert len(r._states) == 2 and id(scenes[0].model) not in r._states  # oldest out
    # back and forth between cached models, another camera: each render is its own
    # (a render that landed in the last-made context's framebuffer would read a stale image)
    for i in (2, 1, 2, 1):
        depth, geom = r.render(scenes[i].model, scenes[i].data, int(scenes[i].cameras[1]))
        np.testing.assert_array_equal(depth, view1[i][0])
        np.testing.assert_array_equal(geom, view1[i][1])
    assert scenes[2].model.vis.quality.offsamples == 4, "the model's own setting is restored"
    r.close()
    assert r._gl is None and not r._states
    # closed renderers rebuild on use, and pickle empty
    clone = pickle.loads(pickle.dumps(r))
    got = clone.render(scenes[2].model, scenes[2].data, int(scenes[2].cameras[1]))
    np.testing.assert_array_equal(got[1], view1[2][1])
    clone.close()


def test_bad_sizes_are_refused() -> None:
    with pytest.raises(ValueError, match="must be >= 1"):
        LabelRenderer(0, 10)
