"""load_labeled_mesh: formats, sidecars, units, up axis and placement."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from affsim.importers import load_labeled_mesh
from affsim.importers.placement import resolve_units


def _write_mesh(tmp_path, vertices, faces, ext: str):
    path = tmp_path / f"object.{ext}"
    trimesh.Trimesh(vertices, faces, process=False).export(path)
    return path


def _check_mug_like(obj, height: float = 0.10) -> None:
    assert obj.category == "Mug"
    assert set(obj.part_names) == {"body", "handle"}
    assert obj.part("handle").affordances == {"grasp"}
    assert obj.part("body").affordances == {"contain", "wrap_grasp"}
    assert len(obj.part("handle").mesh.faces) == 12
    lo, hi = obj.bounds
    assert lo[2] == pytest.approx(0.0, abs=1e-9)
    assert hi[2] == pytest.approx(height, rel=1e-6)
    assert (lo[:2] + hi[:2]) == pytest.approx([0.0, 0.0], abs=1e-9)
    assert obj.extents == pytest.approx([0.11, 0.08, 0.10], rel=1e-6)
    # The handle sticks out along +x, as in the file.
    assert obj.part("handle").mesh.bounds[0][0] > 0.0


@pytest.mark.parametrize("ext", ["obj", "ply", "stl", "off", "glb"])
def test_json_parts_sidecar_in_every_format(tmp_path, two_part, parts_doc, ext) -> None:
    v, f, _ = two_part
    mesh_path = _write_mesh(tmp_path, v, f, ext)
    labels = tmp_path / "object.labels.json"
    labels.write_text(json.dumps(parts_doc))
    obj = load_labeled_mesh(mesh_path, labels, category="mug", units="m", collision="hull")
    _check_mug_like(obj)
    assert obj.params["units"] == "m"
    pts = obj.sample_points(500, np.random.default_rng(0))
    assert pts.mask("grasp").any() and pts.mask("contain").any()


def test_npz_sidecar(tmp_path, two_part) -> None:
    v, f, part = two_part
    mesh_path = _write_mesh(tmp_path, v, f, "ply")
    labels = tmp_path / "object.npz"
    np.savez(
        labels,
        part_ids=part,
        part_names=np.array(["body", "handle"]),
        part_affordances=np.array(["contain|wrap_grasp", "grasp"]),
        part_materials=np.array(["", "plastic"]),
    )
    obj = load_labeled_mesh(mesh_path, labels, category="Mug", units="m", collision="hull")
    _check_mug_like(obj)
    assert obj.part("handle").material == "plastic"
    assert obj.part("body").material == "ceramic"  # the Mug default


def test_npz_object_arrays_are_refused_with_the_fix(tmp_path, two_part) -> None:
    v, f, part = two_part
    mesh_path = _write_mesh(tmp_path, v, f, "ply")
    labels = tmp_path / "object.npz"
    names = np.array(["body", "handle"], dtype=object)
    np.savez(labels, part_ids=part, part_names=names, part_affordances=names)
    with pytest.raises(ValueError, match=r"dtype=str"):
        load_labeled_mesh(mesh_path, labels, category="Mug", units="m", collision="hull")


def test_per_affordance_labels_with_file_keys_and_soft_values(tmp_path, two_part) -> None:
    v, f, part = two_part
    mesh_path = _write_mesh(tmp_path, v, f, "obj")
    handle = (part == 1).astype(float)
    doc = {
        "level": "face",
        "labels": {"grasp": (0.9 * handle).tolist(), "wrap_grasp": (0.7 * (1 - handle)).tolist()},
    }
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps(doc))
    obj = load_labeled_mesh(mesh_path, labels, category="Mug", units="m", collision="hull")
    assert set(obj.part_names) == {"grasp", "wrap_grasp"}
    assert obj.part("grasp").affordances == {"grasp"}
    assert len(obj.part("grasp").mesh.faces) == 12


def test_vertex_labels_by_majority_vote(tmp_path, two_part) -> None:
    v, f, _ = two_part
    mesh_path = _write_mesh(tmp_path, v, f, "ply")
    doc = {
        "level": "vertex",
        "parts": [{"name": "handle", "affordances": ["grab"], "vertices": list(range(8, 16))}],
    }
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="valid affordance names are"):
        load_labeled_mesh(mesh_path, labels, category="Mug", units="m", collision="hull")
    doc["parts"][0]["affordances"] = ["grasp"]
    labels.write_text(json.dumps(doc))
    obj = load_labeled_mesh(mesh_path, labels, category="Mug", units="m", collision="hull")
    assert obj.part_names == ("handle", "unlabeled")
    assert len(obj.part("handle").mesh.faces) == 12
    assert obj.part("unlabeled").affordances == frozenset()


def test_sidecar_count_mismatch_names_both_counts(tmp_path, two_part) -> None:
    v, f, part = two_part
    mesh_path = _write_mesh(tmp_path, v, f, "ply")
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps({"labels": {"grasp": [1] * 20}}))
    with pytest.raises(ValueError, match=r"20 values at level 'face'.*24 faces and 16 vertices"):
        load_labeled_mesh(mesh_path, labels, category="Mug", units="m", collision="hull")
    npz = tmp_path / "labels.npz"
    np.savez(
        npz,
        part_ids=part[:-1],
        part_names=np.array(["a", "b"]),
        part_affordances=np.array(["", ""]),
    )
    with pytest.raises(ValueError, match=r"23 values.*24 faces"):
        load_labeled_mesh(mesh_path, npz, category="Mug", units="m", collision="hull")
    labels.write_text(json.dumps({"parts": [{"name": "a", "faces": [3, 40]}]}))
    with pytest.raises(ValueError, match=r"3\.\.40 but the mesh has 24 faces"):
        load_labeled_mesh(mesh_path, labels, category="Mug", units="m", collision="hull")


def test_millimetre_mesh_is_converted(tmp_path, two_part, parts_doc) -> None:
    v, f, _ = two_part
    mesh_path = _write_mesh(tmp_path, 1000.0 * v, f, "stl")
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps(parts_doc))
    auto = load_labeled_mesh(mesh_path, labels, category="Mug", units="auto", collision="hull")
    explicit = load_labeled_mesh(mesh_path, labels, category="Mug", units="mm", collision="hull")
    for obj in (auto, explicit):
        _check_mug_like(obj)
        assert obj.params["units"] == "mm"
    half = load_labeled_mesh(
        mesh_path, labels, category="Mug", units="mm", scale=0.5, collision="hull"
    )
    assert half.extents == pytest.approx([0.055, 0.04, 0.05], rel=1e-6)


def test_auto_units_rule() -> None:
    assert resolve_units(0.1, "auto", "Mug") == ("m", 1.0)
    assert resolve_units(10.0, "auto", "Mug") == ("cm", 0.01)
    assert resolve_units(100.0, "auto", "Mug") == ("mm", 0.001)
    assert resolve_units(2.0, "auto", "Bed") == ("m", 1.0)
    assert resolve_units(200.0, "auto", "Bed") == ("cm", 0.01)
    assert resolve_units(2000.0, "auto", "Bed") == ("mm", 0.001)
    unit, factor = resolve_units(1.0, "fit", "Mug")
    assert unit == "fit" and factor == pytest.approx(0.1)


def test_y_up_mesh_is_rotated_to_z_up(tmp_path, two_part, parts_doc) -> None:
    v, f, _ = two_part
    # A z-up object written y-up: (x, y, z) -> (x, z, -y).
    y_up = np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1)
    mesh_path = _write_mesh(tmp_path, y_up, f, "obj")
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps(parts_doc))
    obj = load_labeled_mesh(mesh_path, labels, category="Mug", units="m", up="y", collision="hull")
    _check_mug_like(obj)
    for part in obj.parts:
        assert part.mesh.volume > 0  # a proper rotation keeps the outward winding


def test_bad_arguments_say_what_is_allowed(tmp_path, two_part, parts_doc) -> None:
    v, f, _ = two_part
    mesh_path = _write_mesh(tmp_path, v, f, "ply")
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps(parts_doc))
    with pytest.raises(ValueError, match="units must be one of"):
        load_labeled_mesh(mesh_path, labels, category="Mug", units="inch")
    with pytest.raises(ValueError, match="up must be 'z' or 'y'"):
        load_labeled_mesh(mesh_path, labels, category="Mug", up="x")
    # Any plain name is a category (issue 15); a name that is not one is refused.
    with pytest.raises(ValueError, match="or a new name of"):
        load_labeled_mesh(mesh_path, labels, category="Tea/pot!")
    with pytest.raises(ValueError, match="collision must be"):
        load_labeled_mesh(mesh_path, labels, category="Mug", collision="boxes")
    with pytest.raises(FileNotFoundError):
        load_labeled_mesh(tmp_path / "missing.obj", labels, category="Mug")
