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
(:func:`up_rotation`, proper: det +1) are the ones
:class:`affsim.model.predictor.AffordancePredictor` applies to its input clouds.

Pickles are read by :func:`safe_load` through :class:`RestrictedUnpickler`,
which admits only dicts, lists, tuples, strings, numbers and numpy arrays of
plain numeric dtypes (bool, int, uint, float), built from checked bytes by
affsim itself; anything else (code, object, structured or flag-altered dtypes)
is refused before it is constructed.  The loaded structure's depth and its
size counted through shared references are checked before numpy converts any
of it, so a small file cannot expand into gigabytes (a "pickle bomb").
"""

from __future__ import annotations

import io
import math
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


class UnsafePickleError(pickle.UnpicklingError, ValueError):
    """A pickle asked for something other than plain data, or is not a readable pickle.

    Also a ValueError, so callers (the CLI) report it like any other bad input.
    """


def _refuse(what: str) -> UnsafePickleError:
    return UnsafePickleError(
        f"refusing to unpickle {what}: affsim reads only dicts, lists, tuples, "
        "strings, numbers and plain numeric numpy arrays (bool, int, uint, float) from dataset "
        "pickles. If this file is a genuine 3D AffordanceNet/OpenAD pickle, re-save it with plain "
        "types; never load untrusted pickles."
    )


# numpy reads an array's raw bytes as whatever its dtype says, object pointers
# included, and a pickle may set a dtype's fields, subarray and flags through
# ``__setstate__``.  So numpy's own reconstructors never see the file's dtypes:
# the admitted globals below are stand-ins that accept only plain numeric
# dtypes, check every state a pickle applies, and build arrays from bytes
# themselves (after checking the byte count against the shape).
_MAX_DTYPE_CODE = 8  # "f8", "<i4", "bool": longer codes are structured or exotic


def _plain_numeric(dt: np.dtype, what: str) -> np.dtype:
    if (
        dt.kind not in "biuf"
        or dt.hasobject
        or dt.fields is not None
        or dt.subdtype is not None
        or dt.metadata is not None
        or dt.flags != 0
    ):
        raise _refuse(f"numpy dtype {what} (not a plain bool/int/uint/float dtype)")
    return dt


class _SafeDtype:
    """Unpickling stand-in for ``numpy.dtype(code, align, copy)``; holds a checked dtype."""

    __slots__ = ("dtype",)

    def __init__(self, code: object, align: object = False, copy: object = False) -> None:
        if not isinstance(code, str) or len(code) > _MAX_DTYPE_CODE:
            raise _refuse(f"numpy.dtype({code!r:.60})")
        if align not in (False, True) or copy not in (False, True):
            raise _refuse(f"numpy.dtype({code!r}, {align!r:.20}, {copy!r:.20})")
        try:
            dt = np.dtype(code)
        except (TypeError, ValueError) as err:
            raise _refuse(f"numpy.dtype({code!r})") from err
        self.dtype = _plain_numeric(dt, repr(code))

    def __setstate__(self, state: object) -> None:
        # numpy writes (3, endian, None, None, None, -1, -1, 0) for every plain
        # dtype (version 4 appends metadata=None); anything else adds fields,
        # a subarray, a size or reference flags
        plain = (None, None, None, -1, -1, 0)
        ok = (
            isinstance(state, tuple)
            and (len(state), state[0]) in ((8, 3), (9, 4))
            and state[2:8] == plain
            and (len(state) == 8 or state[8] is None)
            and state[1] in ("<", ">", "=", "|")
            and (state[1] != "|" or self.dtype.itemsize == 1)
        )
        if not ok:
            raise _refuse(f"numpy dtype {self.dtype.str!r} with state {state!r:.120}")
        if state[1] in "<>":
            self.dtype = self.dtype.newbyteorder(state[1])


class _Global:
    """An admitted global.  Instances have no attributes, so a pickle's BUILD
    opcode cannot change them (it could set a function's ``__defaults__`` or a
    class's methods, for every later load in the process)."""

    __slots__ = ()

    def __call__(self, *args: object) -> object:
        raise _refuse(f"a {type(self).__name__.strip('_')}(...) call")


class _Ndarray(_Global):
    """Stands for ``numpy.ndarray`` as ``_reconstruct``'s first argument; not callable
    (``ndarray(shape, "O", buffer)`` would make objects from raw bytes)."""

    __slots__ = ()


_NDARRAY = _Ndarray()


def _raw_bytes(raw: object, what: str) -> bytes | bytearray:
    if isinstance(raw, str):  # Python 2 pickles, read with encoding="latin1"
        return raw.encode("latin1")
    if not isinstance(raw, bytes | bytearray):
        raise _refuse(f"{what} with {type(raw).__name__} data")
    return raw


def _build_array(raw: object, dtype: object, shape: object, order: str, what: str) -> np.ndarray:
    if not isinstance(dtype, _SafeDtype):
        raise _refuse(f"{what} with dtype {type(dtype).__name__}")
    if (
        not isinstance(shape, tuple)
        or len(shape) > 32
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in shape)
    ):
        raise _refuse(f"{what} with shape {shape!r:.80}")
    raw = _raw_bytes(raw, what)
    dt = dtype.dtype
    count = math.prod(shape)
    if count * dt.itemsize != len(raw):
        raise _refuse(f"{what}: {len(raw)} data bytes for shape {shape} of {dt.str}")
    flat = np.frombuffer(raw, dtype=dt, count=count) if count else np.empty(0, dt)
    # native byte order, writable and owning its memory, as numpy's unpickling gives
    return flat.astype(dt.newbyteorder("=")).reshape(shape, order=order)


