"""Read affordance label sidecars (JSON or npz) into one part per face.

The formats are specified in :mod:`affsim.importers.mesh`.  Everything here
returns :class:`FaceLabels`: the part each face of the mesh *as loaded*
belongs to, before any repair, so the caller can carry it through repair by
face index.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from affsim import vocab
from affsim.importers.physical import PhysicalSpec, parse

FORMAT = "affsim-labels-v1"
LEVELS = ("face", "vertex")
UNLABELED = "unlabeled"  # name of the part that collects faces no label covers
SOFT_THRESHOLD = 0.5  # a soft label >= this counts as inside the region


@dataclass(frozen=True, eq=False)
class FaceLabels:
    """Per-face part assignment.

    Attributes:
        face_part: (f,) int64 index into the part tuples below.
        names: part names, unique.
        affordances: canonical affordances of each part.
        materials: material of each part, or None for the caller's default.
        physical: what the sidecar says of each part's physics (mass,
            density, friction, hollow; :mod:`affsim.importers.physical`), or
            () when it says nothing of any part.
        object_physical: what it says at its top level (the whole object).
    """

    face_part: np.ndarray
    names: tuple[str, ...]
    affordances: tuple[frozenset[str], ...]
    materials: tuple[str | None, ...]
    physical: tuple[PhysicalSpec, ...] = ()
    object_physical: PhysicalSpec = field(default_factory=PhysicalSpec)

    def part_physical(self, i: int) -> PhysicalSpec:
        """What the sidecar says of part ``i`` (its material included)."""
        spec = self.physical[i] if self.physical else PhysicalSpec()
        return (
            spec
            if spec.material or not self.materials[i]
            else replace(spec, material=self.materials[i])
        )


def _count_error(path: Path, level: str, got: int, num_faces: int, num_vertices: int) -> ValueError:
    other = "vertex" if level == "face" else "face"
    return ValueError(
        f"{path}: the labels give {got} values at level {level!r} but the mesh has "
        f"{num_faces} faces and {num_vertices} vertices as loaded (polygons split into "
        f'triangles); label the mesh file you pass, set "level": "{other}" if the labels '
        f"are per {other}, or re-export the mesh without re-triangulating it"
    )


def vertex_to_face(vertex_part: np.ndarray, faces: np.ndarray, num_parts: int) -> np.ndarray:
    """Majority vote of each face's three corners: (v,) part ids -> (f,).

    A part held by two or three corners wins; three different parts resolve to
    the lowest part index, with unlabelled (-1) ranked last.
    """
    c = np.where(vertex_part < 0, num_parts, vertex_part)[faces]
    out = np.minimum(np.minimum(c[:, 0], c[:, 1]), c[:, 2])
    out = np.where(c[:, 1] == c[:, 2], c[:, 1], out)
    out = np.where((c[:, 0] == c[:, 1]) | (c[:, 0] == c[:, 2]), c[:, 0], out)
    return np.where(out == num_parts, -1, out)


def parts_from_label_matrix(face_labels: np.ndarray) -> FaceLabels:
    """One part per distinct affordance set in (f, 18) bool labels.

    Parts are named by their affordances joined with "+" in vocab order
    ("contain+wrap_grasp"); faces with no affordance form ``"unlabeled"``.
    Parts are ordered by their first face.
    """
    labels = np.asarray(face_labels, dtype=bool)
    _, first, inverse = np.unique(labels, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    names, affs = [], []
    for row in labels[first[order]]:
        aff = [a for a, on in zip(vocab.AFFORDANCES, row, strict=True) if on]
        names.append("+".join(aff) if aff else UNLABELED)
        affs.append(frozenset(aff))
    return FaceLabels(
        rank[inverse.reshape(-1)].astype(np.int64), tuple(names), tuple(affs), (None,) * len(names)
    )


def _with_unlabeled(
    part: np.ndarray,
    names: list[str],
    affs: list[frozenset[str]],
    mats: list[str | None],
    phys: list[PhysicalSpec] | None = None,
) -> FaceLabels:
    phys = list(phys or [])
    if (part < 0).any():
        name, k = UNLABELED, 1
        while name in names:
            name, k = f"{UNLABELED}_{k}", k + 1
        part = np.where(part < 0, len(names), part)
        names, affs, mats = [*names, name], [*affs, frozenset()], [*mats, None]
        phys = [*phys, PhysicalSpec()] if phys else phys
    return FaceLabels(part.astype(np.int64), tuple(names), tuple(affs), tuple(mats), tuple(phys))


def _affordances(spec: object, where: str) -> frozenset[str]:
    if isinstance(spec, str):
        spec = [s for s in spec.split("|") if s.strip()]
    if not isinstance(spec, Sequence):
        raise ValueError(f"{where}: affordances must be a list of names, got {spec!r}")
    try:
        return frozenset(vocab.canonical_affordance(a.strip(), allow_synonyms=False) for a in spec)
    except ValueError as err:
        raise ValueError(
            f"{where}: {err}; write one of those in the label file (or a 3D AffordanceNet key "
            "such as 'openable'; synonyms such as 'grab' are for questions, not labels)"
        ) from None


def _level(value: object, path: Path) -> str:
    level = str(value)
    if level not in LEVELS:
        raise ValueError(f"{path}: \"level\" must be 'face' or 'vertex', got {value!r}")
    return level


def _from_parts(doc: Mapping, path: Path, level: str, count: int) -> tuple:
    key = "faces" if level == "face" else "vertices"
    part = np.full(count, -1, dtype=np.int64)
    names, affs, mats, phys = [], [], [], []
    if not isinstance(doc["parts"], list):
        raise ValueError(
            f'{path}: "parts" must be a list of {{"name", "affordances", "{key}"}} objects'
        )
    for i, spec in enumerate(doc["parts"]):
        if not isinstance(spec, Mapping):
            raise ValueError(f"{path} part {i}: each part must be a JSON object, got {spec!r}")
        where = f"{path} part {i} ({spec.get('name', '?')!r})"
        name = spec.get("name")
        if not isinstance(name, str) or not name:
            raise ValueError(f'{where}: every part needs a non-empty "name"')
        if name in names:
            raise ValueError(
                f"{where}: part name {name!r} is used twice; part names must be unique"
            )
        if key not in spec:
            raise ValueError(f"{where}: level is {level!r}, so each part lists its {key!r}")
        idx = _indices(spec[key], f"{where}: {key!r}")
        if len(idx) and (idx.min() < 0 or idx.max() >= count):
            raise ValueError(
                f"{where}: {key} indices run {idx.min()}..{idx.max()} but the mesh has {count} {key} as loaded; "
                f"the sidecar was made for another mesh or triangulation: label the file you pass"
            )
        clash = idx[part[idx] >= 0]
        if len(clash):
            raise ValueError(
                f"{where}: {key[:-1]} {clash[0]} is already in part {names[part[clash[0]]]!r}; each {key[:-1]} belongs to one part"
            )
        part[idx] = i
        names.append(name)
        affs.append(_affordances(spec.get("affordances", []), where))
        phys.append(parse(spec, where))
        mats.append(phys[-1].material)
    return part, names, affs, mats, phys


def _indices(values: object, where: str) -> np.ndarray:
    """Whole-number indices (n,) int64; a float, bool or string is refused, not truncated."""
    try:
        arr = np.asarray(values)
    except ValueError:  # ragged nesting
        arr = None
    if arr is None or (arr.size and arr.dtype.kind not in "iu"):
        shown = repr(values) if len(repr(values)) < 80 else repr(values)[:77] + "..."
        raise ValueError(f"{where} must be a list of whole-number indices, got {shown}")
    return arr.astype(np.int64).reshape(-1)


def _from_labels(doc: Mapping, path: Path, count: int) -> np.ndarray:
    matrix = np.zeros((count, vocab.NUM_AFFORDANCES), dtype=np.float64)
    seen: dict[str, str] = {}
    for key, values in doc["labels"].items():
        aff = _affordances([key], f"{path} labels")
        (name,) = aff
        if name in seen:
            raise ValueError(
                f"{path}: labels {seen[name]!r} and {key!r} both mean {name!r}; keep one"
            )
        seen[name] = key
        try:
            arr = np.asarray(values, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(
                f"{path}: labels[{key!r}] must be a list of numbers in [0, 1], got {values!r:.80}"
            ) from None
        if len(arr) != count:
            raise ValueError(f"{path}: labels[{key!r}] has {len(arr)} values, expected {count}")
        if not np.all((arr >= 0) & (arr <= 1)):
            raise ValueError(f"{path}: labels[{key!r}] must be 0/1 or in [0, 1]")
        matrix[:, vocab.AFFORDANCE_INDEX[name]] = arr
    return matrix


def read_json(path: Path, faces: np.ndarray, num_vertices: int) -> FaceLabels:
    """Parse a JSON sidecar against the loaded mesh's (f, 3) ``faces``."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: the sidecar is not valid UTF-8 JSON ({err})") from None
    if not isinstance(doc, Mapping):
        raise ValueError(f"{path}: the sidecar must be a JSON object")
    if doc.get("format", FORMAT) != FORMAT:
        raise ValueError(f'{path}: unknown "format" {doc["format"]!r}; expected {FORMAT!r}')
    level = _level(doc.get("level", "face"), path)
    if ("parts" in doc) == ("labels" in doc):
        raise ValueError(f'{path}: give exactly one of "parts" or "labels"')
    count = len(faces) if level == "face" else num_vertices
    if "count" in doc and doc["count"] != count:
        raise _count_error(path, level, doc["count"], len(faces), num_vertices)
    top = parse(doc, str(path))
    if "parts" in doc:
        part, names, affs, mats, phys = _from_parts(doc, path, level, count)
        if level == "vertex":
            part = vertex_to_face(part, faces, len(names))
        return replace(_with_unlabeled(part, names, affs, mats, phys), object_physical=top)
    if not isinstance(doc["labels"], Mapping) or not doc["labels"]:
        raise ValueError(f'{path}: "labels" must map affordance names to value lists')
    first = next(iter(doc["labels"].values()))
    if isinstance(first, Sequence) and len(first) != count:
        raise _count_error(path, level, len(first), len(faces), num_vertices)
    matrix = _from_labels(doc, path, count)
    if level == "vertex":
        matrix = matrix[faces].mean(axis=1)  # mean of 0/1 corners >= 0.5: two of three
    return replace(parts_from_label_matrix(matrix >= SOFT_THRESHOLD), object_physical=top)


