"""The sensor's lookups give, bit for bit, what the per-pixel arithmetic gave."""

from __future__ import annotations

import numpy as np

from affsim.objects import make_object
from affsim.sim.scene import Scene
from affsim.sim.sensors import CameraConfig, PointCloudSensor


def test_seen_part_is_the_part_of_visual_geoms_only() -> None:
    scene = Scene(make_object("Mug", 0))
    geom = np.arange(-1, scene.model.ngeom)  # every id a segmentation pixel can hold
    before = np.where(geom >= 0, scene.geom_part[np.maximum(geom, 0)], -1)
    before = np.where(scene.visual_geom[np.maximum(geom, 0)] & (geom >= 0), before, -1)
    assert np.array_equal(scene.seen_part[geom + 1], before)
    assert scene.seen_part.dtype == scene.geom_part.dtype and (scene.seen_part >= 0).any()


def test_pixel_rays_back_project_as_the_per_pixel_formula() -> None:
    cfg = CameraConfig(n_cameras=1, n_points=1024)
    sensor = PointCloudSensor(cfg)
    h, w = cfg.height, cfg.width
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.3, 1.2, size=(h, w)).astype(np.float32)
    v, u = np.nonzero(rng.random((h, w)) < 0.3)
    f = (h / 2) / np.tan(np.deg2rad(cfg.fovy) / 2)
    z = depth[v, u]
    x_of, y_of = sensor._pixel_rays(depth.shape)
    assert np.array_equal(x_of[u] * z, (u + 0.5 - w / 2) / f * z)
    assert np.array_equal(y_of[v] * z, -(v + 0.5 - h / 2) / f * z)
    sensor.close()
