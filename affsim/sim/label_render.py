"""Depth and geom ids of a camera in one render pass, with GPU state kept per model.

Why not ``mujoco.Renderer``: the sensor needs depth *and* segmentation of
the same view.  ``Renderer`` gives them in two passes, and both passes draw
with the same flags (``mjRND_SEGMENT`` and ``mjRND_IDCOLOR``: its depth mode
draws segment colours too, for precision), so one ``mjr_render`` followed by
one ``mjr_readPixels`` of colour and depth gives the same two images for half
the cost.  ``Renderer`` also builds a new ``MjrContext`` (the model's meshes
uploaded, ~100 ms) and an ``MjvScene`` of 10,000 geoms (~120 ms) whenever
the model changes, and keeps one; here the scene is sized to the model and
both are kept for the last few models (the compiled-model cache of
:mod:`affsim.sim.scene` hands out the same ``MjModel`` for a cached object),
and multisampling is off: a segmentation image has no use for it.

Fork safety is :mod:`affsim.sim.gl`'s: the renderer registers as a slot, so
the before-fork handler closes it, and a child that finds one made by its
parent drops it untouched.
"""

from __future__ import annotations

import os
from collections import OrderedDict

import mujoco
import numpy as np

from affsim.sim import gl

# Visual geoms MuJoCo adds beyond the model's own (decor, frames) never reach a
# sensor view with the default options; a margin keeps a full scene impossible.
_SCENE_MARGIN = 64


class _ModelState:
    """The per-model GPU state: uploaded assets, the scene, the camera, the buffers."""

    def __init__(self, model: mujoco.MjModel, height: int, width: int) -> None:
        buffer = (model.vis.global_.offheight, model.vis.global_.offwidth)
        if height > buffer[0] or width > buffer[1]:
            raise ValueError(
                f"a {height}x{width} image does not fit the model's offscreen buffer "
                f"{buffer[0]}x{buffer[1]}: render smaller images or raise "
                "visual.global_.offwidth/offheight in the scene"
            )
        self.model = model  # held so that the id() key is never reused while cached
        saved = model.vis.quality.offsamples
        model.vis.quality.offsamples = 0  # read once, when the context is made
        try:
            self.context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_50)
        finally:
            model.vis.quality.offsamples = saved
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        # depth read back as mujoco.Renderer reads it (0 at the far plane), which
        # _metric_depth inverts
        self.context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self.scene = mujoco.MjvScene(model, maxgeom=model.ngeom + _SCENE_MARGIN)
        self.option = mujoco.MjvOption()
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.rgb = np.empty((height, width, 3), dtype=np.uint8)
        self.depth = np.empty((height, width), dtype=np.float32)

    def free(self) -> None:
        self.context.free()


