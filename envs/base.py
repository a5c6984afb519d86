"""The shared machinery of the one-step affsim environments.

An episode: draw (category, affordance) from the configured pairs, an object
of the configured split and a question of the instruction split; place the
object at a random pose on the table; observe it with the point-cloud
sensor.  The single ``step`` executes the action with a physics primitive
(subclasses: touch, grasp) and ends the episode.

Scenes are cached per object (least recently used dropped), so a later
episode with the same object only resets the simulation state.  All
randomness comes from ``self.np_random``: the same seed gives the same
episode, bit for bit.
"""

from __future__ import annotations

import string
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from scipy.spatial import cKDTree

from affsim import instructions, vocab
from affsim.checks import check_int
from affsim.envs import render as draw
from affsim.envs.actions import Workspace, check_action
from affsim.envs.config import MAX_REDRAWS, EnvConfig
from affsim.envs.objects import ObjectPool, PoolObject
from affsim.envs.registration import InstructionText, warn_if_next_step
from affsim.objects import LabeledObject, make_object
from affsim.sim.gl import RendererSlot
from affsim.sim.scene import Scene, SceneConfig
from affsim.sim.sensors import PointCloud, PointCloudSensor

MAX_INSTRUCTION = 256  # characters in the instruction Text space
POINT_BOUND = 10.0  # m: the points Box; observed points are clipped to it (the table is 3 m wide)
MAX_DEPTH = 10.0  # m: the depth Box; farther pixels (the background) read as this
REGION_SAMPLE = 2048  # surface points per object for distances to the region
RESET_OPTIONS = ("category", "affordance", "object_index", "question")


@dataclass
class _Entry:
    """A cached object: its scene and a fixed dense surface sample (object frame)."""

    scene: Scene
    xyz: np.ndarray  # (REGION_SAMPLE, 3) object frame
    labels: np.ndarray  # (REGION_SAMPLE, 18) bool

    @classmethod
    def build(cls, obj: LabeledObject, cfg: SceneConfig) -> _Entry:
        # A fixed generator: the region sample is part of the object, not of the episode.
        s = obj.sample_points(REGION_SAMPLE, np.random.default_rng(0))
        return cls(Scene(obj, cfg), s.xyz.astype(np.float64), s.labels)


@dataclass
class _Episode:
    category: str
    affordance: str
    object_index: int
    object_seed: int
    question: str
    entry: _Entry
    cloud: PointCloud
    workspace: Workspace
    obs: dict[str, Any]
    region_world: np.ndarray  # (R, 3) the region's surface sample at the placed pose
    region_geoms: np.ndarray  # visual geom ids of the region's parts
    view_centre: np.ndarray
    view_radius: float
    object_id: str = ""  # the object's id (objects=), or "{category}/{seed}" (procedural)
    redraws: int = 0  # draws replaced because the asked region showed too few points
    done: bool = False
    overlay: dict[str, Any] = field(default_factory=dict)  # what render() draws of the action


