"""Point-cloud sensors: depth + segmentation cameras around the object.

Each observation places ``n_cameras`` cameras on a sphere around the object
(viewpoints drawn from the caller's rng), renders depth and segmentation
headless (``MUJOCO_GL=egl``; shadows and reflections off), back-projects the
object's pixels to world-frame points, fuses the views, and resamples to a
fixed ``n_points``.  Table and gripper pixels are dropped by segmentation.
Labels come from the segmentation too: a pixel shows one visual geom, and
each visual geom is one part, so labels are exact at part borders.

The renderer is created on first use, in the process that renders, and
dropped when pickled, so a sensor (or a scene holding one) can be sent to a
subprocess; it is closed before any fork (see :mod:`affsim.sim.gl`), so a
process that has rendered can fork workers that render too.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from affsim.checks import check_float, check_int
from affsim.pointcloud import farthest_point_sample
from affsim.sim.label_render import LabelRenderer
from affsim.sim.scene import MAX_CAMERAS, MAX_IMAGE_HEIGHT, MAX_IMAGE_WIDTH, Scene

SAMPLERS = ("fps", "voxel", "random")
# Points per observation at most: 16x the 4096 the envs use (a billion was a MemoryError).
MAX_POINTS = 65_536
MAX_DEPTH_NOISE = 0.1  # m: the most depth noise (std); more buries any object in noise


@dataclass(frozen=True)
class CameraConfig:
    """Sensor settings."""

    n_cameras: int = 3  # views fused per observation
    width: int = 320  # pixels
    height: int = 240
    fovy: float = 45.0  # vertical field of view, degrees
    distance: float | None = None  # m from the object centre; None: fit the object in view
    elevation: tuple[float, float] = (20.0, 65.0)  # degrees above the table, drawn uniformly
    n_points: int = 2048  # points returned
    sampler: str = "voxel"  # "voxel" (one point per cell, fast), "fps" (farthest point) or "random"
    depth_noise: float = 0.0  # std of Gaussian depth noise, m
    dropout: float = 0.0  # fraction of object pixels dropped at random

    def __post_init__(self) -> None:
        check_int("n_cameras", self.n_cameras, 1, MAX_CAMERAS)
        check_int("width", self.width, 16, MAX_IMAGE_WIDTH)
        check_int("height", self.height, 16, MAX_IMAGE_HEIGHT)
        if not 5.0 <= self.fovy <= 120.0:
            raise ValueError(f"fovy must be 5..120 degrees, got {self.fovy}")
        if self.sampler not in SAMPLERS:
            raise ValueError(f"sampler must be one of {SAMPLERS}, got {self.sampler!r}")
        check_float("dropout", self.dropout, 0.0, 1.0, high_open=True)
        check_float("depth_noise", self.depth_noise, 0.0, MAX_DEPTH_NOISE, unit="m")
        lo, hi = self.elevation
        if not -10.0 <= lo <= hi <= 90.0:
            raise ValueError(f"elevation range must lie in -10..90 degrees, got {self.elevation}")
        check_int("n_points", self.n_points, 1, MAX_POINTS)


@dataclass(frozen=True, eq=False)
class PointCloud:
    """A fused observation.

    Attributes:
        points: (N, 3) float32 world frame.
        labels: (N, 18) bool ground-truth affordances.
        part_ids: (N,) int32 part of each point.
        camera_positions: (K, 3) where the cameras were.
        normals: (N, 3) float32 surface normals of the rendered faces (world).
    """

    points: np.ndarray
    labels: np.ndarray
    part_ids: np.ndarray
    camera_positions: np.ndarray
    normals: np.ndarray


def look_at(position: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Camera rotation (3, 3): MuJoCo cameras look along -z with +y up."""
    fwd = np.asarray(target, float) - np.asarray(position, float)
    fwd /= np.linalg.norm(fwd)
    z = -fwd
    up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.99 else np.array([0.0, 1.0, 0.0])
    x = np.cross(up, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


class PointCloudSensor:
    """Renders fused, labelled point clouds of a scene's object."""

    def __init__(self, cfg: CameraConfig = CameraConfig()) -> None:
        self.cfg = cfg
        self._renderer = LabelRenderer(cfg.height, cfg.width)
        self._rays: tuple | None = None  # (shape, x per column, y per row) of _pixel_rays

    def __getstate__(self) -> dict:
        return {"cfg": self.cfg}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["cfg"])

    def close(self) -> None:
        self._renderer.close()

    def viewpoints(self, scene: Scene, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Camera positions (K, 3) on a sphere around the object, and its centre."""
        obj_lo, obj_hi = scene.obj.bounds
        corners = np.array(
            [
                [x, y, z]
                for x in (obj_lo[0], obj_hi[0])
                for y in (obj_lo[1], obj_hi[1])
                for z in (obj_lo[2], obj_hi[2])
            ]
        )
        world = scene.to_world(corners)
        centre = world.mean(axis=0)
        radius = float(np.linalg.norm(world - centre, axis=1).max())
        half = np.deg2rad(self.cfg.fovy) / 2
        dist = self.cfg.distance or 1.15 * radius / np.sin(
            half * min(1.0, self.cfg.width / self.cfg.height)
        )
        k = self.cfg.n_cameras
        az = (
            rng.uniform(0, 2 * np.pi)
            + 2 * np.pi * np.arange(k) / k
            + rng.uniform(-0.3, 0.3, size=k)
        )
        el = np.deg2rad(rng.uniform(*self.cfg.elevation, size=k))
        dirs = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)
        return centre + dist * dirs, centre

    def render_view(
        self, scene: Scene, cam: int, position: np.ndarray, target: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Depth (H, W) metres and geom-id segmentation (H, W) of one camera."""
        m, d = scene.model, scene.data
        cid = int(scene.cameras[cam])
        m.cam_pos[cid] = position
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, look_at(position, target).reshape(9))
        m.cam_quat[cid] = quat
        m.cam_fovy[cid] = self.cfg.fovy
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        depth, geom = self._renderer.render(m, d, cid)
        return depth, geom

    def _pixel_rays(self, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """x / depth of each column (W,) and y / depth of each row (H,) of this camera."""
        if self._rays is None or self._rays[0] != shape:
            h, w = shape
            f = (h / 2) / np.tan(np.deg2rad(self.cfg.fovy) / 2)
            u, v = np.arange(w), np.arange(h)
            self._rays = (shape, (u + 0.5 - w / 2) / f, -(v + 0.5 - h / 2) / f)
        return self._rays[1], self._rays[2]

    def _backproject(
        self, scene: Scene, cam: int, depth: np.ndarray, pix: np.ndarray
    ) -> np.ndarray:
        v, u = pix
        z = depth[v, u]
        # per column and row, the same arithmetic as per pixel: the same values
        x_of, y_of = self._pixel_rays(depth.shape)
        x = x_of[u] * z
        y = y_of[v] * z
        p_cam = np.stack([x, y, -z], axis=1)
        cid = int(scene.cameras[cam])
        rot = scene.data.cam_xmat[cid].reshape(3, 3)
        return p_cam @ rot.T + scene.data.cam_xpos[cid]

    def observe(self, scene: Scene, rng: np.random.Generator) -> PointCloud:
        """Render, fuse, label and resample one observation of the object."""
        cfg = self.cfg
        positions, centre = self.viewpoints(scene, rng)
        pts, parts, seen_from = [], [], []
        for k, pos in enumerate(positions):
            depth, geom = self.render_view(scene, k, pos, centre)
            part = scene.seen_part[geom + 1]  # one lookup: -1 off the object's visual geoms
            mask = part >= 0
            if cfg.dropout > 0:
                mask &= rng.random(mask.shape) >= cfg.dropout
            pix = np.nonzero(mask)
            if len(pix[0]) == 0:
                continue
            if cfg.depth_noise > 0:
                depth = depth + rng.normal(0.0, cfg.depth_noise, size=depth.shape).astype(
                    depth.dtype
                )
            p = self._backproject(scene, k, depth, pix)
            pts.append(p)
            parts.append(part[pix])
            seen_from.append(np.full(len(p), k))
        if not pts:
            raise RuntimeError("no camera saw the object: check the camera distance and elevation")
        points, part_ids = np.concatenate(pts), np.concatenate(parts)
        idx = resample(points, cfg.n_points, cfg.sampler, rng)
        # Normals from the view: facing the camera is all a depth image tells
        # (computed for the kept points only; each row on its own, so the same values).
        nrm = _normals_toward(points[idx], positions[np.concatenate(seen_from)[idx]])
        labels = scene.obj.part_label_matrix[part_ids[idx]]
        return PointCloud(
            points=points[idx].astype(np.float32),
            labels=labels,
            part_ids=part_ids[idx].astype(np.int32),
            camera_positions=positions,
            normals=nrm.astype(np.float32),
        )


def _normals_toward(points: np.ndarray, camera: np.ndarray) -> np.ndarray:
    v = camera - points
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)


