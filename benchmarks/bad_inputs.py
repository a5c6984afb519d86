"""Bad inputs: every malformed or hostile input tried, each in its own interpreter with a timeout.

Run: ``python -m affsim.benchmarks.bad_inputs [--timeout 60] [--only GROUP]``.

Groups: env actions, env kwargs, reset options; meshes and label sidecars of
the importer; 3D AffordanceNet pickles; checkpoints; dataset folders; CLI
arguments.  Every case runs in a child process (``--case NAME``), so a hang
(past the timeout) or an interpreter crash (a signal, a non-zero exit without
a result) is caught and counted, never taken for a pass.

Outcomes:

* **clear error**: an exception of a user-facing type (ValueError, TypeError,
  an OSError, ImportError, an unpickling or Gymnasium error) whose message
  matches what the case expects it to name (the field, the file, the option);
  for the CLI: a non-zero exit, no traceback, an ``error`` line on stderr.
* **correct behaviour**: the input is valid after all (an out-of-range action
  is clipped, as documented) and the case's check of the result passed.
* **unclear error**: an exception, but an internal one (KeyError,
  AttributeError, IndexError, ...) or one that does not name the problem.
* **traceback** (CLI): the command printed a Python traceback.
* **silent wrong result**: it returned normally and the result is wrong (or
  a bad input was accepted without a word).
* **hang**: no result within the timeout.  **crash**: the interpreter died.

Bar: 100% clear error or correct behaviour.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pickle
import re
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

PASS = ("clear error", "correct behaviour")
OUTCOMES = (
    "clear error",
    "correct behaviour",
    "unclear error",
    "traceback",
    "silent wrong result",
    "hang",
    "crash",
)
GROUPS = (
    "env actions",
    "env kwargs",
    "reset options",
    "meshes and sidecars",
    "pickles",
    "checkpoints",
    "dataset folders",
    "CLI arguments",
)
CLEAR_TYPE_NAMES = (
    "ValueError",
    "TypeError",
    "OSError",
    "ImportError",
    "UnpicklingError",
    "Error",  # gymnasium.error.Error
)
SMALL = {"categories": ["Mug"], "n_points": 256, "n_cameras": 1}


@dataclass(frozen=True)
class Case:
    name: str
    group: str
    fn: Callable[[Path], tuple[bool, str]] | None  # None: a CLI case (argv)
    match: str | None = None  # regex the error message must match to be clear
    argv: tuple[str, ...] = ()  # CLI cases: the affsim arguments ({work} is replaced)
    command: tuple[str, ...] = ()  # a whole command line, judged like a CLI case (tests)
    ok_stdout: str | None = None  # CLI: exit 0 with stdout matching this is correct behaviour
    timeout_s: float | None = None  # None: the run's timeout


CASES: dict[str, Case] = {}


def _add(case: Case) -> None:
    if case.name in CASES:
        raise ValueError(f"duplicate case {case.name!r}")
    CASES[case.name] = case


def case(group: str, name: str, match: str | None = None, timeout_s: float | None = None):
    def deco(fn):
        _add(Case(name, group, fn, match, timeout_s=timeout_s))
        return fn

    return deco


def must_raise(call: Callable[[], object]) -> tuple[bool, str]:
    """For inputs that must be refused: returning at all is a silent acceptance."""
    out = call()
    return False, f"accepted without an error: returned {type(out).__name__}"


# ---------------------------------------------------------------- env actions


def _env(env_id: str, **kw):
    import gymnasium as gym

    import affsim.envs  # noqa: F401

    env = gym.make(env_id, **{**SMALL, **kw})
    env.reset(seed=0)
    return env


ONE_STEP = ("affsim/Touch-v0", "affsim/Grasp-v0")


def _same_info(a: dict, b: dict) -> bool:
    """Two step infos equal in every key (arrays by value)."""
    if set(a) != set(b):
        return False
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, dict) and isinstance(y, dict):
            if not _same_info(x, y):
                return False
        elif isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True):
                return False
        elif x != y and not (isinstance(x, float) and math.isnan(x) and math.isnan(y)):
            return False
    return True


ALL_IDS = (*ONE_STEP, "affsim/GraspControl-v0")


def _action_cases() -> None:
    def bad(d: int):
        return {
            "nan": lambda: np.full(d, np.nan, np.float32),
            "inf": lambda: np.r_[np.inf, np.zeros(d - 1)].astype(np.float32),
            "too_long": lambda: np.zeros(d + 1, np.float32),
            "batched": lambda: np.zeros((1, d), np.float32),
            "scalar": lambda: np.float32(0.0),
            "strings": lambda: ["a"] * d,
            "none": lambda: None,
            "dict": lambda: {"point": [0, 0, 0]},
            "complex": lambda: np.zeros(d, np.complex64) + 1j,
        }

    matches = {
        "nan": "finite",
        "inf": "finite",
        "too_long": "shape",
        "batched": "shape",
        "scalar": "shape",
        "strings": "action",
        "none": "action",
        "dict": "action",
        "complex": "action",
    }
    for env_id in ALL_IDS:
        short = env_id.split("/")[1]
        for key in matches:

            def fn(work: Path, env_id=env_id, key=key):
                env = _env(env_id)
                d = env.action_space.shape[0]
                return must_raise(lambda: env.step(bad(d)[key]()))

            _add(Case(f"{short}: action {key}", "env actions", fn, matches[key]))

    for env_id in ONE_STEP:
        short = env_id.split("/")[1]

        def clipped(work: Path, env_id=env_id):
            # Documented: values outside [-1, 1] are clipped, so 5.0 acts as 1.0.
            a = _env(env_id)
            b = _env(env_id)
            d = a.action_space.shape[0]
            big = np.full(d, 5.0, np.float32)
            one = np.ones(d, np.float32)
            ra, rb = a.step(big), b.step(one)
            same = ra[1] == rb[1] and _same_info(ra[4], rb[4])
            return bool(same), f"reward {ra[1]} and info equal to those of the clipped action"

        _add(Case(f"{short}: action out of range (clipped)", "env actions", clipped))

        def before_reset(work: Path, env_id=env_id):
            import gymnasium as gym

            import affsim.envs  # noqa: F401

            env = gym.make(env_id, **SMALL)
            return must_raise(lambda: env.step(env.action_space.sample()))

        _add(Case(f"{short}: step before reset", "env actions", before_reset, "reset"))

        def after_done(work: Path, env_id=env_id):
            env = _env(env_id)
            env.step(env.action_space.sample())
            return must_raise(lambda: env.step(env.action_space.sample()))

        _add(Case(f"{short}: step after the episode ended", "env actions", after_done, "reset"))

        def int_action(work: Path, env_id=env_id):
            a, b = _env(env_id), _env(env_id)
            d = a.action_space.shape[0]
            ra = a.step(np.zeros(d, np.int64))
            rb = b.step(np.zeros(d, np.float32))
            return bool(ra[1] == rb[1]), "integer zeros act as float zeros"

        _add(Case(f"{short}: integer action array", "env actions", int_action))


_action_cases()

# ---------------------------------------------------------------- env kwargs

KWARG_CASES: list[tuple[str, dict, str]] = [
    ("unknown kwarg", {"colour": "red"}, "colour"),
    ("n_points 1e9", {"n_points": 10**9}, "n_points"),
    ("n_points 0", {"n_points": 0}, "n_points"),
    ("n_points 1.5", {"n_points": 1.5}, "n_points"),
    ("n_points '512'", {"n_points": "512"}, "n_points"),
    ("n_points True", {"n_points": True}, "n_points"),
    ("n_cameras 0", {"n_cameras": 0}, "n_cameras"),
    ("n_cameras 100", {"n_cameras": 100}, "n_cameras"),
    ("categories unknown", {"categories": ["Spaceship"]}, "Spaceship"),
    ("categories number", {"categories": 5}, "categories"),
    ("affordances unknown", {"affordances": ["fly"]}, "fly"),
    ("split dev", {"split": "dev"}, "split"),
    ("objects_per_split 0", {"objects_per_split": 0}, "objects_per_split"),
    ("objects_per_split 2.5", {"objects_per_split": 2.5}, "objects_per_split"),
    ("instruction_split x", {"instruction_split": "x"}, "instruction_split"),
    ("style x", {"style": "x"}, "style"),
    ("sampler x", {"sampler": "x"}, "sampler"),
    ("elevation nan", {"elevation": [30, math.nan]}, "elevation"),
    ("elevation scalar", {"elevation": 30}, "elevation"),
    ("elevation reversed", {"elevation": [70, 25]}, "elevation"),
    ("elevation 200 deg", {"elevation": [10, 200]}, "elevation"),
    ("depth_noise nan", {"depth_noise": math.nan}, "depth_noise"),
    ("depth_noise -1", {"depth_noise": -1.0}, "depth_noise"),
    ("dropout 1.5", {"dropout": 1.5}, "dropout"),
    ("camera_width 0", {"camera_width": 0}, "camera_width"),
    ("camera_height 1000", {"camera_height": 1000}, "camera_height"),
    ("placement_range 5", {"placement_range": 5.0}, "placement_range"),
    ("placement_range nan", {"placement_range": math.nan}, "placement_range"),
    ("touch_standoff inf", {"touch_standoff": math.inf}, "touch_standoff"),
    ("touch_reach 0", {"touch_reach": 0.0}, "touch_reach"),
    ("observe_rgb 'no'", {"observe_rgb": "no"}, "observe_rgb"),
    ("max_cached_scenes 0", {"max_cached_scenes": 0}, "max_cached_scenes"),
    ("render_mode bogus", {"render_mode": "bogus"}, "render_mode"),
    ("task kwarg", {"task": "touch"}, "task"),
]


def _kwarg_cases() -> None:
    for env_id in ONE_STEP:
        short = env_id.split("/")[1]
        for label, kw, match in KWARG_CASES:

            def fn(work: Path, env_id=env_id, kw=kw):
                import gymnasium as gym

                import affsim.envs  # noqa: F401

                def make():
                    env = gym.make(env_id, **kw)
                    env.reset(seed=0)
                    return env

                return must_raise(make)

            _add(Case(f"{short}: {label}", "env kwargs", fn, match))

    def grasp_only_category(work: Path):
        import gymnasium as gym

        import affsim.envs  # noqa: F401

        return must_raise(lambda: gym.make("affsim/Grasp-v0", categories=["Door"]))

    _add(Case("Grasp-v0: a category with no grasp task", "env kwargs", grasp_only_category, "Door"))


_kwarg_cases()

# ---------------------------------------------------------------- reset options

OPTION_CASES: list[tuple[str, object, str]] = [
    ("object_index 1.7", {"object_index": 1.7}, "object_index"),
    ("object_index 10 of 10", {"object_index": 10}, "object_index"),
    ("object_index -1", {"object_index": -1}, "object_index"),
    ("object_index True", {"object_index": True}, "object_index"),
    ("question 5", {"question": 5}, "question"),
    ("question empty", {"question": ""}, "question"),
    ("question non-ASCII", {"question": "caf\u00e9?"}, "question"),
    ("question too long", {"question": "x" * 300}, "question"),
    ("category unknown", {"category": "Spaceship"}, "category"),
    ("category not configured", {"category": "Knife"}, "category"),
    ("affordance not of the category", {"affordance": "cut"}, "affordance"),
    ("affordance list", {"affordance": ["grasp"]}, "affordance"),
    ("unknown option", {"colour": "red"}, "colour"),
    ("options a list", ["category"], "options"),
]


def _option_cases() -> None:
    for env_id in ONE_STEP:
        short = env_id.split("/")[1]
        for label, options, match in OPTION_CASES:

            def fn(work: Path, env_id=env_id, options=options):
                import gymnasium as gym

                import affsim.envs  # noqa: F401

                env = gym.make(env_id, **SMALL, objects_per_split=10)
                return must_raise(lambda: env.reset(seed=0, options=options))

            _add(Case(f"{short}: {label}", "reset options", fn, match))
        for label, seed, match in (
            ("seed -1", -1, "seed"),
            ("seed 'a'", "a", "seed"),
            ("seed 1.5", 1.5, "seed"),
        ):

            def fn(work: Path, env_id=env_id, seed=seed):
                import gymnasium as gym

                import affsim.envs  # noqa: F401

                env = gym.make(env_id, **SMALL)
                return must_raise(lambda: env.reset(seed=seed))

            _add(Case(f"{short}: reset {label}", "reset options", fn, match))


_option_cases()

# ---------------------------------------------------------------- meshes and sidecars


def _box(extents, centre):
    import trimesh

    b = trimesh.creation.box(extents=extents)
    b.apply_translation(centre)
    return np.asarray(b.vertices), np.asarray(b.faces)


def two_part() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A mug-like box body and box handle (16 vertices, 24 faces; faces 12-23 the handle)."""
    bv, bf = _box([0.08, 0.08, 0.10], [0.0, 0.0, 0.05])
    hv, hf = _box([0.03, 0.02, 0.06], [0.055, 0.0, 0.05])
    return np.concatenate([bv, hv]), np.concatenate([bf, hf + len(bv)]), np.repeat([0, 1], 12)


