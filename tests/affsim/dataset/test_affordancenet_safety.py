"""Hostile and malformed 3D AffordanceNet/OpenAD pickles: refused cleanly, never crash.

Crafted pickles are read in a subprocess, so a memory fault (exit 139) fails
the test instead of killing pytest.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from affsim.dataset import affordancenet as an

ROOT = Path(__file__).resolve().parents[3]
_reconstruct = np.ndarray.__reduce__(np.zeros(1))[0]  # numpy's own _reconstruct
_frombuffer = np.zeros(1).__reduce_ex__(5)[0]  # numpy's own _frombuffer
_scalar = np.float32(1).__reduce__()[0]  # numpy's own scalar


class _Dtype:
    """Pickles as ``numpy.dtype(arg, False, True)`` followed by BUILD ``state``."""

    def __init__(self, arg: str, state: tuple) -> None:
        self.arg, self.state = arg, state

    def __reduce__(self):
        return (np.dtype, (self.arg, False, True), self.state)


class _Call:
    """Pickles as a call ``func(*args)``, optionally followed by BUILD ``state``."""

    def __init__(self, func, args: tuple, state: object = None) -> None:
        self.func, self.args, self.state = func, args, state

    def __reduce__(self):
        if self.state is None:
            return (self.func, self.args)
        return (self.func, self.args, self.state)


# An object dtype whose flags say "holds no references": numpy then takes raw
# file bytes as PyObject pointers.
_OBJECT_NO_FLAGS = _Dtype("O8", (3, "|", None, None, None, -1, -1, 0))
_STRUCT_OBJECT_NO_FLAGS = _Dtype("V8", (3, "|", None, ("a",), {"a": (np.dtype("O"), 0)}, 8, 1, 0))

CRAFTED = {
    "reconstruct_object_dtype": _Call(
        _reconstruct, (np.ndarray, (0,), b"b"), (1, (1, 3), _OBJECT_NO_FLAGS, False, b"A" * 24)
    ),
    "frombuffer_structured_dtype": _Call(
        _frombuffer, (b"A" * 8, _STRUCT_OBJECT_NO_FLAGS, (1,), "C")
    ),
    "frombuffer_object_dtype": _Call(_frombuffer, (b"A" * 24, _OBJECT_NO_FLAGS, (1, 3), "C")),
    "ndarray_constructor_object": _Call(np.ndarray, ((1, 3), "O", b"A" * 24)),
    "scalar_object_dtype": _Call(_scalar, (_OBJECT_NO_FLAGS, b"A" * 8)),
    "subarray_dtype": _Call(
        _reconstruct,
        (np.ndarray, (0,), b"b"),
        (
            1,
            (1,),
            _Dtype("V8", (3, "|", (np.dtype("O"), (1,)), None, None, 8, 1, 0)),
            False,
            b"A" * 8,
        ),
    ),
    "flags_on_float_dtype": _Call(
        _reconstruct,
        (np.ndarray, (0,), b"b"),
        (1, (1, 3), _Dtype("f8", (3, "<", None, None, None, -1, -1, 63)), False, b"A" * 24),
    ),
    "string_dtype": _Call(
        _reconstruct,
        (np.ndarray, (0,), b"b"),
        (1, (1, 3), _Dtype("S8", (3, "|", None, None, None, 8, 1, 0)), False, b"A" * 24),
    ),
}

_READER = r"""
import sys
import numpy as np
from affsim.dataset import affordancenet as an
try:
    data = an.safe_load(sys.argv[1])
    np.asarray(data[0]["full_shape"]["coordinate"])  # where the old reader crashed
    an.read_pickle(sys.argv[1])
except an.UnsafePickleError as err:
    print("REFUSED", err)
    sys.exit(3)
except ValueError as err:
    print("VALUEERROR", err)
    sys.exit(4)