def resample(points: np.ndarray, n: int, sampler: str, rng: np.random.Generator) -> np.ndarray:
    """Indices (n,) resampling a cloud to exactly ``n`` points.

    ``fps`` first thins dense clouds on a voxel grid (keeping ~2n points) so
    that farthest-point sampling stays fast; ``voxel`` keeps one random point
    per occupied voxel of a grid sized to give about n voxels.
    """
    m = len(points)
    if sampler == "random" or m <= n:
        return rng.choice(m, size=n, replace=m < n)
    if sampler == "voxel" or m > 2 * n:
        keep = _voxel_thin(points, 2 * n if sampler == "fps" else n, rng)
        if sampler == "voxel":
            return keep[rng.choice(len(keep), size=n, replace=len(keep) < n)]
        return keep[farthest_point_sample(points[keep], n, rng)]
    return farthest_point_sample(points, n, rng)


def _voxel_thin(points: np.ndarray, target: int, rng: np.random.Generator) -> np.ndarray:
    """Sorted indices of one point per occupied voxel: the first in a shuffled order.

    The grid starts sized to give ``target`` voxels over the bounding box and is
    refined (x0.7, up to five times) until at least ``target`` are occupied.
    The same points, and the same rng draws, as the loop it replaced (tested);
    only the bookkeeping is cheaper: per-column bounds (numpy's axis-0 min of
    an (N, 3) array is ~10x slower than three column mins), the grid's extent
    from the bounds instead of a max over every cell, occupied voxels counted
    on a flag array, and each voxel's first shuffled point found by
    ``minimum.at`` on ranks instead of a stable sort (both while the grid is
    not much larger than the cloud).
    """
    lo = np.array([points[:, i].min() for i in range(3)])
    extent = np.array([points[:, i].max() for i in range(3)]) - lo
    size = (float(np.prod(np.maximum(extent, 1e-4))) / target) ** (1 / 3)
    rel = points - lo  # >= 0, so truncation is floor
    m = len(points)
    for attempt in range(6):
        cells = (rel / size).astype(np.int64)
        # floor((hi - lo) / size) is the largest cell index: division is monotone
        dims = (extent / size).astype(np.int64) + 1
        keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]  # one int per voxel
        span = int(np.prod(dims))
        order = rng.permutation(m)  # drawn every round: the same rng stream as ever
        last = attempt == 5 or size < 1e-4
        if last or _count_voxels(keys, span) >= target:
            return _first_per_voxel(keys, order, span)
        size *= 0.7  # a surface fills few voxels of its bounding box: refine
    raise AssertionError("unreachable: the sixth round returns")


# Flag arrays over the grid beat hashing the keys while the grid is not much
# larger than the cloud; past that (a fine grid over a few points) sort.
_DENSE_GRID = 64


def _count_voxels(keys: np.ndarray, span: int) -> int:
    """How many distinct voxel keys (each in [0, span)) there are."""
    if span > _DENSE_GRID * len(keys):
        return len(np.unique(keys))
    occupied = np.zeros(span, dtype=bool)
    occupied[keys] = True
    return int(np.count_nonzero(occupied))


def _first_per_voxel(keys: np.ndarray, order: np.ndarray, span: int) -> np.ndarray:
    """Sorted indices of each voxel's first point in ``order`` (a permutation)."""
    if span > _DENSE_GRID * len(keys):
        _, first = np.unique(keys[order], return_index=True)
        return np.sort(order[first])
    rank = np.empty(len(order), dtype=np.int32)
    rank[order] = np.arange(len(order), dtype=np.int32)
    first = np.full(span, len(order), dtype=np.int32)
    np.minimum.at(first, keys, rank)
    return np.flatnonzero(rank == first[keys])