class _ArrayState:
    """Unpickling stand-in for a numpy array or scalar; :func:`safe_load` swaps in ``value``.

    ``_reconstruct(ndarray, ...)`` makes an empty one that gets its array from
    the pickle's BUILD state; ``_frombuffer`` and ``scalar`` make full ones.
    (No real numpy object exists while the pickle runs, so BUILD never reaches
    numpy's own ``__setstate__``.)
    """

    __slots__ = ("value",)

    def __init__(self, value: np.ndarray | np.generic | None = None) -> None:
        self.value = value

    def __setstate__(self, state: object) -> None:
        if isinstance(state, tuple) and len(state) == 5 and state[0] == 1:
            state = state[1:]
        if not isinstance(state, tuple) or len(state) != 4 or state[2] not in (False, True):
            raise _refuse(f"a numpy array state {state!r:.120}")
        shape, dtype, fortran, raw = state
        self.value = _build_array(raw, dtype, shape, "F" if fortran else "C", "a numpy array")


class _Dtype(_Global):
    __slots__ = ()

    def __call__(self, code: object = None, align: object = False, copy: object = False):
        return _SafeDtype(code, align, copy)


class _Reconstruct(_Global):
    __slots__ = ()

    def __call__(self, subtype: object = None, shape: object = None, typecode: object = None):
        if subtype is not _NDARRAY:
            raise _refuse(f"numpy _reconstruct of {type(subtype).__name__}")
        return _ArrayState()


class _Frombuffer(_Global):
    __slots__ = ()

    def __call__(
        self, buf: object = None, dtype: object = None, shape: object = None, order: object = "C"
    ):
        if order not in ("C", "F"):
            raise _refuse(f"numpy _frombuffer with order {order!r:.20}")
        return _ArrayState(_build_array(buf, dtype, shape, order, "numpy _frombuffer"))


class _Scalar(_Global):
    __slots__ = ()

    def __call__(self, dtype: object = None, data: object = None):
        return _ArrayState(_build_array(data, dtype, (), "C", "a numpy scalar")[()])


class _CodecsEncode(_Global):
    __slots__ = ()

    def __call__(self, obj: object = None, encoding: object = "utf-8", errors: object = "strict"):
        # protocol 2 writes bytes as _codecs.encode(text, "latin1"); nothing else
        if not isinstance(obj, str) or encoding not in ("latin1", "latin-1") or errors != "strict":
            raise _refuse(f"_codecs.encode(..., {encoding!r:.20})")
        return obj.encode("latin1")


class _EmptyBytes(_Global):
    __slots__ = ()

    def __call__(self, *args: object):
        if args:  # protocol 2 writes b"" as bytes(); anything else is not plain data
            raise _refuse("a bytes(...) call with arguments")
        return b""


# The only globals a pickle of dicts/lists/numbers/strings/arrays needs, each
# mapped to its checked stand-in.
_ALLOWED_GLOBALS: dict[tuple[str, str], _Global] = {
    **{
        (m, "_reconstruct"): _Reconstruct()
        for m in ("numpy.core.multiarray", "numpy._core.multiarray")
    },
    **{(m, "scalar"): _Scalar() for m in ("numpy.core.multiarray", "numpy._core.multiarray")},
    **{(m, "_frombuffer"): _Frombuffer() for m in ("numpy.core.numeric", "numpy._core.numeric")},
    ("numpy", "ndarray"): _NDARRAY,
    ("numpy", "dtype"): _Dtype(),
    ("_codecs", "encode"): _CodecsEncode(),  # protocol-2 pickles encode bytes this way
    ("__builtin__", "bytes"): _EmptyBytes(),  # and b"" this way
    ("builtins", "bytes"): _EmptyBytes(),
}

