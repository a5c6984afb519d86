"""The episode sampler of the affsim envs and of the oracle benchmark.

An episode: draw (category, affordance) from the configured pairs, an object
of the configured split and a question of the instruction split; place the
object at a random pose on the table; observe it with the point-cloud
sensor; locate the asked region.  :class:`EpisodeSampler` does all of it
from an :class:`~affsim.envs.config.EnvConfig`, the object source (the
procedural objects, or an :class:`~affsim.envs.objects.ObjectPool`), a
:class:`SceneCache`, a sensor and the caller's ``np.random.Generator``; it
holds no reference to an env, so Touch, Grasp and GraspControl compose it,
and the oracle benchmark uses its placement and observation
(:func:`place_and_observe`, :func:`region_points`) on its own draws.

Scenes are cached per object (least recently used dropped), so a later
episode with the same object only resets the simulation state.  All
randomness comes from the generator passed in: the same seed gives the same
episode, bit for bit.
"""

from __future__ import annotations

import string
from collections import OrderedDict
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from affsim import instructions, vocab
from affsim.checks import check_int
from affsim.envs.actions import Workspace
from affsim.envs.config import MAX_REDRAWS, EnvConfig
from affsim.envs.objects import ObjectPool, PoolObject
from affsim.envs.registration import InstructionText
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
class SceneEntry:
    """A cached object: its scene and a fixed dense surface sample (object frame).

    The sample (hidden faces culled: a third of a fresh Touch episode) is
    drawn the first time it is read: a Touch or Grasp episode needs it only
    for the distance from a contact that missed the region.  A fixed
    generator makes it the same whenever that is.
    """

    scene: Scene
    _sample: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    @classmethod
    def build(cls, obj: LabeledObject, cfg: SceneConfig) -> SceneEntry:
        return cls(Scene(obj, cfg))

    def _drawn(self) -> tuple[np.ndarray, np.ndarray]:
        if self._sample is None:
            # A fixed generator: the region sample is part of the object, not of the episode.
            s = self.scene.obj.sample_points(REGION_SAMPLE, np.random.default_rng(0))
            self._sample = (s.xyz.astype(np.float64), s.labels)
        return self._sample

    @property
    def xyz(self) -> np.ndarray:
        """(REGION_SAMPLE, 3) surface points, object frame."""
        return self._drawn()[0]

    @property
    def labels(self) -> np.ndarray:
        """(REGION_SAMPLE, 18) bool affordance labels of :attr:`xyz`."""
        return self._drawn()[1]


class SceneCache:
    """Compiled scenes by key, at most ``max_size`` (the least recently used dropped)."""

    def __init__(self, max_size: int, scene_config: SceneConfig) -> None:
        self.max_size = max_size
        self.scene_config = scene_config
        self._entries: OrderedDict[Hashable, SceneEntry] = OrderedDict()

    def get(self, key: Hashable, make: Callable[[], LabeledObject]) -> SceneEntry:
        """The entry of ``key``, built from ``make()`` when it is not cached."""
        entry = self._entries.get(key)
        if entry is None:
            entry = self._entries[key] = SceneEntry.build(make(), self.scene_config)
            while len(self._entries) > self.max_size:
                self._entries.popitem(last=False)
        else:
            self._entries.move_to_end(key)
        return entry

    def __len__(self) -> int:
        return len(self._entries)


def place_and_observe(
    scene: Scene,
    rng: np.random.Generator,
    placement_range: float,
    sensor: PointCloudSensor,
    pose_joints: Callable[[Scene, np.random.Generator], None] | None = None,
) -> tuple[np.ndarray, float, PointCloud]:
    """Place the object at a random pose and observe it: (position (3,), yaw, cloud).

    The draws, in order: the origin's xy in ``[-r, r]^2``, the yaw in ``[0, 2 pi)``,
    ``pose_joints``' (an articulated episode's joint values, set after placing),
    then the sensor's (viewpoints, resampling).
    """
    r = placement_range
    xy = rng.uniform(-r, r, size=2)
    yaw = float(rng.uniform(0.0, 2.0 * np.pi))
    position = np.array([xy[0], xy[1], 0.0])
    scene.place_object(position, yaw)
    if pose_joints is not None:
        pose_joints(scene, rng)
    return position, yaw, sensor.observe(scene, rng)


def region_points(cloud: PointCloud, affordance: str) -> int:
    """How many of the observed points lie on the region of ``affordance``."""
    return int(cloud.labels[:, vocab.AFFORDANCE_INDEX[affordance]].sum())


