"""Drawing helpers for ``render_mode="rgb_array"``: a fixed view, the region, the action.

The region is shown by recolouring the object's visual geoms of the region's
parts in the *rendered* scene (``mjvScene``), never in the model, which is
shared by every scene of the same object.  Actions are drawn as extra
decoration geoms added after ``update_scene``.
"""

from __future__ import annotations

import mujoco
import numpy as np

REGION_RGBA = np.array([1.0, 0.5, 0.05, 1.0], dtype=np.float32)  # the asked affordance's parts
ACTION_RGBA = np.array([0.15, 0.45, 1.0, 1.0], dtype=np.float32)  # the commanded stroke or pose
HIT_RGBA = np.array([0.1, 0.85, 0.2, 1.0], dtype=np.float32)  # a contact inside the region
MISS_RGBA = np.array([0.9, 0.1, 0.1, 1.0], dtype=np.float32)  # a contact outside it
VIEW_AZIMUTH = 135.0  # degrees: the fixed render camera, in the world frame
VIEW_ELEVATION = -30.0


def view_camera(centre: np.ndarray, radius: float, fovy: float = 45.0) -> mujoco.MjvCamera:
    """A free camera looking at ``centre`` from the fixed direction, fitting ``radius``."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.distance = 1.4 * max(radius, 0.02) / np.sin(np.deg2rad(fovy) / 2)
    cam.azimuth = VIEW_AZIMUTH
    cam.elevation = VIEW_ELEVATION
    return cam


def colour_geoms(scn: mujoco.MjvScene, geom_ids: np.ndarray, rgba: np.ndarray) -> None:
    """Recolour the rendered copies of model geoms ``geom_ids``."""
    ids = set(int(g) for g in geom_ids)
    for i in range(scn.ngeom):
        g = scn.geoms[i]
        if g.objtype == int(mujoco.mjtObj.mjOBJ_GEOM) and g.objid in ids:
            g.rgba[:] = rgba


def _next(scn: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    if scn.ngeom >= scn.maxgeom:
        return None
    scn.ngeom += 1
    return scn.geoms[scn.ngeom - 1]


def add_sphere(scn: mujoco.MjvScene, pos: np.ndarray, radius: float, rgba: np.ndarray) -> None:
    g = _next(scn)
    if g is not None:
        mujoco.mjv_initGeom(
            g,
            int(mujoco.mjtGeom.mjGEOM_SPHERE),
            np.array([radius, radius, radius]),
            np.asarray(pos, dtype=np.float64),
            np.eye(3).reshape(9),
            np.asarray(rgba, dtype=np.float32),
        )


def add_segment(
    scn: mujoco.MjvScene,
    start: np.ndarray,
    end: np.ndarray,
    width: float,
    rgba: np.ndarray,
    *,
    arrow: bool = False,
) -> None:
    """A capsule (or an arrow pointing at ``end``) between two world points."""
    if np.linalg.norm(np.asarray(end) - np.asarray(start)) < 1e-9:
        return
    g = _next(scn)
    if g is None:
        return
    kind = mujoco.mjtGeom.mjGEOM_ARROW if arrow else mujoco.mjtGeom.mjGEOM_CAPSULE
    mujoco.mjv_initGeom(
        g, int(kind), np.zeros(3), np.zeros(3), np.eye(3).reshape(9), np.asarray(rgba, np.float32)
    )
    mujoco.mjv_connector(
        g, int(kind), width, np.asarray(start, np.float64), np.asarray(end, np.float64)
    )


def render_scene(
    renderer: mujoco.Renderer,
    data: mujoco.MjData,
    camera: mujoco.MjvCamera,
    region_geoms: np.ndarray,
    draw=None,
) -> np.ndarray:
    """(H, W, 3) uint8: the scene from ``camera``, region coloured, ``draw(scn)`` added."""
    renderer.update_scene(data, camera=camera)
    scn = renderer.scene
    scn.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    scn.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    colour_geoms(scn, region_geoms, REGION_RGBA)
    if draw is not None:
        draw(scn)
    return renderer.render().copy()
