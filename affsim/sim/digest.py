"""A stable content digest of plain values, for cache keys.

``digest(value)`` hashes nested frozen dataclasses, tuples, lists, mappings,
numpy arrays, strings, numbers, enums and ``None``.  Every value is written
with a type tag and a length, so that values of different types or shapes
never collide by concatenation, and dataclasses are hashed field by field so
that a field added later is covered without anyone remembering to add it.  A
type it does not know is a ``TypeError``: a key that silently skipped a value
would hand out a stale cache entry.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import struct
from collections.abc import Mapping
from typing import Any

import numpy as np


def digest(value: Any) -> str:
    """Hex SHA-256 of ``value``'s content, equal across processes and runs."""
    h = hashlib.sha256()
    _feed(h, value)
    return h.hexdigest()


_LEN = struct.Struct("<Q")
_FLOAT = struct.Struct("<d")


def _bytes(h: Any, tag: bytes, data: bytes | np.ndarray) -> None:
    h.update(tag + _LEN.pack(len(data)))
    h.update(data)


def _feed(h: Any, value: Any) -> None:
    # Arrays and dataclasses first: they are most of what a scene key holds.
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            raise TypeError("cannot digest an object array; convert it to a numeric dtype")
        # The shape from ``value``: ascontiguousarray makes a 0-d array 1-d.
        shape = struct.pack(f"<{value.ndim}q", *value.shape)
        _bytes(h, b"a", value.dtype.str.encode() + shape)
        arr = np.ascontiguousarray(value)
        _bytes(h, b"d", arr.reshape(-1).view(np.uint8))
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = dataclasses.fields(value)
        _bytes(
            h, b"D", f"{type(value).__module__}.{type(value).__qualname__}:{len(fields)}".encode()
        )
        for f in fields:
            _bytes(h, b"k", f.name.encode())
            _feed(h, getattr(value, f.name))
    elif isinstance(value, str):
        _bytes(h, b"s", value.encode())
    # bool before int: True and 1 must differ; numpy scalars count as numbers.
    elif isinstance(value, (bool, np.bool_)):
        _bytes(h, b"b", b"1" if value else b"0")
    elif isinstance(value, enum.Enum):
        _bytes(h, b"e", f"{type(value).__qualname__}.{value.name}".encode())
    elif isinstance(value, (int, np.integer)):
        _bytes(h, b"i", str(int(value)).encode())
    elif isinstance(value, (float, np.floating)):
        _bytes(h, b"f", _FLOAT.pack(float(value)))
    elif isinstance(value, bytes):
        _bytes(h, b"y", value)
    elif value is None:
        _bytes(h, b"N", b"")
    elif isinstance(value, (tuple, list)):
        _bytes(h, b"t", str(len(value)).encode())
        for item in value:
            _feed(h, item)
    elif isinstance(value, Mapping):
        items = sorted(value.items(), key=lambda kv: repr(kv[0]))
        _bytes(h, b"m", str(len(items)).encode())
        for k, v in items:
            _feed(h, k)
            _feed(h, v)
    else:
        raise TypeError(
            f"cannot digest a {type(value).__name__}; pass plain numbers, strings, arrays, "
            "tuples, mappings or dataclasses of them"
        )