def parts_doc() -> dict:
    return {
        "format": "affsim-labels-v1",
        "level": "face",
        "parts": [
            {"name": "body", "affordances": ["contain", "wrap_grasp"], "faces": list(range(12))},
            {"name": "handle", "affordances": ["grasp"], "faces": list(range(12, 24))},
        ],
    }


def _mesh_file(work: Path, v, f, name: str = "object.ply") -> Path:
    import trimesh

    path = work / name
    trimesh.Trimesh(v, f, process=False).export(path)
    return path


def _load(mesh: Path, labels: Path, **kw):
    from affsim.importers import load_labeled_mesh

    kw = {"category": "Mug", "units": "m", "collision": "hull", **kw}
    return load_labeled_mesh(mesh, labels, **kw)


def _sidecar(work: Path, doc: object, name: str = "object.labels.json") -> Path:
    path = work / name
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


def _mesh_cases() -> None:
    def good_mesh(work):
        v, f, _ = two_part()
        return _mesh_file(work, v, f)

    @case("meshes and sidecars", "mesh file missing", "missing.ply")
    def _(work):
        return must_raise(lambda: _load(work / "missing.ply", _sidecar(work, parts_doc())))

    @case("meshes and sidecars", "sidecar file missing", "missing.json")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), work / "missing.json"))

    @case("meshes and sidecars", "mesh file is garbage bytes", "object.ply")
    def _(work):
        path = work / "object.ply"
        path.write_bytes(os.urandom(4096))
        return must_raise(lambda: _load(path, _sidecar(work, parts_doc())))

    @case("meshes and sidecars", "mesh file empty", "object.obj")
    def _(work):
        path = work / "object.obj"
        path.write_text("")
        return must_raise(lambda: _load(path, _sidecar(work, parts_doc())))

    @case("meshes and sidecars", "unknown mesh extension", "object.xyz")
    def _(work):
        path = work / "object.xyz"
        path.write_text("1 2 3\n")
        return must_raise(lambda: _load(path, _sidecar(work, parts_doc())))

    @case("meshes and sidecars", "NaN vertex", "finite|NaN|nan")
    def _(work):
        v, f, _ = two_part()
        v = v.copy()
        v[3] = np.nan
        return must_raise(lambda: _load(_mesh_file(work, v, f), _sidecar(work, parts_doc())))

    @case("meshes and sidecars", "a single triangle", "face")
    def _(work):
        v = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0.05]], float)
        path = _mesh_file(work, v, np.array([[0, 1, 2]]), "tri.obj")
        return must_raise(lambda: _load(path, _sidecar(work, {"labels": {"grasp": [1]}})))

    @case("meshes and sidecars", "flat mesh (zero volume)", "flat")
    def _(work):
        v = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0], [0.05, 0.05, 0]], float)
        f = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
        path = _mesh_file(work, v, f, "flat.obj")
        return must_raise(lambda: _load(path, _sidecar(work, {"labels": {"grasp": [1] * 4}})))

    @case("meshes and sidecars", "mesh 1 km across", "m across")
    def _(work):
        v, f, _ = two_part()
        return must_raise(lambda: _load(_mesh_file(work, v * 1e4, f), _sidecar(work, parts_doc())))

    @case("meshes and sidecars", "scale nan", "scale")
    def _(work):
        return must_raise(
            lambda: _load(good_mesh(work), _sidecar(work, parts_doc()), scale=math.nan)
        )

    @case("meshes and sidecars", "scale -1", "scale")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, parts_doc()), scale=-1.0))

    @case("meshes and sidecars", "units inch", "units")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, parts_doc()), units="inch"))

    @case("meshes and sidecars", "up axis x", "up")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, parts_doc()), up="x"))

    @case("meshes and sidecars", "a new category name (Kettle) is accepted")
    def _(work):
        obj = _load(good_mesh(work), _sidecar(work, parts_doc()), category="Kettle")
        ok = obj.category == "Kettle" and obj.part("handle").affordances == {"grasp"}
        return ok, f"category {obj.category!r}, handle {sorted(obj.part('handle').affordances)}"

    @case("meshes and sidecars", "a near-miss category name (Mugs) warns")
    def _(work):
        import warnings

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            obj = _load(good_mesh(work), _sidecar(work, parts_doc()), category="Mugs")
        said = [str(w.message) for w in caught if "Mug" in str(w.message)]
        return bool(said), f"category {obj.category!r}; warned: {said[:1]}"

    @case("meshes and sidecars", "sidecar not JSON", "object.labels.json")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, "{not json")))

    @case("meshes and sidecars", "sidecar a JSON list", "object.labels.json")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, [1, 2, 3])))

    @case("meshes and sidecars", "sidecar unknown affordance", "valid affordance names")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["affordances"] = ["fly"]
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar face index out of range", "24 faces")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["faces"] = [3, 40]
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar negative face index", "face")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["faces"] = [-1, 12]
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar label count wrong", "20 values")
    def _(work):
        return must_raise(
            lambda: _load(good_mesh(work), _sidecar(work, {"labels": {"grasp": [1] * 20}}))
        )

    @case("meshes and sidecars", "sidecar soft label 2.0", "grasp|label|\\[0, 1\\]")
    def _(work):
        return must_raise(
            lambda: _load(good_mesh(work), _sidecar(work, {"labels": {"grasp": [2.0] * 24}}))
        )

    @case("meshes and sidecars", "sidecar NaN label", "grasp|label|finite")
    def _(work):
        text = json.dumps({"labels": {"grasp": [0.0] * 23 + [1.0]}}).replace("1.0", "NaN")
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, text)))

    @case("meshes and sidecars", "sidecar unknown level", "level")
    def _(work):
        doc = parts_doc()
        doc["level"] = "edge"
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar faces not integers", "faces|face")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["faces"] = ["a", "b"]
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar fractional face indices", "whole-number")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["faces"] = [12.5, 13]
        return must_raise(lambda: _load(good_mesh(work), _sidecar(work, doc)))

    @case("meshes and sidecars", "npz sidecar object dtype", "dtype=str")
    def _(work):
        v, f, part = two_part()
        names = np.array(["body", "handle"], dtype=object)
        path = work / "object.npz"
        np.savez(path, part_ids=part, part_names=names, part_affordances=names)
        return must_raise(lambda: _load(_mesh_file(work, v, f), path))

    @case("meshes and sidecars", "npz sidecar truncated", "object.npz")
    def _(work):
        v, f, part = two_part()
        path = work / "object.npz"
        np.savez(
            path,
            part_ids=part,
            part_names=np.array(["body", "handle"]),
            part_affordances=np.array(["contain", "grasp"]),
        )
        path.write_bytes(path.read_bytes()[:100])
        return must_raise(lambda: _load(_mesh_file(work, v, f), path))

    @case("meshes and sidecars", "npz sidecar part id out of range", "part")
    def _(work):
        v, f, part = two_part()
        path = work / "object.npz"
        np.savez(
            path,
            part_ids=part * 7,
            part_names=np.array(["body", "handle"]),
            part_affordances=np.array(["contain", "grasp"]),
        )
        return must_raise(lambda: _load(_mesh_file(work, v, f), path))

    @case("meshes and sidecars", "valid mesh and sidecar (control)")
    def _(work):
        obj = _load(good_mesh(work), _sidecar(work, parts_doc()))
        ok = set(obj.part_names) == {"body", "handle"} and obj.part("handle").affordances == {
            "grasp"
        }
        return ok, f"parts {obj.part_names}"