@dataclass
class Episode:
    """One drawn, placed and observed episode (and what an env keeps of its action)."""

    category: str
    affordance: str
    object_index: int
    object_seed: int
    question: str
    entry: SceneEntry
    cloud: PointCloud
    workspace: Workspace
    obs: dict[str, Any]
    placed_pose: tuple[np.ndarray, np.ndarray]  # the object's (position (3,), rotation (3, 3))
    region_geoms: np.ndarray  # visual geom ids of the region's parts
    region_parts: tuple[str, ...]  # names of the parts carrying the affordance
    view_centre: np.ndarray
    view_radius: float
    object_position: np.ndarray  # (3,) the object's origin, world frame
    object_yaw: float  # rad
    object_id: str = ""  # the object's id (objects=), or "{category}/{seed}" (procedural)
    redraws: int = 0  # draws replaced because the asked region showed too few points
    done: bool = False
    overlay: dict[str, Any] = field(default_factory=dict)  # what render() draws of the action
    _region_world: np.ndarray | None = field(default=None, repr=False)

    @property
    def region_world(self) -> np.ndarray:
        """(R, 3) the region's surface sample at the placed pose (drawn when first read)."""
        if self._region_world is None:
            aff = vocab.AFFORDANCE_INDEX[self.affordance]
            p, r = self.placed_pose
            self._region_world = self.entry.xyz[self.entry.labels[:, aff]] @ r.T + p
        return self._region_world

    def info(self) -> dict[str, Any]:
        """The episode's names, reported in every ``info``."""
        return {
            "category": self.category,
            "affordance": self.affordance,
            "question": self.question,
            "object_index": self.object_index,
            "object_seed": self.object_seed,
            "object_id": self.object_id,
            "redraws": self.redraws,
        }

    def reset_info(self) -> dict[str, Any]:
        """The reset ``info`` beyond :meth:`info`: ground truth, sensor and pose (copies)."""
        cloud, scene = self.cloud, self.entry.scene
        aff = vocab.AFFORDANCE_INDEX[self.affordance]
        return {
            "gt_mask": cloud.labels[:, aff].copy(),
            "part_ids": cloud.part_ids.copy(),
            "part_names": scene.obj.part_names,
            "region_parts": self.region_parts,
            "camera_positions": np.asarray(cloud.camera_positions, dtype=np.float64).copy(),
            "workspace_centre": self.workspace.centre.copy(),
            "workspace_half_extent": self.workspace.half_extent.copy(),
            "object_position": self.object_position.copy(),
            "object_yaw": self.object_yaw,
        }


