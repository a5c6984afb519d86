"""Configuration of the affsim environments: the task pairs, object splits and kwargs.

Every keyword argument of ``gym.make("affsim/...")`` is a field of
:class:`EnvConfig`, and every field is JSON-serialisable (strings, numbers,
booleans and lists of them), so an ``EnvSpec`` round-trips through
``to_json``/``from_json``.

Object splits: with ``objects`` (a library, paths or instances), by object id
(:mod:`affsim.envs.objects`).  Otherwise the procedural object of an episode is
``make_object(category, seed)`` with ``seed = SPLIT_OFFSETS[split] + k`` and
``k`` drawn uniformly from ``range(objects_per_split)``.  The offsets are a
million apart, so train, val and test never share an object.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, fields, replace
from types import MappingProxyType
from typing import Any

from affsim import vocab
from affsim.checks import check_bool, check_float, check_int
from affsim.instructions import INSTRUCTION_SPLITS, STYLES
from affsim.objects.labeled import LabeledObject
from affsim.sim.scene_model import MAX_CAMERAS, MAX_IMAGE_HEIGHT, MAX_IMAGE_WIDTH, SceneConfig
from affsim.sim.sensors import MAX_DEPTH_NOISE, MAX_POINTS, SAMPLERS, CameraConfig
from affsim.vocab import SPLITS

TASKS = ("touch", "grasp", "open", "push")
SPLIT_OFFSETS = MappingProxyType({"train": 0, "val": 1_000_000, "test": 2_000_000})
MAX_OBJECTS_PER_SPLIT = 1_000_000  # keeps the seed ranges of the splits disjoint
TABLE_HALF_EXTENT = SceneConfig().table_size / 2  # m: the envs' table is [-h, h]^2
# m: how far the largest procedural objects reach from their origin in x or y (a
# Bed, 1.1 m; a Table 0.84 m, the others under 0.6 m).
OBJECT_REACH = 1.1
# m: the object's origin is drawn in [-r, r]^2; past this the largest objects hang
# off the table (at 5 m every object falls off it, while info still says z = 0).
MAX_PLACEMENT_RANGE = round(TABLE_HALF_EXTENT - OBJECT_REACH, 6)
MAX_TOUCH_DISTANCE = 0.5  # m: the most touch_standoff and touch_reach may each be

# Touch: every (category, affordance) pair 3D AffordanceNet annotates.
TOUCH_PAIRS: MappingProxyType[str, tuple[str, ...]] = vocab.CATEGORY_AFFORDANCES
# Grasp: the liftable categories and their grasp-type affordances (the table the
# oracle validation benchmark, benchmarks/oracle.py, runs too).
GRASP_PAIRS: MappingProxyType[str, tuple[str, ...]] = MappingProxyType(
    {
        "Mug": ("grasp", "wrap_grasp"),
        "Bottle": ("grasp", "wrap_grasp"),
        "Knife": ("grasp",),
        "Scissors": ("grasp",),
        "Bowl": ("wrap_grasp",),
        "Vase": ("wrap_grasp",),
        "Bag": ("grasp", "lift"),
        "Hat": ("grasp",),
        "Earphone": ("grasp",),
    }
)
# Open and pull: the categories whose asked region lies on a moving part
# (affsim.objects.joints), pulled open by it (affsim/Open-v0).
OPEN_PAIRS: MappingProxyType[str, tuple[str, ...]] = MappingProxyType(
    {
        "Dishwasher": ("open",),
        "Door": ("open", "pull"),
        "Microwave": ("open",),
        "Refrigerator": ("open",),
        "StorageFurniture": ("open",),
    }
)
# Push: the parts 3D AffordanceNet labels pushable (a door's leaf), pushed on (affsim/Push-v0).
PUSH_PAIRS: MappingProxyType[str, tuple[str, ...]] = MappingProxyType({"Door": ("push",)})
TASK_PAIRS = MappingProxyType(
    {"touch": TOUCH_PAIRS, "grasp": GRASP_PAIRS, "open": OPEN_PAIRS, "push": PUSH_PAIRS}
)
# The tasks that move a part of an articulated object (their scenes simulate the joints).
ARTICULATED_TASKS = ("open", "push")


def _names(value: Any, field: str) -> tuple[str, ...]:
    if isinstance(value, str):
        value = (value,)
    try:
        out = tuple(value)
    except TypeError:
        raise TypeError(f"{field} must be a list of names, got {value!r}") from None
    if not all(isinstance(v, str) for v in out):
        raise TypeError(f"{field} must be a list of names, got {value!r}")
    return out


def _objects(value: Any) -> tuple:
    """``objects`` as a tuple of path strings and LabeledObject instances."""
    if isinstance(value, (str, os.PathLike, LabeledObject)):
        value = (value,)
    accepted = "a library folder, a list of library or object folders, or LabeledObject instances"
    if not isinstance(value, (list, tuple)):
        raise TypeError(f"objects must be {accepted}, got {value!r}")
    out = []
    for item in value:
        if isinstance(item, os.PathLike):
            item = os.fspath(item)
        if not (isinstance(item, LabeledObject) or (isinstance(item, str) and item)):
            raise TypeError(f"objects must be {accepted}; got the item {item!r}")
        out.append(item)
    return tuple(out)


# Redraws of one reset at most (min_region_points): a region no view can show
# (asked on an object whose every draw hides it) ends the loop with the last draw.
MAX_REDRAWS = 20


@dataclass(frozen=True)
class EnvConfig:
    """Keyword arguments of affsim/Touch-v0 and affsim/Grasp-v0 (all JSON-serialisable)."""

    task: str = "grasp"  # "touch", "grasp", "open" or "push"; set by the env class, not by users
    # Objects to draw instead of the procedural ones: a library folder (affsim import),
    # a list of library or object folders, or (Python only, not JSON) LabeledObject
    # instances; () = the procedural objects.  See affsim.envs.objects.
    objects: Any = ()
    categories: tuple[str, ...] = ()  # categories to sample; () = every one the task has
    affordances: tuple[str, ...] = ()  # affordances to sample; () = every one the task has
    # object split: "train", "val" or "test" (disjoint object seeds, or object ids);
    # with ``objects`` also "all" (every object)
    split: str = "train"
    objects_per_split: int = 1000  # objects per category in the split: seeds offset + 0..n-1
    instruction_split: str = "train"  # "train", "closed", "paraphrase" or "open"
    style: str = "both"  # instruction style: "template", "reasoning" or "both"
    # Points per observation (fixed N).  The oracle is validated at 4096
    # (benchmarks/oracle.py): at 2048 a bag's straps are too sparse to plan on.
    n_points: int = 4096
    n_cameras: int = 3  # sensor views fused per observation
    camera_width: int = 320  # sensor image size, pixels (also the rgb/depth observation)
    camera_height: int = 240
    elevation: tuple[float, float] = (25.0, 70.0)  # sensor elevation range, degrees
    depth_noise: float = 0.0  # std of Gaussian depth noise, m
    dropout: float = 0.0  # fraction of object pixels dropped at random
    sampler: str = "voxel"  # point resampling: "voxel", "fps" or "random"
    # m: the object's origin is drawn in [-r, r]^2 on the table (0..MAX_PLACEMENT_RANGE)
    placement_range: float = 0.05
    observe_rgb: bool = False  # add "rgb" (H, W, 3) uint8 from the first sensor camera
    observe_depth: bool = False  # add "depth" (H, W) float32 metres from the first sensor camera
    observe_normals: bool = (
        False  # add "normals" (N, 3) float32 (facing the camera that saw each point)
    )
    touch_standoff: float = 0.1  # m: a touch starts this far back from its aimed point
    touch_reach: float = 0.1  # m: ... and sweeps this far past it at most
    max_cached_scenes: int = 8  # compiled scenes kept (least recently used dropped)
    # Redraw an episode (from the same generator, so still determined by the seed)
    # while its asked region shows fewer points than this in the observation, as the
    # oracle benchmark does; at most MAX_REDRAWS times.  0 keeps every draw, hidden
    # regions included (the raw distribution, and the -v0 ids' default).
    min_region_points: int = 0
    render_width: int = 640  # render("rgb_array") size, pixels
    render_height: int = 480

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {self.task!r}")
        pairs = TASK_PAIRS[self.task]
        set_("objects", _objects(self.objects))
        if self.objects:
            # Any category an object may have; the object pool checks what is there.
            cats = tuple(vocab.object_category(c) for c in _names(self.categories, "categories"))
        else:
            cats = tuple(vocab.canonical_category(c) for c in _names(self.categories, "categories"))
            bad = [c for c in cats if c not in pairs]
            if bad:
                raise ValueError(
                    f"categories {bad} have no {self.task} task; valid: {', '.join(pairs)}"
                )
        set_("categories", tuple(dict.fromkeys(cats)))
        affs = tuple(
            vocab.canonical_affordance(a, allow_synonyms=False)
            for a in _names(self.affordances, "affordances")
        )
        set_("affordances", tuple(dict.fromkeys(affs)))
        if not self.objects and not self.pairs():
            raise ValueError(
                f"no {self.task} pair has categories {list(self.categories) or 'any'} and affordances {list(self.affordances)}"
            )
        splits = (*SPLITS, "all") if self.objects else SPLITS
        if self.split not in splits:
            extra = "" if self.objects else " ('all' needs objects=)"
            raise ValueError(f"split must be one of {splits}{extra}, got {self.split!r}")
        set_(
            "objects_per_split",
            check_int("objects_per_split", self.objects_per_split, 1, MAX_OBJECTS_PER_SPLIT),
        )
        if self.instruction_split not in INSTRUCTION_SPLITS:
            raise ValueError(
                f"instruction_split must be one of {INSTRUCTION_SPLITS}, got {self.instruction_split!r}"
            )
        if self.style not in STYLES:
            raise ValueError(f"style must be one of {STYLES}, got {self.style!r}")
        if self.instruction_split == "paraphrase" and self.style == "template":
            raise ValueError(
                "instruction_split 'paraphrase' has reasoning questions only; use style 'reasoning' or 'both'"
            )
        set_("n_points", check_int("n_points", self.n_points, 1, MAX_POINTS))
        set_("n_cameras", check_int("n_cameras", self.n_cameras, 1, MAX_CAMERAS))
        # The scene's offscreen framebuffer is MAX_IMAGE_WIDTH x MAX_IMAGE_HEIGHT pixels.
        for name, high in (
            ("camera_width", MAX_IMAGE_WIDTH),
            ("camera_height", MAX_IMAGE_HEIGHT),
            ("render_width", MAX_IMAGE_WIDTH),
            ("render_height", MAX_IMAGE_HEIGHT),
        ):
            set_(name, check_int(name, getattr(self, name), 16, high))
        if self.sampler not in SAMPLERS:
            raise ValueError(f"sampler must be one of {SAMPLERS}, got {self.sampler!r}")
        elevation = self.elevation
        if (
            isinstance(elevation, (str, bytes))
            or not hasattr(elevation, "__len__")
            or len(elevation) != 2
        ):
            raise ValueError(f"elevation must be [low, high] degrees, got {elevation!r}")
        set_(
            "elevation",
            tuple(check_float("elevation", e, -10.0, 90.0, unit="degrees") for e in elevation),
        )
        set_(
            "depth_noise",
            check_float("depth_noise", self.depth_noise, 0.0, MAX_DEPTH_NOISE, unit="m"),
        )
        set_("dropout", check_float("dropout", self.dropout, 0.0, 1.0, high_open=True))
        for name in ("observe_rgb", "observe_depth", "observe_normals"):
            set_(name, check_bool(name, getattr(self, name)))
        set_(
            "placement_range",
            check_float(
                "placement_range",
                self.placement_range,
                0.0,
                MAX_PLACEMENT_RANGE,
                unit="m",
                why=f"the table's half-extent is {TABLE_HALF_EXTENT} m and the largest objects "
                f"reach {OBJECT_REACH} m from their origin",
            ),
        )
        # The probe sweeps standoff + reach in 2 mm steps (about 0.6 s per metre): the
        # bound keeps a step under a second and is still far more than any object needs.
        for name in ("touch_standoff", "touch_reach"):
            set_(
                name,
                check_float(
                    name, getattr(self, name), 0.0, MAX_TOUCH_DISTANCE, low_open=True, unit="m"
                ),
            )
        set_("max_cached_scenes", check_int("max_cached_scenes", self.max_cached_scenes, 1))
        set_(
            "min_region_points",
            check_int("min_region_points", self.min_region_points, 0, self.n_points),
        )
        # The sensor validates its own fields (resolution, noise, dropout, elevation).
        self.camera_config()

    def pairs(self) -> tuple[tuple[str, str], ...]:
        """The procedural (category, affordance) pairs episodes are drawn from, in a fixed order.

        With ``objects`` the pairs come from the objects (:class:`affsim.envs.objects.ObjectPool`).
        """
        table = TASK_PAIRS[self.task]
        cats = self.categories or tuple(table)
        return tuple(
            (c, a) for c in cats for a in table[c] if not self.affordances or a in self.affordances
        )

    def camera_config(self) -> CameraConfig:
        """The sensor's CameraConfig."""
        return CameraConfig(
            n_cameras=self.n_cameras,
            width=self.camera_width,
            height=self.camera_height,
            elevation=self.elevation,
            n_points=self.n_points,
            sampler=self.sampler,
            depth_noise=self.depth_noise,
            dropout=self.dropout,
        )

    def object_seed(self, k: int) -> int:
        """The procedural seed of object ``k`` of this split."""
        if not 0 <= k < self.objects_per_split:
            raise ValueError(f"object index must be in 0..{self.objects_per_split - 1}, got {k}")
        return SPLIT_OFFSETS[self.split] + int(k)

    def to_kwargs(self) -> dict[str, Any]:
        """The fields as JSON-ready kwargs (tuples as lists), without ``task``."""
        # asdict would turn LabeledObject instances into dicts: objects are copied as given.
        d = asdict(replace(self, objects=()))
        d.pop("task")
        d["objects"] = self.objects
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @classmethod
    def from_kwargs(cls, task: str, kwargs: dict[str, Any]) -> EnvConfig:
        """Build from env kwargs; an unknown name is a TypeError listing the valid ones."""
        valid = [f.name for f in fields(cls) if f.name != "task"]
        unknown = sorted(set(kwargs) - set(valid))
        if unknown:
            raise TypeError(f"unknown affsim env kwargs {unknown}; valid: {', '.join(valid)}")
        return cls(task=task, **kwargs)