_mesh_cases()

# ---------------------------------------------------------------- pickles


class _Reduce:
    def __init__(self, func, args):
        self.func, self.args = func, args

    def __reduce__(self):
        return (self.func, self.args)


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


def _pickle_cases() -> None:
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
            path = dump(work, [_Reduce(func, args)])
            try:
                return must_raise(lambda: _read_pickle(path))
            finally:
                if os.path.exists(sentinel):
                    return False, "the pickle ran code: the sentinel file was written"  # noqa: B012

        _add(Case(f"pickle calls {label}", "pickles", fn, "refus|unsafe|not allowed|Unsafe"))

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

    _add(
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

        _add(Case(f"pickle: {label}", "pickles", fn, match))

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


_pickle_cases()

# ---------------------------------------------------------------- checkpoints


def _copy_fixture(work: Path, name: str) -> Path:
    src = Path(os.environ["AFFSIM_BAD_INPUTS_FIXTURES"]) / name
    dst = work / name
    shutil.copytree(src, dst)
    return dst


def _load_ckpt(path: Path):
    from affsim.model.checkpoint import load_checkpoint

    return load_checkpoint(path)


def _predictor(path: Path):
    from affsim.model.predictor import AffordancePredictor

    return AffordancePredictor.from_checkpoint(path)


def _checkpoint_cases() -> None:
    def edit_config(ck: Path, change: Callable[[dict], None]) -> None:
        cfg = json.loads((ck / "config.json").read_text())
        change(cfg)
        (ck / "config.json").write_text(json.dumps(cfg))

    def flip(ck: Path) -> None:
        p = ck / "model.safetensors"
        b = bytearray(p.read_bytes())
        b[-5] ^= 0x01
        p.write_bytes(bytes(b))

    def nan_weights(ck: Path) -> None:
        import torch
        from safetensors.torch import load_file, save_file

        p = ck / "model.safetensors"
        st = load_file(str(p))
        k = next(k for k, v in st.items() if v.is_floating_point() and v.numel() > 1)
        st[k] = torch.full_like(st[k], float("nan"))
        from safetensors import safe_open

        with safe_open(str(p), "pt") as f:
            meta = f.metadata()
        save_file(st, str(p), metadata=meta)
        # Keep the recorded checksum consistent, so only the NaN is wrong.
        import hashlib

        edit_config(
            ck, lambda c: c.update(weights_sha256=hashlib.sha256(p.read_bytes()).hexdigest())
        )

    def evil_train_state(ck: Path) -> None:
        (ck / "train_state.pt").write_bytes(
            pickle.dumps(_Reduce(os.system, ("touch /tmp/affsim-bad-inputs-pwned",)))
        )

    edits: list[tuple[str, Callable[[Path], None], str, str]] = [
        ("folder missing", lambda ck: shutil.rmtree(ck), "checkpoint", "load"),
        ("config.json missing", lambda ck: (ck / "config.json").unlink(), "config.json", "load"),
        (
            "config.json not JSON",
            lambda ck: (ck / "config.json").write_text("{oops"),
            "config.json",
            "load",
        ),
        (
            "config.json a list",
            lambda ck: (ck / "config.json").write_text("[1]"),
            "config.json",
            "load",
        ),
        (
            "format unknown",
            lambda ck: edit_config(ck, lambda c: c.update(format="v999")),
            "format",
            "load",
        ),
        ("kind missing", lambda ck: edit_config(ck, lambda c: c.pop("kind")), "kind", "load"),
        (
            "kind unknown",
            lambda ck: edit_config(ck, lambda c: c.update(kind="gpt")),
            "kind",
            "load",
        ),
        (
            "unknown model_config field",
            lambda ck: edit_config(ck, lambda c: c["model_config"].update(wings=2)),
            "wings",
            "load",
        ),
        (
            "weights missing",
            lambda ck: (ck / "model.safetensors").unlink(),
            "model.safetensors",
            "load",
        ),
        (
            "weights truncated",
            lambda ck: (ck / "model.safetensors").write_bytes(
                (ck / "model.safetensors").read_bytes()[:1000]
            ),
            "model.safetensors|sha256",
            "load",
        ),
        ("weights one bit flipped", flip, "sha256", "load"),
        ("NaN weights", nan_weights, "NaN|finite|nan", "load"),
        (
            "affordance list changed",
            lambda ck: edit_config(ck, lambda c: c.update(affordances=["x"])),
            "affordance",
            "load",
        ),
        ("step negative", lambda ck: edit_config(ck, lambda c: c.update(step=-3)), "step", "load"),
        ("predictor on a missing folder", lambda ck: shutil.rmtree(ck), "checkpoint", "predictor"),
        ("predictor on a bit flip", flip, "sha256", "predictor"),
        ("malicious train_state.pt on resume", evil_train_state, "train_state", "resume"),
    ]
    for label, edit, match, use in edits:

        def fn(work: Path, edit=edit, use=use):
            sentinel = "/tmp/affsim-bad-inputs-pwned"
            if os.path.exists(sentinel):
                os.remove(sentinel)
            run = _copy_fixture(work, "run")
            ck = run / "checkpoint"
            edit(ck)
            if use == "load":
                return must_raise(lambda: _load_ckpt(ck))
            if use == "predictor":
                return must_raise(lambda: _predictor(ck))
            from affsim.model.train import run_train
            from affsim.model.train_config import TrainConfig

            cfg = json.loads((ck / "config.json").read_text())["train_config"]
            cfg.update(out=str(run), steps=cfg["steps"] + 1)
            tc = TrainConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in cfg.items()})
            try:
                return must_raise(lambda: run_train(tc, progress=False))
            finally:
                if os.path.exists(sentinel):
                    return False, "train_state.pt ran code"  # noqa: B012

        _add(Case(f"checkpoint: {label}", "checkpoints", fn, match))

    @case("checkpoints", "checkpoint: valid (control)")
    def _(work):
        _model, info = _load_ckpt(_copy_fixture(work, "run") / "checkpoint")
        return info.step >= 1, f"kind {info.kind}, step {info.step}"