class EpisodeSampler:
    """Draws, places and observes episodes (see the module docstring).

    Args:
        config: the env's configuration (pairs, splits, sensor, placement, observation).
        objects: the ``objects=`` pool, or None for the procedural objects.
        cache: where scenes are kept between episodes.
        sensor: the point-cloud sensor (also posing the camera of ``rgb``/``depth``).
        pose_joints: sets an articulated episode's joint values once the
            object is placed, ``pose_joints(scene, affordance, rng)``; None
            leaves them as placed.
        accept: ``accept(obj, affordance)`` False redraws the episode (an
            Open-v0 door with no handle to pull); its docstring says why in
            the error when no redraw is accepted.
    """

    def __init__(
        self,
        config: EnvConfig,
        objects: ObjectPool | None,
        cache: SceneCache,
        sensor: PointCloudSensor,
        pose_joints: Callable[[Scene, str, np.random.Generator], None] | None = None,
        accept: Callable[[LabeledObject, str], bool] | None = None,
    ) -> None:
        self.config = config
        self.pose_joints = pose_joints
        self.accept = accept
        self.pool = objects
        self.cache = cache
        self.sensor = sensor
        if objects is not None:
            self.categories = objects.categories
            self.affordances: dict[str, tuple[str, ...]] = {}
        else:
            pairs = config.pairs()
            self.categories = tuple(dict.fromkeys(c for c, _ in pairs))
            self.affordances = {c: tuple(a for cc, a in pairs if cc == c) for c in self.categories}
        self.instruction_space = InstructionText(MAX_INSTRUCTION, charset=string.printable)
        self._camera = RendererSlot()  # the rgb/depth renderer (fork-safe, pickles empty)

    # ------------------------------------------------------------------ draws

    def entry(self, category: str, seed: int, item: PoolObject | None = None) -> SceneEntry:
        """The cached scene of procedural ``(category, seed)``, or of ``item`` (by its id)."""
        if item is None:
            return self.cache.get((category, seed), lambda: make_object(category, seed))
        return self.cache.get(("object", item.object_id), lambda: item.obj)

    def draw(self, rng: np.random.Generator, options: Mapping[str, Any]):
        """(category, affordance, object index, seed, question, pool item): drawn, then overridden by options."""
        if not isinstance(options, Mapping):
            raise TypeError(
                f"reset options must be a dict with keys among {', '.join(RESET_OPTIONS)}, got {options!r}"
            )
        unknown = sorted(set(options) - set(RESET_OPTIONS), key=repr)
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; valid: {', '.join(RESET_OPTIONS)}")
        if self.pool is not None:
            return self._draw_pool(rng, options)
        # Always the same draws in the same order, whatever the options, so an
        # override changes only what it names.
        u_cat, u_aff = rng.random(2)
        k = int(rng.integers(self.config.objects_per_split))
        category = self.categories[int(u_cat * len(self.categories))]
        if "category" in options:
            category = _option_name("category", options["category"], self.categories)
        affs = self.affordances[category]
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

    def _draw_pool(self, rng: np.random.Generator, options: Mapping[str, Any]):
        """As :meth:`draw`, over ``objects=``: category, then object k, then affordance."""
        assert self.pool is not None
        u_cat, u_aff = rng.random(2)
        category = self.categories[int(u_cat * len(self.categories))]
        if "category" in options:
            category = _option_name("category", options["category"], self.categories)
        objs = self.pool.by_category[category]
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
            if not self.instruction_space.contains(question):
                raise ValueError(f"reset option 'question' must be {accepted}, got {question!r}")
        return question

    # ---------------------------------------------------------------- episode

    def sample(self, rng: np.random.Generator, options: Mapping[str, Any]) -> Episode:
        """Draw, place and observe one episode (redrawn while its region shows too little)."""
        cfg = self.config
        redraws = 0
        while True:
            category, affordance, k, obj_seed, question, item = self.draw(rng, options)
            entry = self.entry(category, obj_seed, item)
            scene = entry.scene
            if self.accept is not None and not self.accept(scene.obj, affordance):
                if redraws == MAX_REDRAWS:
                    raise ValueError(
                        f"{category} object {k} (seed {obj_seed}) and the {MAX_REDRAWS} redraws after it "
                        f"cannot be asked {affordance!r} on this env: {self.accept.__doc__ or 'refused'}"
                    )
                redraws += 1
                continue
            pose = None
            if self.pose_joints is not None:
                pose = lambda sc, g, a=affordance: self.pose_joints(sc, a, g)  # noqa: E731
            position, yaw, cloud = place_and_observe(scene, rng, cfg.placement_range, self.sensor, pose)
            shown = region_points(cloud, affordance)
            if shown >= cfg.min_region_points or redraws == MAX_REDRAWS:
                break
            redraws += 1  # the next draw continues the same generator: still the seed's
        obs: dict[str, Any] = {
            "points": np.clip(cloud.points, -POINT_BOUND, POINT_BOUND).astype(np.float32),
            "instruction": question,
        }
        if cfg.observe_rgb or cfg.observe_depth:
            rgb, depth = self.camera_images(scene)
            if cfg.observe_rgb:
                obs["rgb"] = rgb
            if cfg.observe_depth:
                if cfg.depth_noise > 0:
                    depth = depth + rng.normal(0.0, cfg.depth_noise, depth.shape)
                obs["depth"] = np.clip(depth, 0.0, MAX_DEPTH).astype(np.float32)
        if cfg.observe_normals:
            obs["normals"] = np.clip(cloud.normals, -1.0, 1.0).astype(np.float32)
        region_parts = [i for i, p in enumerate(scene.obj.parts) if affordance in p.affordances]
        corners = scene.to_world(_corners(scene.obj.bounds))
        centre = corners.mean(axis=0)
        return Episode(
            category=category,
            affordance=affordance,
            object_index=k,
            object_seed=obj_seed,
            question=question,
            entry=entry,
            cloud=cloud,
            workspace=Workspace.from_points(obs["points"]),
            obs=obs,
            placed_pose=tuple(np.array(a, dtype=np.float64) for a in scene.object_pose()),
            region_geoms=np.flatnonzero(scene.visual_geom & np.isin(scene.geom_part, region_parts)),
            region_parts=tuple(scene.obj.parts[i].name for i in region_parts),
            view_centre=centre,
            view_radius=float(np.linalg.norm(corners - centre, axis=1).max()),
            object_position=position,
            object_yaw=yaw,
            object_id=f"{category}/{obj_seed}" if item is None else item.object_id,
            redraws=redraws,
        )

    def camera_images(self, scene: Scene) -> tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) and depth (H, W) from the first sensor camera (posed by observe)."""
        cfg = self.config
        r = self._camera.get(scene.model, cfg.camera_height, cfg.camera_width)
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

    def close(self) -> None:
        """Free the renderers (the camera's and the sensor's)."""
        self._camera.close()
        self.sensor.close()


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
