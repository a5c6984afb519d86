"""Import a PartNet shape folder, labelled through its part names.

A PartNet shape folder holds ``objs/<name>.obj`` (the leaf part meshes) and
``result.json``: a list of root nodes, each ``{"name": "chair", "objs":
[...], "children": [...]}`` where ``objs`` lists obj basenames (without
``.obj``) and ``children`` the sub-parts.  An obj belongs to the deepest node
that lists it.

PartNet annotates part names, not affordances.  :data:`PARTNET_AFFORDANCES`
maps part names to affordances per category; an obj takes the entry of the
deepest node on its path from the root that the table names (so ``leg`` under
``chair_base`` may differ from ``chair_base`` itself), and a key
``"parent/name"`` beats a bare ``"name"``.  Objs whose whole path is unmapped
get no affordance, and their leaf names are reported (a warning, and
``params["partnet_unmapped"]``).  Objs are grouped into one part per mapped
node name (all four legs are one part ``leg``), unmapped ones by leaf name.

The table is a hand-written approximation of 3D AffordanceNet, whose labels
were painted on PartNet shapes by people and do not follow part boundaries
exactly (a mug's pour region is its rim, which PartNet does not separate).

PartNet meshes are y-up and normalised (no unit), so the defaults are
``up="y"`` and ``units="fit"`` (largest extent = the category's typical size).
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from affsim import vocab
from affsim.importers.build import ImportPhysics, build_object, check_args
from affsim.importers.coacd_cache import DEFAULT_COACD, CoacdConfig
from affsim.importers.partnet_table import PARTNET_AFFORDANCES, PartTable
from affsim.importers.repair import load_mesh_arrays
from affsim.importers.sidecar import FaceLabels
from affsim.objects.labeled import LabeledObject


@dataclass(frozen=True)
class PartnetParts:
    """How a PartNet tree's objs group into labelled parts.

    Attributes:
        groups: part name -> obj basenames, in first-seen tree order.
        affordances: part name -> canonical affordances (empty if unmapped).
        unmapped: leaf paths ("chair/chair_base/foot") no table entry covers.
    """

    groups: Mapping[str, tuple[str, ...]]
    affordances: Mapping[str, frozenset[str]]
    unmapped: tuple[str, ...]


def _norm(name: object) -> str:
    return str(name).strip().lower().replace(" ", "_")


def _walk(
    nodes: Sequence[Mapping], path: tuple[str, ...], owner: dict[str, tuple[str, ...]]
) -> None:
    for node in nodes:
        here = (*path, _norm(node.get("name", node.get("text", "?"))))
        for obj in node.get("objs", []):
            # Parents list their descendants' objs too; the deepest node wins.
            if obj not in owner or len(here) > len(owner[obj]):
                owner[obj] = here
        _walk(node.get("children", []), here, owner)


def partnet_parts(
    tree: Sequence[Mapping], category: str, table: PartTable | None = None
) -> PartnetParts:
    """Group the objs of a parsed ``result.json`` into labelled parts.

    Args:
        tree: the parsed JSON list of root nodes.
        category: the shape's category.
        table: name -> affordances; default ``PARTNET_AFFORDANCES[category]``.
    """
    if table is None:
        if not vocab.is_known_category(category):
            raise ValueError(
                f"PartNet parts of the new category {vocab.object_category(category)!r} have no "
                "built-in affordance table (only the 23 categories do): pass table= "
                '(PartNet part name -> affordances, e.g. {"handle": ["grasp"]})'
            )
        table = PARTNET_AFFORDANCES[vocab.canonical_category(category)]
    table = {_norm(k): v for k, v in table.items()}
    owner: dict[str, tuple[str, ...]] = {}
    _walk(tree, (), owner)
    keyed: dict[tuple[str, frozenset[str]], list[str]] = {}
    unmapped: list[str] = []
    for obj, path in owner.items():
        hit = None
        for depth in range(len(path) - 1, -1, -1):
            keys = ([f"{path[depth - 1]}/{path[depth]}"] if depth else []) + [path[depth]]
            hit = next(((path[depth], table[k]) for k in keys if k in table), None)
            if hit:
                break
        name, aff = hit if hit else (path[-1], ())
        if not hit and "/".join(path) not in unmapped:
            unmapped.append("/".join(path))
        canon = frozenset(vocab.canonical_affordance(a, allow_synonyms=False) for a in aff)
        keyed.setdefault((name, canon), []).append(obj)
    groups: dict[str, tuple[str, ...]] = {}
    affs: dict[str, frozenset[str]] = {}
    for (name, canon), objs in keyed.items():
        # One name, two mappings (a "parent/name" key): number the later ones.
        unique, k = name, 2
        while unique in groups:
            unique, k = f"{name}_{k}", k + 1
        groups[unique] = tuple(objs)
        affs[unique] = canon
    return PartnetParts(groups, affs, tuple(unmapped))


def load_partnet_folder(
    folder: str | Path,
    category: str,
    *,
    table: PartTable | None = None,
    tree_file: str = "result.json",
    units: str = "fit",
    scale: float = 1.0,
    up: str = "y",
    coacd: CoacdConfig = DEFAULT_COACD,
    cache_dir: str | Path | None = None,
    collision: str = "coacd",
    material: str | None = None,
    physics: ImportPhysics | None = None,
) -> LabeledObject:
    """Load a PartNet shape folder as a LabeledObject.

    Args:
        folder: holds ``objs/*.obj`` and ``tree_file``.
        category: the shape's category (one of the 23, or a new name with ``table``).
        table: part name -> affordances, overriding PARTNET_AFFORDANCES.
        tree_file: the part tree file (``result_after_merging.json`` works too).
        units, scale, up, coacd, cache_dir, collision, material: as for
            :func:`affsim.importers.mesh.load_labeled_mesh`.
        physics: mass, density, friction, hollowness (:class:`affsim.importers.build.ImportPhysics`).

    Returns:
        One part per group of :func:`partnet_parts`;
        ``params["partnet_unmapped"]`` lists unmapped leaf paths, ";"-joined.

    Raises:
        FileNotFoundError: no tree file, or an obj it names is missing.
        ValueError: a tree that lists no objs.
    """
    check_args(category, units, up, scale, collision)
    folder = Path(folder)
    tree_path = folder / tree_file
    if not tree_path.is_file():
        raise FileNotFoundError(
            f"{tree_path} does not exist; a PartNet shape folder holds {tree_file} and objs/"
        )
    tree = json.loads(tree_path.read_text(encoding="utf-8"))
    tree = [tree] if isinstance(tree, Mapping) else tree
    parts = partnet_parts(tree, category, table)
    if not parts.groups:
        raise ValueError(f'{tree_path} lists no objs; expected nodes with "objs": [basenames]')
    verts, faces, face_part, offset = [], [], [], 0
    for i, objs in enumerate(parts.groups.values()):
        for obj in objs:
            obj_path = folder / "objs" / f"{obj}.obj"
            if not obj_path.is_file():
                raise FileNotFoundError(
                    f"{tree_path} names obj {obj!r} but {obj_path} does not exist"
                )
            v, f = load_mesh_arrays(obj_path)
            verts.append(v)
            faces.append(f + offset)
            face_part.append(np.full(len(f), i, dtype=np.int64))
            offset += len(v)
    names = tuple(parts.groups)
    labels = FaceLabels(
        np.concatenate(face_part),
        names,
        tuple(parts.affordances[n] for n in names),
        (None,) * len(names),
    )
    if parts.unmapped:
        warnings.warn(
            f"{folder}: PartNet parts with no affordance mapping for {vocab.object_category(category)}: "
            f"{', '.join(parts.unmapped)}; pass table= to map them",
            stacklevel=2,
        )
    return build_object(
        np.concatenate(verts),
        np.concatenate(faces),
        labels,
        category=category,
        units=units,
        scale=scale,
        up=up,
        coacd=coacd,
        cache_dir=cache_dir,
        collision=collision,
        material=material,
        params={"source": str(folder), "partnet_unmapped": ";".join(parts.unmapped)},
        physics=physics,
    )