class LabelRenderer:
    """Renders (depth, geom id) images of a model's fixed cameras.

    One offscreen GL context per instance, made on first use in the calling
    process; GPU state for at most ``models`` models, least recently used
    first out.  A renderer pickles empty (it rebuilds on first use).

    Args:
        height, width: image size in pixels.
        models: how many models' GPU state to keep.
    """

    def __init__(self, height: int, width: int, models: int = 8) -> None:
        if height < 1 or width < 1 or models < 1:
            raise ValueError(
                f"height, width and models must be >= 1, got {height}, {width}, {models}"
            )
        self.height, self.width, self.models = int(height), int(width), int(models)
        self._gl = None
        self._states: OrderedDict[int, _ModelState] = OrderedDict()
        self._pid = 0
        gl.register_slot(self)

    def render(
        self, model: mujoco.MjModel, data: mujoco.MjData, camera_id: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Depth (H, W) float32 metres and geom ids (H, W) int32 (-1: no geom).

        ``data`` must hold the camera's current pose (``mj_kinematics`` and
        ``mj_camlight`` after moving it).  Both arrays are new.
        """
        state = self._state(model)
        state.camera.fixedcamid = int(camera_id)
        scene = state.scene
        mujoco.mjv_updateScene(
            model, data, state.option, None, state.camera, mujoco.mjtCatBit.mjCAT_ALL, scene
        )
        flags = scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        self._gl.make_current()
        # the bound framebuffer is GL-context state, and every model's MjrContext
        # has its own: bind this one's, or the render lands in the last one made
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, state.context)
        mujoco.mjr_render(state.rect, scene, state.context)
        mujoco.mjr_readPixels(state.rgb, state.depth, state.rect, state.context)
        # GL's rows run bottom-up
        return _metric_depth(np.flipud(state.depth), model), _geom_ids(np.flipud(state.rgb), scene)

    def _state(self, model: mujoco.MjModel) -> _ModelState:
        if self._gl is not None and self._pid != os.getpid():
            self._drop()  # made by the parent before a fork: never touch it here
        if self._gl is None:
            gl.check_fork_safe()
            self._gl = mujoco.GLContext(self.width, self.height)
            self._pid = os.getpid()
        self._gl.make_current()
        key = id(model)
        state = self._states.get(key)
        if state is None or state.model is not model:
            state = self._states[key] = _ModelState(model, self.height, self.width)
            while len(self._states) > self.models:
                self._states.popitem(last=False)[1].free()
        self._states.move_to_end(key)
        return state

    def close(self) -> None:
        """Free the GL state (if this process made it; otherwise drop it untouched)."""
        if self._gl is not None and self._pid == os.getpid():
            self._gl.make_current()
            for state in self._states.values():
                state.free()
            self._gl.free()
        self._drop()

    def _drop(self) -> None:
        if self._gl is not None and self._pid != os.getpid():
            gl.keep_forever((self._gl, self._states))
        self._gl = None
        self._states = OrderedDict()

    def __del__(self, _getpid=os.getpid) -> None:
        # freeing an inherited context would call into the parent's driver state
        if getattr(self, "_gl", None) is not None and self._pid != _getpid():
            gl.keep_forever((self._gl, self._states))

    def __getstate__(self) -> dict:
        return {"height": self.height, "width": self.width, "models": self.models}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["height"], state["width"], state["models"])


def _metric_depth(buffer: np.ndarray, model: mujoco.MjModel) -> np.ndarray:
    """Window depth (reversed z, as MuJoCo draws) -> metres along the view axis.

    Computed exactly as ``mujoco.Renderer`` does (float32 frustum coefficients,
    float64 division, cast back), so both give bit-identical depth.
    """
    extent = model.stat.extent
    near = np.float32(model.vis.map.znear * extent)
    far = np.float32(model.vis.map.zfar * extent)
    c = -(far + near) / (far - near)
    d = -(np.float32(2) * far * near) / (far - near)
    c = np.float32(-0.5) * c - np.float32(0.5)  # the reversed-z projection
    d = np.float32(-0.5) * d
    return (d / (buffer.astype(np.float64) + c)).astype(np.float32)


def _geom_ids(rgb: np.ndarray, scene: mujoco.MjvScene) -> np.ndarray:
    """Segment colours (H, W, 3) -> model geom ids (H, W) int32, -1 for background and non-geoms."""
    # 24-bit colours fit int32 (half the memory traffic of int64: the same values)
    segid = rgb[..., 0].astype(np.int32) | (rgb[..., 1].astype(np.int32) << 8)
    segid |= rgb[..., 2].astype(np.int32) << 16
    n = scene.ngeom
    # colour 0 is the background; every colour past the scene's geoms (index n + 1) is none
    lookup = np.full(n + 2, -1, dtype=np.int32)
    geom_type = int(mujoco.mjtObj.mjOBJ_GEOM)
    for g in scene.geoms[:n]:
        if g.segid != -1 and g.objtype == geom_type:
            lookup[g.segid + 1] = g.objid
    return lookup[np.minimum(segid, n + 1, out=segid)]
