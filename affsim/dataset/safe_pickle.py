"""Loading dataset pickles safely: plain data and checked numeric numpy arrays only.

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
from pathlib import Path

import numpy as np

__all__ = [
    "ITEMS_PER_BYTE",
    "MAX_DEPTH",
    "MIN_ITEM_BUDGET",
    "RestrictedUnpickler",
    "UnsafePickleError",
    "safe_load",
]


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
