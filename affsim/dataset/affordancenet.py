"""3D AffordanceNet's pickle layout (and OpenAD's variant), read and written.

3D AffordanceNet layout: a list of dicts, one per shape::

    {"shape_id": str, "semantic class": "Mug", "affordance": [file keys],
     "full_shape": {"coordinate": (N, 3), "label": {file_key: (N,) float}},
     "partial": {view_name: {"coordinate": (N, 3), "label": {file_key: (N,) float}}}}

:func:`write_pickle` lists all 18 file keys (:data:`FILE_AFFORDANCES`, vocab
order) in every shape's ``affordance`` and ``label``, zeros where the shape has
none, as the released files do: 3D AffordanceNet's own dataset class reads the
first shape's list and indexes every shape's labels with it.

(the real release keeps full shapes and partial views in separate files; a
dict may hold either key or both).  OpenAD's variant stores one class index
per point instead of the label dict: ``label`` is (N,) int with 0 = none and
``1 + k`` = the k-th affordance of :data:`affsim.vocab.AFFORDANCES`.

Frames: 3D AffordanceNet's clouds are centred, in the unit sphere and **y up**
(ShapeNet's orientation); affsim's are z up.  :func:`read_pickle` rotates a
file's clouds so that its up axis (``up_axis``, "y" by default) becomes +z, and
:func:`write_pickle` rotates back, so a round trip is exact.  The rotations
live in :mod:`affsim.dataset.frames` (:func:`up_rotation`, :func:`to_z_up`,
:func:`from_z_up`).

Pickles are read by :func:`safe_load` (:mod:`affsim.dataset.safe_pickle`),
which admits only plain data and checked numeric numpy arrays and refuses
"pickle bombs" before converting them.

This module is the public home of the 3D AffordanceNet API and re-exports the
frame and safe-loading names from those two modules.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from affsim import vocab
from affsim.dataset.frames import (
    FILE_UP_AXIS,
    UP_AXES,
    check_up_axis,
    from_z_up,
    to_z_up,
    up_rotation,
)
from affsim.dataset.safe_pickle import (
    ITEMS_PER_BYTE,
    MAX_DEPTH,
    MIN_ITEM_BUDGET,
    RestrictedUnpickler,
    UnsafePickleError,
    safe_load,
)
from affsim.io import atomic_path

__all__ = [
    "FILE_AFFORDANCES",
    "FILE_UP_AXIS",
    "ITEMS_PER_BYTE",
    "LAYOUTS",
    "MAX_DEPTH",
    "MIN_ITEM_BUDGET",
    "OPENAD_CLASSES",
    "UP_AXES",
    "AffordanceNetShape",
    "Cloud",
    "RestrictedUnpickler",
    "UnsafePickleError",
    "check_up_axis",
    "from_z_up",
    "read_pickle",
    "safe_load",
    "to_z_up",
    "up_rotation",
    "write_pickle",
]

LAYOUTS = ("affordancenet", "openad")
OPENAD_CLASSES: tuple[str, ...] = ("none", *vocab.AFFORDANCES)


@dataclass(frozen=True, eq=False)
class Cloud:
    """One labelled cloud: (N, 3) coordinates and (N, 18) float labels in [0, 1]."""

    coordinate: np.ndarray
    labels: np.ndarray


@dataclass(frozen=True, eq=False)
class AffordanceNetShape:
    """One shape of a 3D AffordanceNet-style file."""

    shape_id: str
    category: str
    affordances: tuple[str, ...]
    full: Cloud | None = None
    partial: dict[str, Cloud] = field(default_factory=dict)


def _numbers(values: object, dtype: type, where: str, field: str) -> np.ndarray:
    """``values`` as a numeric array, or a ValueError naming the field."""
    try:
        arr = np.asarray(values)
        if arr.dtype.kind not in "biuf":
            raise TypeError(arr.dtype)
        with np.errstate(over="ignore", invalid="ignore"):
            return arr.astype(dtype)
    except (TypeError, ValueError) as err:
        raise ValueError(
            f"{where}: {field} must be numbers, got {type(values).__name__} ({err}); re-save the "
            "file with numeric arrays"
        ) from err


def _labels_from_dict(label: dict, n: int, where: str) -> np.ndarray:
    out = np.zeros((n, vocab.NUM_AFFORDANCES), dtype=np.float32)
    for key, values in label.items():
        a = vocab.canonical_affordance(str(key), allow_synonyms=False)
        arr = _numbers(values, np.float32, where, f"label {key!r}").reshape(-1)
        if arr.shape[0] != n:
            raise ValueError(f"{where}: label {key!r} has {arr.shape[0]} values for {n} points")
        bad = ~((arr >= 0) & (arr <= 1))  # NaN compares false
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"{where}: label {key!r} must be a soft label in [0, 1] per point, but "
                f"{int(bad.sum())} of {n} values are not (point {i}: {arr[i]!r}); fix or rescale "
                "those values in the file (3D AffordanceNet's labels are in [0, 1])"
            )
        out[:, vocab.AFFORDANCE_INDEX[a]] = arr
    return out


def _labels_from_index(label: object, n: int, where: str) -> np.ndarray:
    field = "OpenAD label indices ('label' as one class per point)"
    raw = _numbers(label, np.float64, where, field).reshape(-1)
    if raw.shape[0] != n:
        raise ValueError(f"{where}: {raw.shape[0]} OpenAD label indices for {n} points")
    top = len(OPENAD_CLASSES) - 1
    bad = ~((raw >= 0) & (raw <= top) & (raw == np.round(raw)))  # NaN compares false
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{where}: OpenAD label indices must be whole numbers in 0..{top} (0 = none, 1 + k = "
            f"the k-th affordance), but {int(bad.sum())} of {n} are not (point {i}: {raw[i]!r}); "
            "fix the file's labels rather than letting them be truncated"
        )
    idx = raw.astype(np.int64)
    out = np.zeros((n, vocab.NUM_AFFORDANCES), dtype=np.float32)
    has = idx > 0
    out[np.flatnonzero(has), idx[has] - 1] = 1.0
    return out


def _cloud(entry: object, where: str, up_axis: str = "z") -> Cloud:
    if not isinstance(entry, dict) or "coordinate" not in entry or "label" not in entry:
        raise ValueError(f"{where}: expected a dict with 'coordinate' and 'label'")
    xyz = _numbers(entry["coordinate"], np.float32, where, "'coordinate'")
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ValueError(f"{where}: 'coordinate' must be (N, 3), got {xyz.shape}")
    if len(xyz) == 0:
        raise ValueError(f"{where}: 'coordinate' has no points; drop this cloud from the file")
    finite = np.isfinite(xyz).all(axis=1)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        raise ValueError(
            f"{where}: 'coordinate' has {int((~finite).sum())} of {len(xyz)} points with NaN or "
            f"inf (or beyond float32) coordinates (point {i}: {xyz[i].tolist()}); drop or repair "
            "those points (and their labels) before importing"
        )
    label = entry["label"]
    labels = (
        _labels_from_dict(label, len(xyz), where)
        if isinstance(label, dict)
        else _labels_from_index(label, len(xyz), where)
    )
    return Cloud(to_z_up(xyz, up_axis), labels)


def read_pickle(path: str | Path, up_axis: str = FILE_UP_AXIS) -> list[AffordanceNetShape]:
    """Read a 3D AffordanceNet or OpenAD pickle (layout detected per cloud).

    Args:
        path: the pickle.
        up_axis: the file's up axis ("y" for 3D AffordanceNet files); its
            clouds are rotated so that it becomes +z, affsim's up.

    Raises:
        UnsafePickleError: the file asks for non-data objects.
        ValueError: the structure is not the documented layout, it holds no
            shapes, a cloud has no points or non-finite coordinates, a soft
            label is outside [0, 1], an OpenAD index is not a whole class
            index, or an unknown up axis.
    """
    check_up_axis(up_axis)
    data = safe_load(path)
    if not isinstance(data, list):
        raise ValueError(f"{path}: expected a list of shape dicts, got {type(data).__name__}")
    if not data:
        raise ValueError(
            f"{path}: holds no shapes (an empty list); pass a 3D AffordanceNet/OpenAD pickle "
            "with at least one shape dict"
        )
    shapes = []
    for i, d in enumerate(data):
        where = f"{path}[{i}]"
        if not isinstance(d, dict) or "semantic class" not in d:
            raise ValueError(
                f"{where}: expected a dict with 'shape_id', 'semantic class', 'affordance'"
            )
        shape_id = str(d.get("shape_id", i))
        where = f"{where} (shape {shape_id!r})"
        cat = vocab.canonical_category(str(d["semantic class"]))
        affordance = d.get("affordance", ())
        if not isinstance(affordance, list | tuple):
            raise ValueError(
                f"{where}: 'affordance' must be a list of file keys (e.g. ['grasp', 'pourable']), "
                f"got {type(affordance).__name__} {affordance!r:.60}"
            )
        affs = tuple(vocab.canonical_affordance(str(a), allow_synonyms=False) for a in affordance)
        full = (
            _cloud(d["full_shape"], f"{where}.full_shape", up_axis) if "full_shape" in d else None
        )
        views = d.get("partial", {})
        if not isinstance(views, dict):
            raise ValueError(
                f"{where}: 'partial' must be a dict of view name -> cloud dict, got "
                f"{type(views).__name__}"
            )
        partial = {str(k): _cloud(v, f"{where}.partial[{k}]", up_axis) for k, v in views.items()}
        if full is None and not partial:
            raise ValueError(f"{where}: has neither 'full_shape' nor 'partial'")
        shapes.append(AffordanceNetShape(shape_id, cat, affs, full, partial))
    return shapes


# Every shape lists all 18 file keys in this order, as the real files do: 3D
# AffordanceNet's dataset class takes the first shape's "affordance" list and
# indexes ``label[key]`` with it for every shape (zeros where a shape has none).
FILE_AFFORDANCES: tuple[str, ...] = tuple(vocab.CANONICAL_TO_FILE_KEY[a] for a in vocab.AFFORDANCES)


def _encode(cloud: Cloud, layout: str, up_axis: str) -> dict:
    if layout == "affordancenet":
        label = {
            key: cloud.labels[:, i].astype(np.float32) for i, key in enumerate(FILE_AFFORDANCES)
        }
    else:
        # one class per point: the first affordance (vocab order) above 0.5
        hard = cloud.labels >= 0.5
        label = np.where(hard.any(axis=1), hard.argmax(axis=1) + 1, 0).astype(np.int64)
    xyz = from_z_up(cloud.coordinate.astype(np.float32), up_axis)
    return {"coordinate": xyz, "label": label}


def write_pickle(
    shapes: list[AffordanceNetShape],
    path: str | Path,
    layout: str = "affordancenet",
    up_axis: str = FILE_UP_AXIS,
) -> Path:
    """Write shapes in 3D AffordanceNet's (or OpenAD's) pickle layout, atomically.

    Args:
        shapes: clouds in affsim's frame (z up); every shape is written with
            all 18 affordance keys (:data:`FILE_AFFORDANCES`), whatever its
            ``affordances``.
        path: the pickle to write.
        layout: "affordancenet" or "openad".
        up_axis: the file's up axis ("y", as 3D AffordanceNet's files): the
            z-up clouds are rotated so that +z becomes it.
    """
    if layout not in LAYOUTS:
        raise ValueError(f"unknown layout {layout!r}; valid: {', '.join(LAYOUTS)}")
    check_up_axis(up_axis)
    out = []
    for s in shapes:
        d: dict = {
            "shape_id": s.shape_id,
            "semantic class": s.category,
            "affordance": list(FILE_AFFORDANCES),
        }
        if s.full is not None:
            d["full_shape"] = _encode(s.full, layout, up_axis)
        if s.partial:
            d["partial"] = {k: _encode(c, layout, up_axis) for k, c in s.partial.items()}
        out.append(d)
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_bytes(pickle.dumps(out, protocol=4))
    return path