# Structure limits, checked on the loaded object before numpy converts any of it.
MAX_DEPTH = 32  # containers inside containers (a shape dict needs 7)
MIN_ITEM_BUDGET = 4_000_000  # items (values, containers, array elements) any file may hold
ITEMS_PER_BYTE = 2  # ... and more for a bigger file: without shared references each costs >= 1 byte


class RestrictedUnpickler(pickle.Unpickler):
    """Unpickler that constructs only plain data and checked numeric numpy arrays.

    Its ``load()`` may leave stand-ins for arrays in the result: use
    :func:`safe_load`, which replaces them and checks the structure.
    """

    def find_class(self, module: str, name: str):
        try:
            return _ALLOWED_GLOBALS[(module, name)]
        except KeyError:
            raise _refuse(f"{module}.{name}") from None


_LEAVES = (str, bytes, bytearray, int, float, type(None))


def _plain_data(root: object, budget: int, where: str) -> object:
    """``root`` with array stand-ins replaced, after checking its depth and expanded size.

    Shared references are kept shared and visited once, but counted every time
    they are used, as ``np.asarray`` (or any reader) would expand them.
    """
    memo: dict[int, tuple[object, int, int]] = {}  # id -> (value, expanded items, height)

    def too_deep() -> ValueError:
        return ValueError(
            f"{where}: data nested more than {MAX_DEPTH} levels deep (or a list that contains "
            "itself); a 3D AffordanceNet shape needs about 7 levels, so this is not one"
        )

    def visit(obj: object, depth: int) -> tuple[object, int, int]:
        hit = memo.get(id(obj))
        if hit is None:
            if depth > MAX_DEPTH:
                raise too_deep()
            hit = memo[id(obj)] = build(obj, depth)
        if depth + hit[2] > MAX_DEPTH:  # a shared value first met higher up
            raise too_deep()
        return hit

    def build(obj: object, depth: int) -> tuple[object, int, int]:
        if isinstance(obj, _LEAVES):
            return obj, 1, 0
        if isinstance(obj, _ArrayState):
            if obj.value is None:
                raise _refuse("a numpy array without its data")
            return obj.value, max(1, obj.value.size), 0
        if isinstance(obj, _SafeDtype):
            return obj.dtype, 1, 0
        if isinstance(obj, list | tuple):
            parts = [visit(x, depth + 1) for x in obj]
            value = [p[0] for p in parts]
            out = (value if isinstance(obj, list) else tuple(value), 1 + sum(p[1] for p in parts))
            result = (*out, 1 + max((p[2] for p in parts), default=0))
        elif isinstance(obj, dict):
            keys = list(obj)
            bad = [k for k in keys if not isinstance(k, _LEAVES)]
            if bad:
                raise _refuse(f"a dict key of type {type(bad[0]).__name__}")
            parts = [visit(obj[k], depth + 1) for k in keys]
            value = dict(zip(keys, (p[0] for p in parts), strict=True))
            result = (
                value,
                1 + len(keys) + sum(p[1] for p in parts),
                1 + max((p[2] for p in parts), default=0),
            )
        else:
            raise _refuse(f"a {type(obj).__name__}")
        if result[1] > budget:
            raise ValueError(
                f"{where}: the data expands to more than {budget:,} values through shared "
                "references (one list or array reused many times, a 'pickle bomb'); refused "
                "before converting it. A genuine 3D AffordanceNet/OpenAD file stores each cloud "
                "once: re-save it without reused sublists."
            )
        return result

    return visit(root, 0)[0]


def safe_load(path: str | Path) -> object:
    """Load a pickle of plain data and numeric numpy arrays, refusing anything else.

    Raises:
        UnsafePickleError: the file asks for other objects (code, object or
            structured dtypes, ...) or is not a readable pickle.
        ValueError: the data is nested too deeply, or expands through shared
            references to far more values than the file's size allows.
    """
    data = Path(path).read_bytes()
    try:
        raw = RestrictedUnpickler(io.BytesIO(data), encoding="latin1").load()
    except UnsafePickleError:
        raise
    except Exception as err:  # any failure on a hostile file is a refusal
        raise UnsafePickleError(
            f"{path}: not a readable data pickle ({type(err).__name__}: {err})"
        ) from err
    return _plain_data(raw, MIN_ITEM_BUDGET + ITEMS_PER_BYTE * len(data), str(path))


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
