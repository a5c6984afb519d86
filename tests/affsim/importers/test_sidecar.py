"""Sidecar parsing details: majority vote, part naming, format errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from affsim.importers.sidecar import parts_from_label_matrix, read_sidecar, vertex_to_face


def test_vertex_majority_vote() -> None:
    faces = np.arange(18).reshape(6, 3)
    #                  two 0s      two 1s     0,1,0     all differ   two unlabelled  -1,0,1
    vertex_part = np.array([0, 0, 1, 0, 1, 1, 0, 1, 0, 2, 1, 0, -1, -1, 0, -1, 0, 1])
    assert vertex_to_face(vertex_part, faces, 3).tolist() == [0, 1, 0, 0, -1, 0]


def test_parts_from_label_matrix_names_and_order() -> None:
    labels = np.zeros((4, 18), dtype=bool)
    labels[1, [1, 7]] = True  # contain + wrap_grasp
    labels[2, 0] = True  # grasp
    labels[3, [1, 7]] = True
    parts = parts_from_label_matrix(labels)
    assert parts.names == ("unlabeled", "contain+wrap_grasp", "grasp")
    assert parts.face_part.tolist() == [0, 1, 2, 1]
    assert parts.affordances[1] == {"contain", "wrap_grasp"}


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"format": "v0", "labels": {"grasp": [1, 0]}}, 'unknown "format"'),
        ({"level": "edge", "labels": {"grasp": [1, 0]}}, "must be 'face' or 'vertex'"),
        ({"labels": {"grasp": [1, 0]}, "parts": []}, "exactly one of"),
        ({"labels": {"grasp": [1, 0], "grab": [0, 1]}}, "valid affordance names"),
        ({"labels": {"open": [1, 0], "openable": [0, 1]}}, "both mean 'open'"),
        ({"labels": {"grasp": [1, 2]}}, r"0/1 or in \[0, 1\]"),
        (
            {"parts": [{"name": "a", "faces": [0]}, {"name": "b", "faces": [0]}]},
            "already in part 'a'",
        ),
        ({"parts": [{"name": "a", "faces": [0]}, {"name": "a", "faces": [1]}]}, "used twice"),
        ({"level": "vertex", "parts": [{"name": "a", "faces": [0]}]}, "lists its 'vertices'"),
        ({"count": 7, "parts": [{"name": "a", "faces": [0]}]}, "7 values at level 'face'"),
    ],
)
def test_json_errors_name_the_problem(tmp_path, doc, message) -> None:
    path = tmp_path / "labels.json"
    path.write_text(json.dumps(doc))
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    with pytest.raises(ValueError, match=message):
        read_sidecar(path, faces, 4)


def test_unknown_sidecar_suffix(tmp_path) -> None:
    path = tmp_path / "labels.txt"
    path.write_text("grasp")
    with pytest.raises(ValueError, match=r"\.json or \.npz"):
        read_sidecar(path, np.zeros((1, 3), dtype=int), 3)