_checkpoint_cases()

# ---------------------------------------------------------------- dataset folders


def _dataset_cases() -> None:
    def read_all(root: Path) -> int:
        from affsim.dataset.reader import IrasDataset

        n = 0
        for split in ("train", "val", "test"):
            ds = IrasDataset(root, split)
            for i in range(len(ds)):
                ds[i]
                n += 1
        return n

    def shard(root: Path) -> Path:
        return sorted((root / "shards").rglob("*.npz"))[0]

    def edit_manifest(root: Path, change: Callable[[dict], None]) -> None:
        m = json.loads((root / "manifest.json").read_text())
        change(m)
        (root / "manifest.json").write_text(json.dumps(m))

    def nan_shard(root: Path) -> None:
        p = shard(root)
        with np.load(p) as z:
            arrays = {k: z[k] for k in z.files}
        k = next(k for k, v in arrays.items() if v.dtype.kind == "f" and v.ndim >= 2)
        arrays[k] = arrays[k].copy()
        arrays[k].flat[0] = np.nan
        np.savez(p, **arrays)

    edits: list[tuple[str, Callable[[Path], None], str]] = [
        ("folder missing", lambda r: shutil.rmtree(r), "dataset"),
        ("folder empty", lambda r: [shutil.rmtree(r), r.mkdir()], "manifest"),
        ("manifest not JSON", lambda r: (r / "manifest.json").write_text("{"), "manifest"),
        ("manifest a list", lambda r: (r / "manifest.json").write_text("[]"), "manifest"),
        (
            "manifest without shards",
            lambda r: edit_manifest(r, lambda m: m.pop("shards")),
            "manifest|shards",
        ),
        ("shard missing", lambda r: shard(r).unlink(), "npz|shard"),
        (
            "shard truncated",
            lambda r: shard(r).write_bytes(shard(r).read_bytes()[:300]),
            "npz|shard",
        ),
        ("shard one byte flipped", lambda r: _flip_byte(shard(r)), "npz|shard|sha256|checksum"),
        (
            "shard with NaN points (checksum updated)",
            lambda r: [nan_shard(r), _rehash(r)],
            "finite|NaN",
        ),
        (
            "shard path escapes the folder",
            lambda r: edit_manifest(r, lambda m: m["shards"][0].update(path="../../etc/passwd")),
            "path|shard|outside",
        ),
    ]
    for label, edit, match in edits:

        def fn(work: Path, edit=edit):
            root = _copy_fixture(work, "dataset")
            edit(root)
            return must_raise(lambda: read_all(root))

        _add(Case(f"dataset: {label}", "dataset folders", fn, match))

    @case("dataset folders", "dataset: partial views asked, only full built", "partial|views")
    def _(work):
        from affsim.dataset.reader import IrasDataset

        root = _copy_fixture(work, "dataset")
        edit_manifest(root, lambda m: m.update(views=["full"]))
        return must_raise(lambda: IrasDataset(root, "train", views=("full", "partial"))[0])

    @case("dataset folders", "dataset: resume a build over a corrupted shard")
    def _(work):
        root = _copy_fixture(work, "dataset")
        p = shard(root)
        before = p.read_bytes()
        p.write_bytes(before[:300])
        from affsim.dataset.build import BuildConfig, build

        build(BuildConfig(**_fixture_build(root)), progress=False)
        return p.read_bytes() == before, "the truncated shard was rebuilt to the same bytes"

    @case("dataset folders", "dataset: valid (control)")
    def _(work):
        n = read_all(_copy_fixture(work, "dataset"))
        return n > 0, f"{n} items"


