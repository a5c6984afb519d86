"""The "meshes and sidecars" group: bad meshes, scales, units and label sidecars
given to the importer (``load_labeled_mesh``), and the two-part box mesh the
CLI cases also use."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from affsim.benchmarks.bad_inputs.base import case, must_raise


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
    """The face-level label sidecar of :func:`two_part` (body and handle)."""
    return {
        "format": "affsim-labels-v1",
        "level": "face",
        "parts": [
            {"name": "body", "affordances": ["contain", "wrap_grasp"], "faces": list(range(12))},
            {"name": "handle", "affordances": ["grasp"], "faces": list(range(12, 24))},
        ],
    }


def mesh_file(work: Path, v, f, name: str = "object.ply") -> Path:
    """Write the mesh (vertices ``v``, faces ``f``) to ``work / name``; its path."""
    import trimesh

    path = work / name
    trimesh.Trimesh(v, f, process=False).export(path)
    return path


def _load(mesh: Path, labels: Path, **kw):
    from affsim.importers import load_labeled_mesh

    kw = {"category": "Mug", "units": "m", "collision": "hull", **kw}
    return load_labeled_mesh(mesh, labels, **kw)


def sidecar(work: Path, doc: object, name: str = "object.labels.json") -> Path:
    """Write a label sidecar (``doc`` as JSON, or as is if a string); its path."""
    path = work / name
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


def add_cases() -> None:
    """Add the meshes and sidecars cases to ``CASES``."""

    def good_mesh(work):
        v, f, _ = two_part()
        return mesh_file(work, v, f)

    @case("meshes and sidecars", "mesh file missing", "missing.ply")
    def _(work):
        return must_raise(lambda: _load(work / "missing.ply", sidecar(work, parts_doc())))

    @case("meshes and sidecars", "sidecar file missing", "missing.json")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), work / "missing.json"))

    @case("meshes and sidecars", "mesh file is garbage bytes", "object.ply")
    def _(work):
        path = work / "object.ply"
        path.write_bytes(os.urandom(4096))
        return must_raise(lambda: _load(path, sidecar(work, parts_doc())))

    @case("meshes and sidecars", "mesh file empty", "object.obj")
    def _(work):
        path = work / "object.obj"
        path.write_text("")
        return must_raise(lambda: _load(path, sidecar(work, parts_doc())))

    @case("meshes and sidecars", "unknown mesh extension", "object.xyz")
    def _(work):
        path = work / "object.xyz"
        path.write_text("1 2 3\n")
        return must_raise(lambda: _load(path, sidecar(work, parts_doc())))

    @case("meshes and sidecars", "NaN vertex", "finite|NaN|nan")
    def _(work):
        v, f, _ = two_part()
        v = v.copy()
        v[3] = np.nan
        return must_raise(lambda: _load(mesh_file(work, v, f), sidecar(work, parts_doc())))

    @case("meshes and sidecars", "a single triangle", "face")
    def _(work):
        v = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0.05]], float)
        path = mesh_file(work, v, np.array([[0, 1, 2]]), "tri.obj")
        return must_raise(lambda: _load(path, sidecar(work, {"labels": {"grasp": [1]}})))

    @case("meshes and sidecars", "flat mesh (zero volume)", "flat")
    def _(work):
        v = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0], [0.05, 0.05, 0]], float)
        f = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
        path = mesh_file(work, v, f, "flat.obj")
        return must_raise(lambda: _load(path, sidecar(work, {"labels": {"grasp": [1] * 4}})))

    @case("meshes and sidecars", "mesh 1 km across", "m across")
    def _(work):
        v, f, _ = two_part()
        return must_raise(lambda: _load(mesh_file(work, v * 1e4, f), sidecar(work, parts_doc())))

    @case("meshes and sidecars", "scale nan", "scale")
    def _(work):
        return must_raise(
            lambda: _load(good_mesh(work), sidecar(work, parts_doc()), scale=math.nan)
        )

    @case("meshes and sidecars", "scale -1", "scale")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, parts_doc()), scale=-1.0))

    @case("meshes and sidecars", "units inch", "units")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, parts_doc()), units="inch"))

    @case("meshes and sidecars", "up axis x", "up")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, parts_doc()), up="x"))

    @case("meshes and sidecars", "a new category name (Kettle) is accepted")
    def _(work):
        obj = _load(good_mesh(work), sidecar(work, parts_doc()), category="Kettle")
        ok = obj.category == "Kettle" and obj.part("handle").affordances == {"grasp"}
        return ok, f"category {obj.category!r}, handle {sorted(obj.part('handle').affordances)}"

    @case("meshes and sidecars", "a near-miss category name (Mugs) warns")
    def _(work):
        import warnings

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            obj = _load(good_mesh(work), sidecar(work, parts_doc()), category="Mugs")
        said = [str(w.message) for w in caught if "Mug" in str(w.message)]
        return bool(said), f"category {obj.category!r}; warned: {said[:1]}"

    @case("meshes and sidecars", "sidecar not JSON", "object.labels.json")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, "{not json")))

    @case("meshes and sidecars", "sidecar a JSON list", "object.labels.json")
    def _(work):
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, [1, 2, 3])))

    @case("meshes and sidecars", "sidecar unknown affordance", "valid affordance names")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["affordances"] = ["fly"]
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar face index out of range", "24 faces")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["faces"] = [3, 40]
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar negative face index", "face")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["faces"] = [-1, 12]
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar label count wrong", "20 values")
    def _(work):
        return must_raise(
            lambda: _load(good_mesh(work), sidecar(work, {"labels": {"grasp": [1] * 20}}))
        )

    @case("meshes and sidecars", "sidecar soft label 2.0", "grasp|label|\\[0, 1\\]")
    def _(work):
        return must_raise(
            lambda: _load(good_mesh(work), sidecar(work, {"labels": {"grasp": [2.0] * 24}}))
        )

    @case("meshes and sidecars", "sidecar NaN label", "grasp|label|finite")
    def _(work):
        text = json.dumps({"labels": {"grasp": [0.0] * 23 + [1.0]}}).replace("1.0", "NaN")
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, text)))

    @case("meshes and sidecars", "sidecar unknown level", "level")
    def _(work):
        doc = parts_doc()
        doc["level"] = "edge"
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar faces not integers", "faces|face")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["faces"] = ["a", "b"]
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, doc)))

    @case("meshes and sidecars", "sidecar fractional face indices", "whole-number")
    def _(work):
        doc = parts_doc()
        doc["parts"][1]["faces"] = [12.5, 13]
        return must_raise(lambda: _load(good_mesh(work), sidecar(work, doc)))

    @case("meshes and sidecars", "npz sidecar object dtype", "dtype=str")
    def _(work):
        v, f, part = two_part()
        names = np.array(["body", "handle"], dtype=object)
        path = work / "object.npz"
        np.savez(path, part_ids=part, part_names=names, part_affordances=names)
        return must_raise(lambda: _load(mesh_file(work, v, f), path))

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
        return must_raise(lambda: _load(mesh_file(work, v, f), path))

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
        return must_raise(lambda: _load(mesh_file(work, v, f), path))

    @case("meshes and sidecars", "valid mesh and sidecar (control)")
    def _(work):
        obj = _load(good_mesh(work), sidecar(work, parts_doc()))
        ok = set(obj.part_names) == {"body", "handle"} and obj.part("handle").affordances == {
            "grasp"
        }
        return ok, f"parts {obj.part_names}"
