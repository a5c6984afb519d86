"""The "pickles" group: hostile and malformed 3D AffordanceNet pickles given to
``read_pickle`` (code execution, crafted object arrays, bad layouts and labels)."""

from __future__ import annotations

import os
import pickle
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np

from affsim.benchmarks.bad_inputs.base import Case, Reduce, add_case, case, must_raise


def _read_pickle(path: Path):
    from affsim.dataset.affordancenet import read_pickle

    return read_pickle(path)


def _good_shape_dict(n: int = 64) -> dict:
    rng = np.random.default_rng(0)
    return {
        "shape_id": "s0",
        "semantic class": "Mug",
        "affordance": ["grasp", "contain"],
        "full_shape": {
            "coordinate": rng.normal(size=(n, 3)).astype(np.float32),
            "label": {
                "grasp": (rng.random(n) > 0.5).astype(np.float32),
                "contain": np.zeros(n, np.float32),
            },
        },
    }


def add_cases() -> None:
    """Add the pickles cases to ``CASES``."""

    sentinel = "/tmp/affsim-bad-inputs-pwned"

    def dump(work: Path, obj: object, name: str = "data.pkl", protocol: int = 4) -> Path:
        path = work / name
        path.write_bytes(pickle.dumps(obj, protocol=protocol))
        return path

    for label, func, args in (
        ("os.system", os.system, (f"touch {sentinel}",)),
        ("eval", eval, ("__import__('os').system('true')",)),
        ("subprocess.call", subprocess.call, (["true"],)),
        ("builtins.open", open, (sentinel, "w")),
    ):

        def fn(work: Path, func=func, args=args):
            if os.path.exists(sentinel):
                os.remove(sentinel)
            path = dump(work, [Reduce(func, args)])
            try:
                return must_raise(lambda: _read_pickle(path))
            finally:
                if os.path.exists(sentinel):
                    return False, "the pickle ran code: the sentinel file was written"  # noqa: B012

        add_case(Case(f"pickle calls {label}", "pickles", fn, "refus|unsafe|not allowed|Unsafe"))

    def crafted_object_dtype(work: Path):
        # numpy's own _reconstruct with object dtype: raw bytes as PyObject pointers.
        recon = np.ndarray.__reduce__(np.zeros(1))[0]

        class Dt:
            def __reduce__(self):
                return (np.dtype, ("O8", False, True), (3, "|", None, None, None, -1, -1, 0))

        class Arr:
            def __reduce__(self):
                return (recon, (np.ndarray, (0,), b"b"), (1, (1, 3), Dt(), False, b"A" * 24))

        path = dump(work, [Arr()])
        return must_raise(lambda: _read_pickle(path))

    add_case(
        Case(
            "pickle: object-dtype array from raw bytes",
            "pickles",
            crafted_object_dtype,
            "refus|object|Unsafe|unsafe",
        )
    )

    simple: list[tuple[str, Callable[[Path], Path], str]] = [
        ("empty file", lambda w: _write(w / "data.pkl", b""), "data.pkl"),
        ("garbage bytes", lambda w: _write(w / "data.pkl", os.urandom(512)), "data.pkl"),
        (
            "truncated",
            lambda w: _write(w / "data.pkl", pickle.dumps([_good_shape_dict()])[:200]),
            "data.pkl",
        ),
        ("top level an int", lambda w: dump(w, 5), "list|layout|shape"),
        ("empty list", lambda w: dump(w, []), "no shapes|empty|holds no"),
        ("list of ints", lambda w: dump(w, [1, 2, 3]), "layout|dict|entry|shape"),
        (
            "missing coordinate",
            lambda w: dump(w, [{**_good_shape_dict(), "full_shape": {"label": {}}}]),
            "coordinate",
        ),
        (
            "NaN coordinates",
            lambda w: dump(w, [_nan_shape()]),
            "finite|NaN",
        ),
        (
            "points (N, 2)",
            lambda w: dump(w, [_flat_shape()]),
            "coordinate|shape|\\(N, 3\\)",
        ),
        ("label length mismatch", lambda w: dump(w, [_short_label_shape()]), "label|grasp"),
        ("soft label 5.0", lambda w: dump(w, [_soft_shape(5.0)]), "\\[0, 1\\]|label"),
        (
            "unknown category",
            lambda w: dump(w, [{**_good_shape_dict(), "semantic class": "Teapot"}]),
            "Teapot",
        ),
        (
            "deeply nested lists",
            lambda w: _write(w / "data.pkl", _deep_pickle(100_000)),
            "data.pkl|deep|nest|recurs|layout",
        ),
        ("file missing", lambda w: w / "nope.pkl", "nope.pkl"),
    ]
    for label, make, match in simple:

        def fn(work: Path, make=make):
            path = make(work)
            return must_raise(lambda: _read_pickle(path))

        add_case(Case(f"pickle: {label}", "pickles", fn, match))

    @case("pickles", "pickle: valid shape (control)")
    def _(work):
        shapes = _read_pickle(dump(work, [_good_shape_dict()]))
        ok = (
            len(shapes) == 1 and shapes[0].full is not None and len(shapes[0].full.coordinate) == 64
        )
        return ok, f"{len(shapes)} shape(s)"


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _nan_shape() -> dict:
    d = _good_shape_dict()
    d["full_shape"]["coordinate"][5] = np.nan
    return d


def _flat_shape() -> dict:
    d = _good_shape_dict()
    d["full_shape"]["coordinate"] = d["full_shape"]["coordinate"][:, :2].copy()
    return d


def _short_label_shape() -> dict:
    d = _good_shape_dict()
    d["full_shape"]["label"]["grasp"] = d["full_shape"]["label"]["grasp"][:10]
    return d


def _soft_shape(v: float) -> dict:
    d = _good_shape_dict()
    d["full_shape"]["label"]["grasp"] = np.full(64, v, np.float32)
    return d


def _deep_pickle(depth: int) -> bytes:
    # EMPTY_LIST repeated then APPENDs: a list nested `depth` deep, without recursion to build it.
    return b"\x80\x04" + b"]" * depth + b"a" * (depth - 1) + b"."