class AffordanceEnv(gym.Env[dict, np.ndarray]):
    """Base class of affsim/Touch-v0 and affsim/Grasp-v0 (see those for the docs)."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 2,
        # One-step episodes: a vector env should reset in the same step, so
        # every step() call is one episode (``affsim.envs.make_vec`` uses this).
        "autoreset_mode": AutoresetMode.SAME_STEP,
    }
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
        self.scene_config = SceneConfig()
        # objects=: a library, paths or instances (affsim.envs.objects); else procedural.
        self._pool = ObjectPool(self.config) if self.config.objects else None
        if self._pool is not None:
            self._categories = self._pool.categories
            self._affordances = {}
        else:
            pairs = self.config.pairs()
            self._categories = tuple(dict.fromkeys(c for c, _ in pairs))
            self._affordances = {
                c: tuple(a for cc, a in pairs if cc == c) for c in self._categories
            }
        self.observation_space = self._observation_space()
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.action_dim,), dtype=np.float32)
        self._sensor = PointCloudSensor(self.config.camera_config())
        self._entries: OrderedDict[tuple[str, int], _Entry] = OrderedDict()
        self._episode: _Episode | None = None
        self._renderers: dict[str, RendererSlot] = {}  # fork-safe (affsim.sim.gl)
        warn_if_next_step(self)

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

    def _entry(self, category: str, seed: int, item: PoolObject | None = None) -> _Entry:
        """The cached scene of procedural ``(category, seed)``, or of ``item`` (by its id)."""
        key = (category, seed) if item is None else ("object", item.object_id)
        entry = self._entries.get(key)
        if entry is None:
            entry = self._entries[key] = _Entry.build(
                make_object(category, seed) if item is None else item.obj, self.scene_config
            )
            while len(self._entries) > self.config.max_cached_scenes:
                self._entries.popitem(last=False)
        else:
            self._entries.move_to_end(key)
        return entry

    def _draw_episode(self, rng: np.random.Generator, options: dict[str, Any]):
        """(category, affordance, object index, question): drawn, then overridden by options."""
        if not isinstance(options, Mapping):
            raise TypeError(
                f"reset options must be a dict with keys among {', '.join(RESET_OPTIONS)}, got {options!r}"
            )
        unknown = sorted(set(options) - set(RESET_OPTIONS), key=repr)
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; valid: {', '.join(RESET_OPTIONS)}")
        if self._pool is not None:
            return self._draw_pool_episode(rng, options)
        # Always the same draws in the same order, whatever the options, so an
        # override changes only what it names.
        u_cat, u_aff = rng.random(2)
        k = int(rng.integers(self.config.objects_per_split))
        category = self._categories[int(u_cat * len(self._categories))]
        if "category" in options:
            category = _option_name("category", options["category"], self._categories)
        affs = self._affordances[category]
        affordance = affs[int(u_aff * len(affs))]
        if "affordance" in options:
            affordance = _option_name("affordance", options["affordance"], affs, category)
        if "object_index" in options:
            k = check_int(
                "reset option 'object_index'",
                options["object_index"],
                0,
                self.config.objects_per_split - 1,
            )
        seed = self.config.object_seed(k)
        question = self._question(rng, options, category, affordance)
        return category, affordance, k, seed, question, None

    def _draw_pool_episode(self, rng: np.random.Generator, options: Mapping[str, Any]):
        """As :meth:`_draw_episode`, over ``objects=``: category, then object k, then affordance."""
        assert self._pool is not None
        u_cat, u_aff = rng.random(2)
        category = self._categories[int(u_cat * len(self._categories))]
        if "category" in options:
            category = _option_name("category", options["category"], self._categories)
        objs = self._pool.by_category[category]
        k = int(rng.integers(len(objs)))
        if "object_index" in options:
            k = check_int(
                f"reset option 'object_index' ({category} has {len(objs)} objects in this split)",
                options["object_index"],
                0,
                len(objs) - 1,
            )
        item = objs[k]
        affordance = item.affordances[int(u_aff * len(item.affordances))]
        if "affordance" in options:
            affordance = _option_name(
                "affordance", options["affordance"], item.affordances, item.object_id
            )
        question = self._question(rng, options, category, affordance)
        return category, affordance, k, int(item.obj.seed), question, item

    def _question(
        self, rng: np.random.Generator, options: Mapping[str, Any], category: str, affordance: str
    ) -> str:
        pool = instructions.instructions(
            category, affordance, self.config.instruction_split, self.config.style
        )
        question = instructions.choose(pool, rng)
        if "question" in options:
            question = options["question"]
            accepted = f"a string of 1..{MAX_INSTRUCTION} printable ASCII characters"
            if not isinstance(question, str):
                raise TypeError(f"reset option 'question' must be {accepted}, got {question!r}")
            if not self.observation_space["instruction"].contains(question):
                raise ValueError(f"reset option 'question' must be {accepted}, got {question!r}")
        return question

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
        rng = self.np_random
        redraws = 0
        while True:
            drawn = self._draw_episode(rng, options or {})
            category, affordance, k, obj_seed, question, item = drawn
            r = self.config.placement_range
            xy = rng.uniform(-r, r, size=2)
            yaw = float(rng.uniform(0.0, 2.0 * np.pi))
            entry = self._entry(category, obj_seed, item)
            scene = entry.scene
            scene.place_object(np.array([xy[0], xy[1], 0.0]), yaw)
            cloud = self._sensor.observe(scene, rng)
            aff = vocab.AFFORDANCE_INDEX[affordance]
            shown = int(cloud.labels[:, aff].sum())
            if shown >= self.config.min_region_points or redraws == MAX_REDRAWS:
                break
            redraws += 1  # the next draw continues the same generator: still the seed's
        obs: dict[str, Any] = {
            "points": np.clip(cloud.points, -POINT_BOUND, POINT_BOUND).astype(np.float32),
            "instruction": question,
        }
        if self.config.observe_rgb or self.config.observe_depth:
            rgb, depth = self._camera_images(scene)
            if self.config.observe_rgb:
                obs["rgb"] = rgb
            if self.config.observe_depth:
                if self.config.depth_noise > 0:
                    depth = depth + rng.normal(0.0, self.config.depth_noise, depth.shape)
                obs["depth"] = np.clip(depth, 0.0, MAX_DEPTH).astype(np.float32)
        if self.config.observe_normals:
            obs["normals"] = np.clip(cloud.normals, -1.0, 1.0).astype(np.float32)
        region_parts = [i for i, p in enumerate(scene.obj.parts) if affordance in p.affordances]
        corners = scene.to_world(_corners(scene.obj.bounds))
        centre = corners.mean(axis=0)
        self._episode = _Episode(
            category=category,
            affordance=affordance,
            object_index=k,
            object_seed=obj_seed,
            question=question,
            entry=entry,
            cloud=cloud,
            workspace=Workspace.from_points(obs["points"]),
            obs=obs,
            region_world=scene.to_world(entry.xyz[entry.labels[:, aff]]),
            region_geoms=np.flatnonzero(scene.visual_geom & np.isin(scene.geom_part, region_parts)),
            view_centre=centre,
            view_radius=float(np.linalg.norm(corners - centre, axis=1).max()),
            object_id=f"{category}/{obj_seed}" if item is None else item.object_id,
            redraws=redraws,
        )
        info = self._episode_info()
        info.update(
            gt_mask=cloud.labels[:, aff].copy(),
            part_ids=cloud.part_ids.copy(),
            part_names=scene.obj.part_names,
            region_parts=tuple(scene.obj.parts[i].name for i in region_parts),
            camera_positions=np.asarray(cloud.camera_positions, dtype=np.float64).copy(),
            workspace_centre=self._episode.workspace.centre.copy(),
            workspace_half_extent=self._episode.workspace.half_extent.copy(),
            object_position=np.array([xy[0], xy[1], 0.0]),
            object_yaw=yaw,
        )
        return copy_obs(obs), info

    def _episode_info(self) -> dict[str, Any]:
        ep = self._episode
        assert ep is not None
        return {
            "category": ep.category,
            "affordance": ep.affordance,
            "question": ep.question,
            "object_index": ep.object_index,
            "object_seed": ep.object_seed,
            "object_id": ep.object_id,
            "redraws": ep.redraws,
        }

    # ------------------------------------------------------------------- step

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

    def _execute(self, action: np.ndarray, ep: _Episode) -> dict[str, Any]:
        """Run the primitive; returns the step info (with ``success`` and ``terms``)."""
        raise NotImplementedError

    def _distance_to_region(self, ep: _Episode, positions: np.ndarray) -> np.ndarray:
        """(M,) distance from each world position to the region's surface sample."""
        if len(ep.region_world) == 0 or len(positions) == 0:
            return np.full(len(positions), np.inf)
        d, _ = cKDTree(ep.region_world).query(np.asarray(positions, dtype=np.float64))
        return np.asarray(d, dtype=np.float64)

    # ----------------------------------------------------------------- render

    def _renderer(self, purpose: str, model: mujoco.MjModel, h: int, w: int) -> mujoco.Renderer:
        slot = self._renderers.get(purpose)
        if slot is None:
            slot = self._renderers[purpose] = RendererSlot()
        return slot.get(model, h, w)

    def _camera_images(self, scene: Scene) -> tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) and depth (H, W) from the first sensor camera (posed by observe)."""
        cfg = self.config
        r = self._renderer("camera", scene.model, cfg.camera_height, cfg.camera_width)
        cam = int(scene.cameras[0])
        r.update_scene(scene.data, camera=cam)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(scene.data, camera=cam)
        depth = r.render().astype(np.float64)
        r.disable_depth_rendering()
        return rgb, depth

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

    def _draw_action(self, scn: mujoco.MjvScene, ep: _Episode) -> None:
        """Add the last action's decoration geoms (subclasses)."""

    # ------------------------------------------------------------- lifecycle

    def close(self) -> None:
        for slot in self._renderers.values():
            slot.close()
        self._renderers = {}
        self._sensor.close()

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


def _corners(bounds: np.ndarray) -> np.ndarray:
    lo, hi = np.asarray(bounds)
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )


def _option_name(option: str, value: object, valid: tuple[str, ...], category: str = "") -> str:
    """The canonical name of reset option ``category`` or ``affordance``, one of ``valid``."""
    plural = {"category": "categories", "affordance": "affordances"}[option]
    accepted = (
        f"one of this env's {plural}{' for ' + category if category else ''} ({', '.join(valid)})"
    )
    if not isinstance(value, str):
        raise TypeError(f"reset option {option!r} must name {accepted}, got {value!r}")
    try:
        if option == "category":
            name = vocab.object_category(value)  # a new category of objects= too
        else:
            name = vocab.canonical_affordance(value, allow_synonyms=False)
    except ValueError:
        name = None
    if name not in valid:
        raise ValueError(f"reset option {option!r} must name {accepted}, got {value!r}")
    return name


def copy_obs(obs: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of an observation dict that shares no array with ``obs``.

    Each ``np.ndarray`` value is copied; other values (the instruction string)
    are immutable and kept.  Envs return these so that a caller writing into an
    observation cannot change the env's own (an episode's cached cloud).
    """
    return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in obs.items()}