def _flip_byte(p: Path) -> None:
    b = bytearray(p.read_bytes())
    b[len(b) // 2] ^= 0xFF
    p.write_bytes(bytes(b))


def _rehash(root: Path) -> None:
    from affsim.dataset.shard import file_sha256

    m = json.loads((root / "manifest.json").read_text())
    for sh in m["shards"]:
        p = root / sh["path"]
        for key in ("sha256", "checksum"):
            if key in sh:
                sh[key] = file_sha256(p)
    (root / "manifest.json").write_text(json.dumps(m))


def _fixture_build(root: Path) -> dict:
    return {
        "out": str(root),
        "shapes_per_category": 5,
        "categories": ("Mug", "Knife"),
        "views": ("full", "partial"),
        "n_points": 256,
        "n_views": 1,
        "split_fractions": (0.6, 0.2, 0.2),
    }


_dataset_cases()

# ---------------------------------------------------------------- CLI arguments

# A cheap training command (the tiny LLM, 1 step): each case changes one argument
# (argparse keeps the last of a repeated option).
TRAIN = (
    "train", "--data", "{fixtures}/dataset", "--out", "{work}/run", "--llm", "tiny", "--no-rops",
    "--steps", "1", "--batch-size", "2", "--views", "full", "--val-items", "2",
    "--point-groups", "8", "--point-group-size", "16", "--point-encoder-dim", "32",
    "--point-encoder-depth", "1", "--points", "256", "--threads", "1", "--backbone-overrides",
    '{"dims": [16, 32], "strides": [1, 4], "blocks": 1, "k": 8, "out_dim": 16}',
)  # fmt: skip
CLI_CASES: list[tuple[str, tuple[str, ...]]] = [
    ("no subcommand", ()),
    ("unknown subcommand", ("frobnicate",)),
    (
        "eval-policy unknown env version",
        ("eval-policy", "--env", "affsim/Grasp-v9", "--episodes", "1"),
    ),
    (
        "eval-policy Grasp-v1 (released after the v0 ids)",
        ("eval-policy", "--env", "affsim/Grasp-v1", "--episodes", "1"),
    ),
    ("eval-policy unknown env", ("eval-policy", "--env", "Pong-v5", "--episodes", "1")),
    (
        "eval-policy GraspControl-v0",
        ("eval-policy", "--env", "affsim/GraspControl-v0", "--episodes", "1"),
    ),
    ("eval-policy --episodes abc", ("eval-policy", "--episodes", "abc")),
    ("eval-policy --episodes 0", ("eval-policy", "--episodes", "0")),
    ("eval-policy --episodes -5", ("eval-policy", "--episodes", "-5")),
    ("eval-policy --workers 0", ("eval-policy", "--workers", "0", "--episodes", "1")),
    ("eval-policy --split dev", ("eval-policy", "--split", "dev", "--episodes", "1")),
    (
        "eval-policy --categories Spaceship",
        ("eval-policy", "--categories", "Spaceship", "--episodes", "1"),
    ),
    (
        "eval-policy --env-kwargs bad JSON",
        ("eval-policy", "--env-kwargs", "{n_points", "--episodes", "1"),
    ),
    ("eval-policy --env-kwargs a list", ("eval-policy", "--env-kwargs", "[1]", "--episodes", "1")),
    (
        "eval-policy --env-kwargs unknown",
        ("eval-policy", "--env-kwargs", '{"foo": 1}', "--episodes", "1"),
    ),
    ("eval-policy --policy bogus", ("eval-policy", "--policy", "bogus")),
    (
        "eval-policy unimportable predictor",
        ("eval-policy", "--predictor", "no_such_module_xyz:Factory", "--episodes", "1"),
    ),
    (
        "eval-policy predictor without factory",
        ("eval-policy", "--predictor", "json:NoSuchFactory", "--episodes", "1"),
    ),
    (
        "eval-policy predictor not a predictor",
        ("eval-policy", "--predictor", "json:JSONDecoder", "--episodes", "1"),
    ),
    (
        "eval-policy predictor file missing",
        ("eval-policy", "--predictor", "./missing_pred.py:F", "--episodes", "1"),
    ),
    (
        "eval-policy --predictor-kwargs bad JSON",
        (
            "eval-policy",
            "--predictor",
            "json:JSONDecoder",
            "--predictor-kwargs",
            "{x",
            "--episodes",
            "1",
        ),
    ),
    (
        "eval-policy --resume without a run",
        ("eval-policy", "--resume", "--episodes", "1", "-o", "{work}/none.json"),
    ),
    (
        "dataset build --shapes-per-category 0",
        ("dataset", "build", "--out", "{work}/ds", "--shapes-per-category", "0"),
    ),
    (
        "dataset build --shapes-per-category x",
        ("dataset", "build", "--out", "{work}/ds", "--shapes-per-category", "x"),
    ),
    (
        "dataset build --categories Spaceship",
        ("dataset", "build", "--out", "{work}/ds", "--categories", "Spaceship"),
    ),
    ("dataset build --views foo", ("dataset", "build", "--out", "{work}/ds", "--views", "foo")),
    ("dataset build --points -1", ("dataset", "build", "--out", "{work}/ds", "--points", "-1")),
    ("dataset build --workers 0", ("dataset", "build", "--out", "{work}/ds", "--workers", "0")),
    (
        "dataset build --out is a file",
        (
            "dataset",
            "build",
            "--out",
            "{work}/afile",
            "--shapes-per-category",
            "1",
            "--categories",
            "Mug",
        ),
    ),
    ("dataset build without --out", ("dataset", "build")),
    ("dataset info missing folder", ("dataset", "info", "{work}/missing")),
    (
        "dataset export missing folder",
        ("dataset", "export-affordancenet", "{work}/missing", "-o", "{work}/x.pkl"),
    ),
    (
        "dataset export --split dev",
        (
            "dataset",
            "export-affordancenet",
            "{fixtures}/dataset",
            "--split",
            "dev",
            "-o",
            "{work}/x.pkl",
        ),
    ),
    (
        "dataset import unsafe pickle",
        ("dataset", "import-affordancenet", "--test", "{work}/evil.pkl", "--out", "{work}/imp"),
    ),
    (
        "dataset import missing pickle",
        ("dataset", "import-affordancenet", "--test", "{work}/none.pkl", "--out", "{work}/imp"),
    ),
    ("dataset import no split", ("dataset", "import-affordancenet", "--out", "{work}/imp")),
    ("train missing dataset folder", (*TRAIN, "--data", "{work}/missing")),
    ("train --steps abc", (*TRAIN, "--steps", "abc")),
    ("train --steps 0", (*TRAIN, "--steps", "0")),
    ("train --llm missing folder", (*TRAIN, "--llm", "{work}/nollm")),
    ("train --stage bogus", (*TRAIN, "--stage", "bogus")),
    ("train --backbone-overrides bad JSON", (*TRAIN, "--backbone-overrides", "{x")),
    ("train --lr nan", (*TRAIN, "--lr", "nan")),
    ("train --batch-size 0", (*TRAIN, "--batch-size", "0")),
    ("train --out holds another run", (*TRAIN, "--out", "{work}/existing_run", "--lr", "0.1")),
    (
        "eval-seg missing checkpoint",
        ("eval-seg", "--checkpoint", "{work}/missing", "--data", "{fixtures}/dataset"),
    ),
    (
        "eval-seg missing dataset folder",
        ("eval-seg", "--checkpoint", "{fixtures}/run/checkpoint", "--data", "{work}/missing"),
    ),
    (
        "eval-seg --threshold nan",
        (
            "eval-seg",
            "--checkpoint",
            "{fixtures}/run/checkpoint",
            "--data",
            "{fixtures}/dataset",
            "--threshold",
            "nan",
        ),
    ),
    (
        "import missing mesh",
        (
            "import",
            "{work}/none.ply",
            "--labels",
            "{work}/l.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
        ),
    ),
    (
        "import garbage mesh",
        (
            "import",
            "{work}/garbage.ply",
            "--labels",
            "{work}/good.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
            "--collision",
            "hull",
        ),
    ),
    (
        "import sidecar not JSON",
        (
            "import",
            "{work}/good.ply",
            "--labels",
            "{work}/bad.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
            "--collision",
            "hull",
        ),
    ),
    (
        "import --scale -1",
        (
            "import",
            "{work}/good.ply",
            "--labels",
            "{work}/good.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
            "--scale",
            "-1",
            "--collision",
            "hull",
        ),
    ),
    (
        "import --mass nan",
        (
            "import",
            "{work}/good.ply",
            "--labels",
            "{work}/good.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
            "--mass",
            "nan",
            "--collision",
            "hull",
        ),
    ),
    (
        "import --out is a file",
        (
            "import",
            "{work}/good.ply",
            "--labels",
            "{work}/good.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/afile",
            "--collision",
            "hull",
        ),
    ),
    ("show unknown category", ("show", "Spaceship")),
    ("show --points abc", ("show", "Mug", "--points", "abc")),
    ("objects unknown category", ("objects", "Spaceship")),
]
# Valid after all: what they do instead is checked on stdout.
CLI_OK = {
    # Nothing to resume: the run starts from episode 0 and writes every record.
    "eval-policy --resume without a run": r"wrote .*none\.json",
    # affsim/Grasp-v1 is a registered id now (it was the probe's unknown version).
    "eval-policy Grasp-v1 (released after the v0 ids)": r"wrote .*Grasp-v1",
}
for _label, _argv in CLI_CASES:
    _add(Case(f"affsim {_label}", "CLI arguments", None, argv=_argv, ok_stdout=CLI_OK.get(_label)))


def _prepare_cli_work(work: Path, fixtures: Path) -> None:
    (work / "afile").write_text("not a folder\n")
    if (fixtures / "run").exists():
        shutil.copytree(fixtures / "run", work / "existing_run")
    (work / "evil.pkl").write_bytes(pickle.dumps([_Reduce(os.system, ("true",))]))
    (work / "garbage.ply").write_bytes(os.urandom(4096))
    v, f, _ = two_part()
    _mesh_file(work, v, f, "good.ply")
    _sidecar(work, parts_doc(), "good.labels.json")
    _sidecar(work, "{not json", "bad.labels.json")


# ---------------------------------------------------------------- running


@dataclass(frozen=True)
class Result:
    name: str
    group: str
    outcome: str
    detail: str  # the error line or the check's message
    seconds: float


def prepare_fixtures(root: Path) -> Path:
    """A tiny dataset and a one-step tiny-LLM training run (its checkpoint) under ``root``."""
    from affsim.dataset.build import BuildConfig, build

    root.mkdir(parents=True, exist_ok=True)
    ds = root / "dataset"
    if not (ds / "manifest.json").exists():
        build(BuildConfig(**_fixture_build(ds)), progress=False)
    run = root / "run"
    if not (run / "checkpoint" / "config.json").exists():
        from affsim.model.train import run_train
        from affsim.model.train_config import TrainConfig

        run_train(
            TrainConfig(
                data=str(ds),
                out=str(run),
                llm="tiny",
                no_rops=True,
                steps=1,
                batch_size=2,
                val_items=2,
                warmup_steps=1,
                views=("full",),
                point_groups=8,
                point_group_size=16,
                point_encoder_dim=32,
                point_encoder_depth=1,
                threads=1,
                backbone_overrides={
                    "dims": (16, 32),
                    "strides": (1, 4),
                    "blocks": 1,
                    "k": 8,
                    "out_dim": 16,
                },
            ),
            progress=False,
        )
    return root


def run_child(name: str, work: Path) -> dict:
    """Inside the child: run one case, return its raw result."""
    c = CASES[name]
    try:
        ok, detail = c.fn(work)
        return {"status": "returned", "ok": bool(ok), "detail": detail}
    except BaseException as e:
        names = [t.__name__ for t in type(e).__mro__]
        msg = str(e).strip() or repr(e)
        return {
            "status": "raised",
            "type": type(e).__name__,
            "mro": names,
            "message": msg[:2000],
            "where": traceback.format_exc(limit=-2)[-600:],
        }


def classify(c: Case, raw: dict) -> tuple[str, str]:
    """(outcome, detail) of a Python case's raw result."""
    if raw["status"] == "returned":
        return ("correct behaviour" if raw["ok"] else "silent wrong result"), raw["detail"]
    first = raw["message"].splitlines()[0] if raw["message"] else ""
    detail = f"{raw['type']}: {first}"[:300]
    clear_type = any(n in CLEAR_TYPE_NAMES for n in raw["mro"]) and not any(
        n in ("KeyError", "IndexError", "AttributeError") for n in raw["mro"]
    )
    named = c.match is None or re.search(c.match, raw["message"], re.I) is not None
    if clear_type and named:
        return "clear error", detail
    why = "an internal exception type" if not clear_type else f"does not name /{c.match}/"
    return "unclear error", f"{detail} ({why})"


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(HF_HUB_OFFLINE="1", OMP_NUM_THREADS="1", PYTHONHASHSEED="0")
    env.setdefault("MUJOCO_GL", "egl")
    return env


def run_case(c: Case, fixtures: Path, scratch: Path, timeout_s: float) -> Result:
    """Run one case in a child interpreter and classify what happened."""
    work = Path(tempfile.mkdtemp(prefix="case-", dir=scratch))
    env = _child_env()
    env["AFFSIM_BAD_INPUTS_FIXTURES"] = str(fixtures)
    timeout_s = c.timeout_s or timeout_s
    if c.fn is None:
        _prepare_cli_work(work, fixtures)
        argv = [a.replace("{work}", str(work)).replace("{fixtures}", str(fixtures)) for a in c.argv]
        cmd = list(c.command) or [sys.executable, "-m", "affsim.cli", *argv]
    else:
        cmd = [
            sys.executable,
            "-m",
            "affsim.benchmarks.bad_inputs",
            "--case",
            c.name,
            "--work",
            str(work),
        ]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout_s, env=env, cwd=work
        )
    except subprocess.TimeoutExpired:
        return Result(c.name, c.group, "hang", f"no result in {timeout_s:.0f} s", timeout_s)
    finally:
        dt = time.perf_counter() - t0
    shutil.rmtree(work, ignore_errors=True)
    if c.fn is None:
        return _classify_cli(c, p, dt)
    lines = [x for x in p.stdout.splitlines() if x.startswith('{"status"')]
    if p.returncode < 0 or not lines:
        tail = (p.stderr.strip().splitlines() or [""])[-1][:200]
        return Result(c.name, c.group, "crash", f"exit {p.returncode}: {tail}", dt)
    outcome, detail = classify(c, json.loads(lines[-1]))
    return Result(c.name, c.group, outcome, detail, dt)


