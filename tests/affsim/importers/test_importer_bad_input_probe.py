"""Bad mesh and sidecar files found by the bad-input probe: each a ValueError naming the file."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import trimesh

from affsim.importers import load_labeled_mesh


def _mesh(tmp_path, two_part):
    v, f, _ = two_part
    path = tmp_path / "object.ply"
    trimesh.Trimesh(v, f, process=False).export(path)
    return path


def _load(mesh, labels):
    return load_labeled_mesh(mesh, labels, category="Mug", units="m", collision="hull")


def test_a_mesh_file_of_garbage_names_the_file(tmp_path, parts_doc) -> None:
    path = tmp_path / "object.ply"
    path.write_bytes(os.urandom(4096))  # trimesh: "Not a ply file!" without the path
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps(parts_doc))
    with pytest.raises(ValueError, match=r"object\.ply"):
        _load(path, labels)


@pytest.mark.parametrize(
    "text", ["{not json", "\udcff".encode("utf-8", "surrogatepass").decode("latin-1")]
)
def test_a_sidecar_that_is_not_json_names_the_file(tmp_path, two_part, text) -> None:
    labels = tmp_path / "object.labels.json"
    labels.write_bytes(text.encode("latin-1"))
    with pytest.raises(ValueError, match=r"object\.labels\.json.*JSON"):
        _load(_mesh(tmp_path, two_part), labels)


@pytest.mark.parametrize("faces", [["a", "b"], [12.5, 13], [True, False], [[12, 13], [14]]])
def test_part_indices_must_be_whole_numbers(tmp_path, two_part, parts_doc, faces) -> None:
    # [12.5, 13] was silently truncated to faces 12 and 13.
    parts_doc["parts"][1]["faces"] = faces
    labels = tmp_path / "object.labels.json"
    labels.write_text(json.dumps(parts_doc))
    with pytest.raises(ValueError, match=r"object\.labels\.json part 1 \('handle'\).*faces"):
        _load(_mesh(tmp_path, two_part), labels)


def test_label_values_must_be_numbers(tmp_path, two_part) -> None:
    labels = tmp_path / "object.labels.json"
    labels.write_text(json.dumps({"labels": {"grasp": ["x"] * 24}}))
    with pytest.raises(ValueError, match=r"object\.labels\.json.*grasp"):
        _load(_mesh(tmp_path, two_part), labels)


def test_a_truncated_npz_sidecar_names_the_file(tmp_path, two_part) -> None:
    part = two_part[2]
    path = tmp_path / "object.npz"
    np.savez(
        path,
        part_ids=part,
        part_names=np.array(["body", "handle"]),
        part_affordances=np.array(["contain", "grasp"]),
    )
    path.write_bytes(path.read_bytes()[:100])  # zipfile.BadZipFile before
    with pytest.raises(ValueError, match=r"object\.npz"):
        _load(_mesh(tmp_path, two_part), path)
