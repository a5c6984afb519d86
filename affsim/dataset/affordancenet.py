"""3D AffordanceNet's pickle layout (and OpenAD's variant), read and written.

3D AffordanceNet layout: a list of dicts, one per shape::

    {"shape_id": str, "semantic class": "Mug", "affordance": [file keys],
     "full_shape": {"coordinate": (N, 3), "label": {file_key: (N,) float}},
     "partial": {view_name: {"coordinate": (N, 3), "label": {file_key: (N,) float}}}}

(the real release keeps full shapes and partial views in separate files; a
dict may hold either key or both).  OpenAD's variant stores one class index
per point instead of the label dict: ``label`` is (N,) int with 0 = none and
``1 + k`` = the k-th affordance of :data:`affsim.vocab.AFFORDANCES`.

Frames: 3D AffordanceNet's clouds are centred, in the unit sphere and **y up**
(ShapeNet's orientation); affsim's are z up.  :func:`read_pickle` rotates a
file's clouds so that its up axis (``up_axis``, "y" by default) becomes +z, and
:func:`write_pickle` rotates back, so a round trip is exact.  The rotations
(:func:`up_rotation`, proper: det +1) are the ones
:class:`model.predictor.AffordancePredictor` applies to its input clouds.

Pickles are read through :class:`RestrictedUnpickler`, which admits only
dicts, lists, tuples, strings, numbers and numpy arrays; anything else is
refused before it is constructed.
"""

from __future__ import annotations

import io
import pickle
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from affsim import vocab
from affsim.io import atomic_path

LAYOUTS = ("affordancenet", "openad")
OPENAD_CLASSES: tuple[str, ...] = ("none", *vocab.AFFORDANCES)
UP_AXES: tuple[str, ...] = ("z", "y", "x")  # a cloud's up axis, rotated onto +z
FILE_UP_AXIS = "y"  # 3D AffordanceNet's (ShapeNet's) up axis

# Proper rotations taking each up axis onto +z; "y" is +90 degrees about x,
# (x, y, z) -> (x, -z, y), as affsim.importers.placement.y_up_to_z_up.
_UP_ROTATIONS = {
    "z": np.eye(3),
    "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    "x": np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),
}


def check_up_axis(up_axis: object) -> str:
    """``up_axis`` if it is one of :data:`UP_AXES`, else a ValueError naming them."""
    if not isinstance(up_axis, str) or up_axis not in UP_AXES:
        raise ValueError(
            f"unknown up axis {up_axis!r}; valid: {', '.join(map(repr, UP_AXES))} "
            '(affsim clouds are "z" up, 3D AffordanceNet files "y" up)'
        )
    return up_axis


def up_rotation(up_axis: str) -> np.ndarray:
    """The (3, 3) rotation (det +1) that takes the ``up_axis`` unit vector onto +z."""
    return _UP_ROTATIONS[check_up_axis(up_axis)].copy()


def to_z_up(points: np.ndarray, up_axis: str) -> np.ndarray:
    """Rotate (..., 3) points so that ``up_axis`` becomes +z (same dtype; exact: the
    rotation only permutes and negates coordinates)."""
    r = up_rotation(up_axis)
    p = np.asarray(points)
    if up_axis == "z":
        return p.copy()
    return (p @ r.T.astype(p.dtype)).astype(p.dtype, copy=False)


def from_z_up(points: np.ndarray, up_axis: str) -> np.ndarray:
    """The inverse of :func:`to_z_up`: z-up (..., 3) points into a frame with ``up_axis`` up."""
    r = up_rotation(up_axis)
    p = np.asarray(points)
    if up_axis == "z":
        return p.copy()
    return (p @ r.astype(p.dtype)).astype(p.dtype, copy=False)


# The only globals a pickle of dicts/lists/numbers/strings/arrays needs.
_ALLOWED_GLOBALS = frozenset(
    {
        ("numpy.core.multiarray", "_reconstruct"),
        ("numpy._core.multiarray", "_reconstruct"),
        ("numpy.core.multiarray", "scalar"),
        ("numpy._core.multiarray", "scalar"),
        ("numpy.core.numeric", "_frombuffer"),
        ("numpy._core.numeric", "_frombuffer"),
        ("numpy", "ndarray"),
        ("numpy", "dtype"),
        ("_codecs", "encode"),  # protocol-2 pickles encode bytes this way
    }
)


class UnsafePickleError(pickle.UnpicklingError):
    """A pickle asked for something other than plain data."""


