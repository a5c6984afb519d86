"""The objects an env draws from when ``objects=`` is given: a library, paths, or instances.

``objects`` is a library folder (written by ``affsim import``), a list of
library or object folders, or (from Python only: not JSON) LabeledObject
instances.  Each object has an id: its folder name, or for an instance
``params["object_id"]`` if set, else ``"{category}-{i}"`` by position.

Splits are by object and deterministic from the ids: an object is in
``train`` when the first byte of ``sha256(id)`` mod 10 is 0-7, ``val`` for 8
and ``test`` for 9, so adding objects never moves another one between
splits.  ``split="all"`` takes every object (a library of one kettle has
no test split to speak of).

The (category, affordance) pairs are each object's affordances that the
task asks for: every one it carries for touch; for grasp its grasp-type ones
(grasp, wrap_grasp, lift).  For the 23 AffordanceNet categories the task's
own table applies (:data:`affsim.envs.config.TASK_PAIRS`), since their
instructions exist only for those pairs.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from affsim import vocab
from affsim.envs.config import ARTICULATED_TASKS, GRASP_PAIRS, TASK_PAIRS, EnvConfig
from affsim.library import LIBRARY_FILE, OBJECT_FILE, read_library, read_object
from affsim.objects import LabeledObject

# The affordances Grasp-v0 may ask of an object outside its pair table.
GRASP_AFFORDANCES = tuple(a for a in vocab.AFFORDANCES if any(a in v for v in GRASP_PAIRS.values()))
TRAIN_BUCKETS = 8  # of 10: train; then one each for val and test


def object_split(object_id: str) -> str:
    """The split of an object: from the first byte of ``sha256(object_id)`` (module docs)."""
    bucket = hashlib.sha256(object_id.encode("utf-8")).digest()[0] % 10
    return "train" if bucket < TRAIN_BUCKETS else ("val" if bucket == TRAIN_BUCKETS else "test")


def _load_path(path: str) -> list[LabeledObject]:
    p = Path(path).expanduser()
    if (p / LIBRARY_FILE).is_file():
        return read_library(p)
    if (p / OBJECT_FILE).is_file():
        return [read_object(p)]
    raise FileNotFoundError(
        f"objects: {path} is neither an affsim object library ({LIBRARY_FILE}) nor an object "
        f"folder ({OBJECT_FILE}); make one with affsim import MESH --labels SIDECAR "
        f"--category NAME --out {path}"
    )


def load_objects(spec: Sequence[str | LabeledObject]) -> list[tuple[str, LabeledObject]]:
    """(id, object) of every object ``spec`` names, in order; ids must be unique."""
    out: list[tuple[str, LabeledObject]] = []
    for i, item in enumerate(spec):
        if isinstance(item, LabeledObject):
            oid = str(item.params.get("object_id", f"{item.category}-{i}"))
            out.append((oid, item))
        else:
            out += [(str(o.params["object_id"]), o) for o in _load_path(item)]
    ids = [oid for oid, _ in out]
    dup = sorted({oid for oid in ids if ids.count(oid) > 1})
    if dup:
        raise ValueError(
            f"objects: ids {dup} appear twice (two libraries with an object of the same name, "
            "or an instance given twice); object ids must be unique: rename one with "
            "affsim import --id, or set params['object_id'] on the instance"
        )
    return out


def task_affordances(task: str, obj: LabeledObject) -> tuple[str, ...]:
    """The affordances of ``obj`` a ``task`` episode may ask, vocab order."""
    table = TASK_PAIRS[task]
    if task in ARTICULATED_TASKS:
        # Only what lies on a moving part can be opened, pulled or pushed.
        moving = {p for j in obj.joints for p in j.parts}
        on_links = {a for p in obj.parts if p.name in moving for a in p.affordances}
        allowed = set(table.get(vocab.canonical_category(obj.category), ())) if vocab.is_known_category(obj.category) else {"open", "pull", "push"}
        return tuple(a for a in obj.affordances if a in allowed & on_links)
    if vocab.is_known_category(obj.category):
        allowed = set(table.get(vocab.canonical_category(obj.category), ()))
    else:
        allowed = set(vocab.AFFORDANCES if task == "touch" else GRASP_AFFORDANCES)
    return tuple(a for a in obj.affordances if a in allowed)


@dataclass(frozen=True, eq=False)
class PoolObject:
    """One drawable object: its id, the object and the affordances episodes may ask."""

    object_id: str
    obj: LabeledObject
    affordances: tuple[str, ...]


class ObjectPool:
    """The objects of ``config.objects`` in the split, grouped by category.

    Attributes:
        categories: categories with at least one object, in first-seen order.
        by_category: category -> its objects, in load order.
    """

    def __init__(self, config: EnvConfig) -> None:
        task = config.task
        loaded = load_objects(config.objects)
        wanted = set(config.categories)
        chosen: dict[str, list[PoolObject]] = {}
        skipped = []
        for oid, obj in loaded:
            if config.split != "all" and object_split(oid) != config.split:
                continue
            if wanted and obj.category not in wanted:
                continue
            affs = task_affordances(task, obj)
            if config.affordances:
                affs = tuple(a for a in affs if a in config.affordances)
            if not affs:
                skipped.append(f"{oid} ({obj.category}: {', '.join(obj.affordances) or 'none'})")
                continue
            chosen.setdefault(obj.category, []).append(PoolObject(oid, obj, affs))
        if not chosen:
            splits = ", ".join(f"{oid}: {object_split(oid)}" for oid, _ in loaded)
            raise ValueError(
                f"objects: none of the {len(loaded)} objects can be drawn with split="
                f"{config.split!r}, categories {list(config.categories) or 'any'} and affordances "
                f"{list(config.affordances) or 'any'} for the {task} task (splits by object id: "
                f"{splits}; without a {task} affordance: {', '.join(skipped) or 'none'}); use "
                "split='all' to take every object, or objects whose labels carry the task's "
                "affordances"
            )
        self.by_category = {c: tuple(v) for c, v in chosen.items()}
        self.categories = tuple(self.by_category)
