"""The shared machinery of the affsim environments.

:class:`EpisodeEnv` is the Gymnasium side every affsim env shares: the
spaces, ``reset`` (an episode from its :class:`affsim.envs.episodes.EpisodeSampler`,
which it composes rather than inherits: draw, place, observe, region), the
fixed-view ``render``, ``close`` and pickling.  :class:`AffordanceEnv` adds
the one-step ``step`` of affsim/Touch and affsim/Grasp: execute the action
once with a physics primitive (subclasses) and end the episode.  The
multi-step affsim/GraspControl builds on :class:`EpisodeEnv` directly.

All randomness comes from ``self.np_random``: the same seed gives the same
episode, bit for bit.
"""

from __future__ import annotations

import string
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from scipy.spatial import cKDTree

from affsim.envs import render as draw
from affsim.envs.actions import Workspace, check_action
from affsim.envs.config import EnvConfig
from affsim.envs.episodes import (
    MAX_DEPTH,
    MAX_INSTRUCTION,
    POINT_BOUND,
    REGION_SAMPLE,
    RESET_OPTIONS,
    Episode,
    EpisodeSampler,
    SceneCache,
)
from affsim.envs.objects import ObjectPool
from affsim.envs.registration import InstructionText, warn_if_next_step
from affsim.sim.gl import RendererSlot
from affsim.sim.scene import Scene, SceneConfig
from affsim.sim.sensors import PointCloudSensor

__all__ = [
    "MAX_DEPTH",
    "MAX_INSTRUCTION",
    "POINT_BOUND",
    "REGION_SAMPLE",
    "RESET_OPTIONS",
    "AffordanceEnv",
    "EpisodeEnv",
    "copy_obs",
]


class EpisodeEnv(gym.Env[dict, np.ndarray]):
    """What every affsim env shares: spaces, the sampled episode, render, close, pickling."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 2}
    task: ClassVar[str] = ""
    # The EnvConfig task (its table of pairs) when it is not ``task``: a new
    # env on the grasp pairs keeps its own ``task``, so that the one-step
    # policies (envs.policies) refuse it instead of sending grasp actions.
    config_task: ClassVar[str | None] = None
    action_dim: ClassVar[int] = 0

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.config = EnvConfig.from_kwargs(self.config_task or self.task, kwargs)
        self.scene_config = self._scene_config()
        # objects=: a library, paths or instances (affsim.envs.objects); else procedural.
        pool = ObjectPool(self.config) if self.config.objects else None
        self._sampler = EpisodeSampler(
            self.config,
            pool,
            SceneCache(self.config.max_cached_scenes, self.scene_config),
            PointCloudSensor(self.config.camera_config()),
            self._pose_joints if self.scene_config.articulated else None,
            self._accept if self.scene_config.articulated else None,
        )
        self.observation_space = self._observation_space()
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.action_dim,), dtype=np.float32)
        self._episode: Episode | None = None
        self._renderers: dict[str, RendererSlot] = {}  # fork-safe (affsim.sim.gl)
        warn_if_next_step(self)

    def _scene_config(self) -> SceneConfig:
        """The scenes this env builds (an articulated env simulates the joints)."""
        return SceneConfig()

    def _pose_joints(self, scene: Scene, affordance: str, rng: np.random.Generator) -> None:
        """Set an articulated episode's joint values after placing (articulated envs)."""

    def _accept(self, obj, affordance: str) -> bool:
        """Whether ``obj`` may be asked ``affordance`` (articulated envs; False redraws)."""
        return True

    # ----------------------------------------------------------------- spaces

    def _observation_space(self) -> spaces.Dict:
        cfg = self.config
        n, h, w = cfg.n_points, cfg.camera_height, cfg.camera_width
        d: dict[str, spaces.Space] = {
            "points": spaces.Box(-POINT_BOUND, POINT_BOUND, shape=(n, 3), dtype=np.float32),
            # A Text (== spaces.Text) that also survives AsyncVectorEnv's shared memory.
            "instruction": InstructionText(MAX_INSTRUCTION, charset=string.printable),
        }
        if cfg.observe_rgb:
            d["rgb"] = spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8)
        if cfg.observe_depth:
            d["depth"] = spaces.Box(0.0, MAX_DEPTH, shape=(h, w), dtype=np.float32)
        if cfg.observe_normals:
            d["normals"] = spaces.Box(-1.0, 1.0, shape=(n, 3), dtype=np.float32)
        return spaces.Dict(d)

    # ------------------------------------------------------------------ reset

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode.

        Args:
            seed: seeds ``self.np_random`` (None: continue its stream).
            options: overrides of the drawn episode: ``category``,
                ``affordance``, ``object_index`` (k of the split's seeds) and
                ``question``; the random draws are made all the same.
        """
        super().reset(seed=seed)
        self._episode = ep = self._sampler.sample(self.np_random, options or {})
        info = self._episode_info()
        info.update(ep.reset_info())
        return copy_obs(ep.obs), info

    def _episode_info(self) -> dict[str, Any]:
        ep = self._episode
        assert ep is not None
        return ep.info()

    # ----------------------------------------------------------------- render

    def _renderer(self, purpose: str, model: mujoco.MjModel, h: int, w: int) -> mujoco.Renderer:
        slot = self._renderers.get(purpose)
        if slot is None:
            slot = self._renderers[purpose] = RendererSlot()
        return slot.get(model, h, w)

    def render(self) -> np.ndarray | None:
        """(H, W, 3) uint8 from a fixed camera: the region's parts in orange, the action drawn."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; make the env with render_mode='rgb_array'"
            )
            return None
        ep = self._episode
        if ep is None:
            raise gym.error.ResetNeeded("call reset() before render()")
        scene = ep.entry.scene
        cfg = self.config
        r = self._renderer("view", scene.model, cfg.render_height, cfg.render_width)
        cam = draw.view_camera(ep.view_centre, ep.view_radius)
        return draw.render_scene(
            r, scene.data, cam, ep.region_geoms, lambda scn: self._draw_action(scn, ep)
        )

    def _draw_action(self, scn: mujoco.MjvScene, ep: Episode) -> None:
        """Add the last action's decoration geoms (subclasses)."""

    # ------------------------------------------------------------- lifecycle

    def close(self) -> None:
        for slot in self._renderers.values():
            slot.close()
        self._renderers = {}
        self._sampler.close()

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderers"] = {}  # GL contexts do not pickle; they are made again on use
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    # ------------------------------------------------------------ public API

    @property
    def workspace(self) -> Workspace:
        """The current episode's workspace (normalised positions map to it)."""
        if self._episode is None:
            raise gym.error.ResetNeeded(
                "call reset() first: the workspace comes from the observation"
            )
        return self._episode.workspace

    @property
    def scene(self) -> Scene:
        """The current episode's Scene (for inspection; stepping it bypasses the env)."""
        if self._episode is None:
            raise gym.error.ResetNeeded("call reset() first")
        return self._episode.entry.scene