def _strings(data: Mapping, key: str, path: Path) -> list[str]:
    arr = data[key]
    if arr.dtype.kind not in "US":
        raise ValueError(f"{path}: {key!r} must be a string array (np.array(names, dtype=str))")
    return [str(s) for s in arr.reshape(-1)]


def read_npz(path: Path, faces: np.ndarray, num_vertices: int) -> FaceLabels:
    """Parse an npz sidecar against the loaded mesh's (f, 3) ``faces``."""
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except ValueError as err:
        raise ValueError(
            f"{path}: {err}; store strings as unicode arrays (np.array(names, dtype=str)), not object arrays"
        ) from None
    except (zipfile.BadZipFile, EOFError, OSError) as err:
        if isinstance(err, FileNotFoundError):
            raise
        raise ValueError(
            f"{path} is not a readable .npz file ({type(err).__name__}: {err}); write it "
            "with np.savez, or give a .json sidecar"
        ) from None
    missing = {"part_ids", "part_names", "part_affordances"} - set(arrays)
    if missing:
        raise ValueError(f"{path}: missing arrays {sorted(missing)}; see affsim.importers.mesh")
    level = _level(arrays["level"].item() if "level" in arrays else "face", path)
    ids = arrays["part_ids"].reshape(-1)
    if ids.dtype.kind not in "iu":
        raise ValueError(f"{path}: part_ids must be integers, got dtype {ids.dtype}")
    count = len(faces) if level == "face" else num_vertices
    if len(ids) != count:
        raise _count_error(path, level, len(ids), len(faces), num_vertices)
    names = _strings(arrays, "part_names", path)
    affs = _strings(arrays, "part_affordances", path)
    mats: list[str | None] = (
        _strings(arrays, "part_materials", path)
        if "part_materials" in arrays
        else [None] * len(names)
    )
    if not len(names) == len(affs) == len(mats):
        raise ValueError(
            f"{path}: part_names, part_affordances (and part_materials) differ in length"
        )
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: part_names must be unique, got {names}")
    if len(ids) and (ids.min() < -1 or ids.max() >= len(names)):
        raise ValueError(f"{path}: part_ids must be -1 (unlabelled) or 0..{len(names) - 1}")
    parsed = [_affordances(a, f"{path} part {n!r}") for n, a in zip(names, affs, strict=True)]
    mats = [m or None for m in mats]
    part = ids.astype(np.int64)
    if level == "vertex":
        part = vertex_to_face(part, faces, len(names))
    return _with_unlabeled(part, names, parsed, mats)


def read_sidecar(path: str | Path, faces: np.ndarray, num_vertices: int) -> FaceLabels:
    """Labels of a mesh from its sidecar (``.json`` or ``.npz``).

    Args:
        path: the sidecar file.
        faces: (f, 3) int faces of the mesh exactly as loaded.
        num_vertices: vertex count of the mesh as loaded.

    Returns:
        The part of every face; empty parts are kept (the caller drops them).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"label sidecar {path} does not exist")
    faces = np.asarray(faces, dtype=np.int64)
    if path.suffix.lower() == ".json":
        labels = read_json(path, faces, num_vertices)
    elif path.suffix.lower() == ".npz":
        labels = read_npz(path, faces, num_vertices)
    else:
        raise ValueError(f"{path}: label sidecars are .json or .npz, got {path.suffix!r}")
    if len(labels.face_part) != len(faces):
        raise _count_error(path, "face", len(labels.face_part), len(faces), num_vertices)
    return labels