def _classify_cli(c: Case, p: subprocess.CompletedProcess, dt: float) -> Result:
    err = [x for x in p.stderr.strip().splitlines() if x.strip()]
    last = err[-1][:300] if err else ""
    if p.returncode < 0:
        return Result(c.name, c.group, "crash", f"signal {-p.returncode}: {last}", dt)
    if any(x.startswith("Traceback") for x in err):
        return Result(c.name, c.group, "traceback", f"exit {p.returncode}: {last}", dt)
    if p.returncode == 0:
        out = (p.stdout.strip().splitlines() or [""])[-1][:200]
        if c.ok_stdout is not None and re.search(c.ok_stdout, p.stdout):
            return Result(c.name, c.group, "correct behaviour", f"exit 0: {out}", dt)
        return Result(c.name, c.group, "silent wrong result", f"exit 0: {out}", dt)
    if not last or "error" not in last.lower():
        return Result(c.name, c.group, "unclear error", f"exit {p.returncode}: {last!r}", dt)
    return Result(c.name, c.group, "clear error", f"exit {p.returncode}: {last}", dt)


def run(
    names: list[str], timeout_s: float = 60.0, fixtures: Path | None = None, progress: bool = True
) -> list[Result]:
    """Run the named cases (each in its own interpreter)."""
    from tqdm import tqdm

    scratch = Path(tempfile.mkdtemp(prefix="affsim-bad-inputs-"))
    try:
        needs = any(
            CASES[n].group in ("checkpoints", "dataset folders", "CLI arguments") for n in names
        )
        if fixtures is None and needs:
            fixtures = prepare_fixtures(scratch / "fixtures")
        fixtures = fixtures or scratch
        out = []
        for n in tqdm(names, desc="bad inputs", disable=not progress):
            out.append(run_case(CASES[n], fixtures, scratch, timeout_s))
        return out
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def report_body(results: list[Result], timeout_s: float) -> str:
    counts = Counter(r.outcome for r in results)
    passed = sum(counts[o] for o in PASS)
    lines = [
        f"{len(results)} bad inputs, each in its own interpreter with a {timeout_s:.0f} s "
        "timeout (a hang or a crash is counted, not fatal).  Clear error: a user-facing "
        "exception type whose message names what the case expects (the field, option or "
        "file); for the CLI a non-zero exit with an `error` line and no traceback.  A "
        "traceback counts as a failure.  Bar: 100% clear error or correct behaviour; 0 "
        "hangs, 0 crashes, 0 silent wrong results.",
        "",
        f"**{passed} of {len(results)} ({passed / max(len(results), 1):.0%}) clear error or "
        f"correct behaviour**; " + ", ".join(f"{o}: {counts[o]}" for o in OUTCOMES) + ".",
        "",
        "| group | inputs | " + " | ".join(OUTCOMES) + " |",
        "|---|---|" + "---|" * len(OUTCOMES),
    ]
    for g in GROUPS:
        rs = [r for r in results if r.group == g]
        if not rs:
            continue
        c = Counter(r.outcome for r in rs)
        lines.append(f"| {g} | {len(rs)} | " + " | ".join(str(c[o]) for o in OUTCOMES) + " |")
    lines.append(
        f"| **all** | {len(results)} | " + " | ".join(str(counts[o]) for o in OUTCOMES) + " |"
    )
    lines += ["", "<details><summary>Every input and what it got</summary>", ""]
    lines += ["| group | input | outcome | what it got |", "|---|---|---|---|"]
    for r in results:
        d = r.detail.replace("|", "\\|").replace("\n", " ")
        lines.append(f"| {r.group} | {r.name} | {r.outcome} | {d} |")
    lines += ["", "</details>"]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    p.add_argument("--timeout", type=float, default=60.0, help="seconds per case")
    p.add_argument("--only", default="", help="comma list of groups (default: all)")
    p.add_argument("--grep", default="", help="only cases whose name contains this")
    p.add_argument("--list", action="store_true", help="list the cases and exit")
    p.add_argument("--no-results", action="store_true", help="do not write RESULTS.md")
    p.add_argument("--json", default="", help="also write every result to this JSON file")
    p.add_argument(
        "--fixtures",
        default="",
        help="folder for the tiny dataset and checkpoint, kept ('' = temporary)",
    )
    p.add_argument("--case", default=None, help=argparse.SUPPRESS)
    p.add_argument("--work", default=None, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.case is not None:
        print(json.dumps(run_child(a.case, Path(a.work))), flush=True)
        return
    groups = [g for g in a.only.split(",") if g]
    names = [
        n
        for n, c in CASES.items()
        if (not groups or c.group in groups) and (not a.grep or a.grep in n)
    ]
    if a.list:
        for n in names:
            print(f"{CASES[n].group}: {n}")
        return
    fixtures = prepare_fixtures(Path(a.fixtures)) if a.fixtures else None
    results = run(names, a.timeout, fixtures)
    for r in results:
        print(json.dumps(asdict(r)))
    body = report_body(results, a.timeout)
    print(body)
    if a.json:
        from affsim.io import write_json

        write_json(a.json, [asdict(r) for r in results])
    if not a.no_results and not groups and not a.grep:
        from affsim.benchmarks.results import update_section

        update_section(
            "bad-inputs",
            "Bad inputs: every one tried, and what it got",
            f"python -m affsim.benchmarks.bad_inputs --timeout {a.timeout:g}",
            body,
        )


if __name__ == "__main__":
    main()