class AffordanceEnv(EpisodeEnv):
    """Base class of affsim/Touch-v0 and affsim/Grasp-v0 (see those for the docs): one-step episodes."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 2,
        # One-step episodes: a vector env should reset in the same step, so
        # every step() call is one episode (``affsim.envs.make_vec`` uses this).
        "autoreset_mode": AutoresetMode.SAME_STEP,
    }

    def step(self, action: np.ndarray) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Execute the action once; the episode always ends (terminated=True)."""
        ep = self._episode
        if ep is None or ep.done:
            raise gym.error.ResetNeeded(
                "call reset() before step(): an affsim episode is a single step"
            )
        a = check_action(action, self.action_space.shape)
        outcome = self._execute(np.clip(a, -1.0, 1.0), ep)
        ep.done = True
        info = self._episode_info()
        info.update(outcome)
        reward = float(outcome["success"])
        return copy_obs(ep.obs), reward, True, False, info

    def _execute(self, action: np.ndarray, ep: Episode) -> dict[str, Any]:
        """Run the primitive; returns the step info (with ``success`` and ``terms``)."""
        raise NotImplementedError

    def _distance_to_region(self, ep: Episode, positions: np.ndarray) -> np.ndarray:
        """(M,) distance from each world position to the region's surface sample."""
        if len(ep.region_world) == 0 or len(positions) == 0:
            return np.full(len(positions), np.inf)
        d, _ = cKDTree(ep.region_world).query(np.asarray(positions, dtype=np.float64))
        return np.asarray(d, dtype=np.float64)


def copy_obs(obs: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of an observation dict that shares no array with ``obs``.

    Each ``np.ndarray`` value is copied; other values (the instruction string)
    are immutable and kept.  Envs return these so that a caller writing into an
    observation cannot change the env's own (an episode's cached cloud).
    """
    return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in obs.items()}