print("LOADED")
"""


def _read_in_subprocess(path: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-c", _READER, str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
        cwd=ROOT,
    )


def _shape(coordinate: object, label: object = None) -> list[dict]:
    return [
        {
            "shape_id": "s0",
            "semantic class": "Mug",
            "affordance": ["grasp"],
            "full_shape": {"coordinate": coordinate, "label": {} if label is None else label},
        }
    ]


@pytest.mark.subprocess
@pytest.mark.parametrize("name", sorted(CRAFTED))
def test_crafted_dtype_pickles_are_refused_not_a_memory_fault(tmp_path: Path, name: str) -> None:
    path = tmp_path / f"{name}.pkl"
    path.write_bytes(pickle.dumps(_shape(CRAFTED[name]), protocol=4))
    res = _read_in_subprocess(path)
    assert res.returncode == 3, (res.returncode, res.stdout, res.stderr[-2000:])
    assert "REFUSED" in res.stdout


@pytest.mark.parametrize("protocol", [2, 4, 5])
@pytest.mark.parametrize("dtype", [np.float32, np.float64, np.int64, np.uint8, np.bool_])
def test_genuine_numeric_arrays_still_load(tmp_path: Path, protocol: int, dtype) -> None:
    rng = np.random.default_rng(0)
    arr = (rng.normal(size=(5, 3)) * 10).astype(dtype)
    fortran = np.asfortranarray(arr)
    big_endian = arr.astype(np.dtype(dtype).newbyteorder(">"))
    payload = {"c": arr, "f": fortran, "b": big_endian, "s": arr[0, 0], "e": arr[:0]}
    path = tmp_path / "ok.pkl"
    path.write_bytes(pickle.dumps([payload], protocol=protocol))
    (out,) = an.safe_load(path)
    for key in ("c", "f", "b", "e"):
        got = out[key]
        # native byte order, as numpy's own unpickling gives
        assert type(got) is np.ndarray and got.dtype == np.dtype(dtype), key
        assert got.shape == payload[key].shape and np.array_equal(got, payload[key]), key
        assert got.flags.writeable
    assert out["s"] == arr[0, 0] and out["s"].dtype == arr.dtype


@pytest.mark.subprocess
def test_genuine_file_still_reads_in_a_subprocess(tmp_path: Path) -> None:
    path = tmp_path / "ok.pkl"
    xyz = np.zeros((4, 3), np.float32)
    path.write_bytes(pickle.dumps(_shape(xyz, {"grasp": np.ones(4, np.float32)}), protocol=2))
    res = _read_in_subprocess(path)
    assert res.returncode == 0 and "LOADED" in res.stdout, (res.stdout, res.stderr[-2000:])


@pytest.mark.parametrize(
    "target", [b"numpy._core.numeric\n_frombuffer", b"numpy\ndtype", b"numpy\nndarray"]
)
def test_a_pickle_cannot_alter_the_admitted_globals(tmp_path: Path, target: bytes) -> None:
    # BUILD onto the global itself (dict state, then slot state), POP it, return 1
    for state in (b"}\x8c\x03fooK\x01s", b"N}\x8c\x0c__defaults__)s\x86"):
        path = tmp_path / "mutate.pkl"
        path.write_bytes(b"\x80\x04c" + target + b"\n" + state + b"b0K\x01.")
        with pytest.raises(an.UnsafePickleError):
            an.safe_load(path)


def _bomb(levels: int = 10, fanout: int = 10) -> list:
    x: list = [0.0, 0.0, 0.0]
    for _ in range(levels):
        x = [x] * fanout  # the same list, referenced ``fanout`` times
    return x


def test_shared_reference_bomb_is_refused_before_numpy_expands_it(tmp_path: Path) -> None:
    path = tmp_path / "bomb.pkl"
    path.write_bytes(pickle.dumps(_shape(_bomb()), protocol=4))
    assert path.stat().st_size < 1000
    with pytest.raises(ValueError, match="shared references"):
        an.read_pickle(path)


def test_bomb_of_label_values_and_of_views_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "bomb.pkl"
    xyz = np.zeros((3, 3), np.float32)
    path.write_bytes(pickle.dumps(_shape(xyz, {"grasp": _bomb(8)}), protocol=4))
    with pytest.raises(ValueError, match="shared references"):
        an.read_pickle(path)
    # many views of one big shared cloud: each view alone is fine, together not
    cloud = {"coordinate": np.zeros((200_000, 3), np.float32), "label": {}}
    views = {f"v{i}": cloud for i in range(400)}
    path.write_bytes(pickle.dumps([{"semantic class": "Mug", "partial": views}], protocol=4))
    with pytest.raises(ValueError, match="shared references"):
        an.read_pickle(path)


def test_nesting_too_deep_is_refused(tmp_path: Path) -> None:
    deep: list = [0.0]
    for _ in range(200):
        deep = [deep]
    path = tmp_path / "deep.pkl"
    path.write_bytes(pickle.dumps(_shape(deep), protocol=4))
    with pytest.raises(ValueError, match="nested"):
        an.read_pickle(path)
    cyclic: list = []
    cyclic.append(cyclic)
    path.write_bytes(pickle.dumps(_shape(cyclic), protocol=4))
    with pytest.raises(ValueError, match="nested"):
        an.read_pickle(path)