class RestrictedUnpickler(pickle.Unpickler):
    """Unpickler that constructs only plain data and numpy arrays."""

    def find_class(self, module: str, name: str):
        if (module, name) in _ALLOWED_GLOBALS:
            return super().find_class(module, name)
        raise UnsafePickleError(
            f"refusing to unpickle {module}.{name}: affsim reads only dicts, lists, tuples, "
            "strings, numbers and numpy arrays from dataset pickles. If this file is a genuine "
            "3D AffordanceNet/OpenAD pickle, re-save it with plain types; never load untrusted pickles."
        )


def safe_load(path: str | Path) -> object:
    """Load a pickle with :class:`RestrictedUnpickler`."""
    data = Path(path).read_bytes()
    return RestrictedUnpickler(io.BytesIO(data), encoding="latin1").load()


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


def _labels_from_dict(label: dict, n: int, where: str) -> np.ndarray:
    out = np.zeros((n, vocab.NUM_AFFORDANCES), dtype=np.float32)
    for key, values in label.items():
        a = vocab.canonical_affordance(str(key), allow_synonyms=False)
        arr = np.asarray(values, dtype=np.float32).reshape(-1)
        if arr.shape[0] != n:
            raise ValueError(f"{where}: label {key!r} has {arr.shape[0]} values for {n} points")
        out[:, vocab.AFFORDANCE_INDEX[a]] = arr
    return out


def _labels_from_index(label: np.ndarray, n: int, where: str) -> np.ndarray:
    idx = np.asarray(label).reshape(-1).astype(np.int64)
    if idx.shape[0] != n:
        raise ValueError(f"{where}: {idx.shape[0]} label indices for {n} points")
    if idx.min() < 0 or idx.max() >= len(OPENAD_CLASSES):
        raise ValueError(f"{where}: OpenAD label indices must be in 0..{len(OPENAD_CLASSES) - 1}")
    out = np.zeros((n, vocab.NUM_AFFORDANCES), dtype=np.float32)
    has = idx > 0
    out[np.flatnonzero(has), idx[has] - 1] = 1.0
    return out


def _cloud(entry: object, where: str, up_axis: str = "z") -> Cloud:
    if not isinstance(entry, dict) or "coordinate" not in entry or "label" not in entry:
        raise ValueError(f"{where}: expected a dict with 'coordinate' and 'label'")
    xyz = np.asarray(entry["coordinate"], dtype=np.float32)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ValueError(f"{where}: 'coordinate' must be (N, 3), got {xyz.shape}")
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
        ValueError: the structure is not the documented layout, or an unknown up axis.
    """
    check_up_axis(up_axis)
    data = safe_load(path)
    if not isinstance(data, list):
        raise ValueError(f"{path}: expected a list of shape dicts, got {type(data).__name__}")
    shapes = []
    for i, d in enumerate(data):
        where = f"{path}[{i}]"
        if not isinstance(d, dict) or "semantic class" not in d:
            raise ValueError(
                f"{where}: expected a dict with 'shape_id', 'semantic class', 'affordance'"
            )
        cat = vocab.canonical_category(str(d["semantic class"]))
        affs = tuple(
            vocab.canonical_affordance(str(a), allow_synonyms=False)
            for a in d.get("affordance", ())
        )
        full = (
            _cloud(d["full_shape"], f"{where}.full_shape", up_axis) if "full_shape" in d else None
        )
        partial = {
            str(k): _cloud(v, f"{where}.partial[{k}]", up_axis)
            for k, v in dict(d.get("partial", {})).items()
        }
        if full is None and not partial:
            raise ValueError(f"{where}: has neither 'full_shape' nor 'partial'")
        shapes.append(AffordanceNetShape(str(d.get("shape_id", i)), cat, affs, full, partial))
    return shapes


def _encode(cloud: Cloud, layout: str, affordances: tuple[str, ...], up_axis: str) -> dict:
    if layout == "affordancenet":
        label = {
            vocab.CANONICAL_TO_FILE_KEY[a]: cloud.labels[:, vocab.AFFORDANCE_INDEX[a]].astype(
                np.float32
            )
            for a in affordances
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
        shapes: clouds in affsim's frame (z up).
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
            "affordance": [vocab.CANONICAL_TO_FILE_KEY[a] for a in s.affordances],
        }
        if s.full is not None:
            d["full_shape"] = _encode(s.full, layout, s.affordances, up_axis)
        if s.partial:
            d["partial"] = {
                k: _encode(c, layout, s.affordances, up_axis) for k, c in s.partial.items()
            }
        out.append(d)
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_bytes(pickle.dumps(out, protocol=4))
    return path
