"""Mesh repair keeps face labels aligned with their faces."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from affsim.importers import load_labeled_mesh
from affsim.importers.repair import repair_mesh


def _broken(two_part):
    """The two-part mesh as a shuffled triangle soup with classic defects.

    Returns vertices, faces and the part of each face (0 body, 1 handle).
    """
    v, f, part = two_part
    order = np.random.default_rng(0).permutation(len(f))
    f, part = f[order], part[order]
    # Triangle soup: three private vertices per face (STL-style duplicates).
    soup_v = v[f].reshape(-1, 3)
    soup_f = np.arange(len(soup_v)).reshape(-1, 3)
    # Flip the first handle face.
    flip = int(np.flatnonzero(part == 1)[0])
    soup_f[flip] = soup_f[flip][::-1]
    # A degenerate face (repeated corner) and a duplicate of face 0, labelled
    # with the opposite part so a misaligned repair would show.
    extra_f = np.array([[0, 0, 1], soup_f[0]])
    extra_part = np.array([1 - part[0], 1 - part[0]])
    faces = np.concatenate([soup_f[:7], extra_f[:1], soup_f[7:], extra_f[1:]])
    labels = np.concatenate([part[:7], extra_part[:1], part[7:], extra_part[1:]])
    # An unused vertex far away: must not stretch the bounding box.
    vertices = np.concatenate([soup_v, [[5.0, 5.0, 5.0]]])
    return vertices, faces, labels, flip


def test_repair_tracks_faces(two_part) -> None:
    vertices, faces, _, _ = _broken(two_part)
    fixed = repair_mesh(vertices, faces)
    assert len(fixed.faces) == 24
    assert fixed.dropped_degenerate == 1 and fixed.dropped_duplicate == 1
    assert fixed.merged_vertices == 24 * 3 - 16
    assert len(fixed.vertices) == 16
    assert fixed.flipped >= 1
    # Each kept face is the original face it claims to be (same corner positions).
    for new, old in zip(fixed.faces, fixed.face_index, strict=True):
        a = np.sort(fixed.vertices[new], axis=0)
        b = np.sort(vertices[faces[old]], axis=0)
        assert np.allclose(a, b)
    mesh = trimesh.Trimesh(fixed.vertices, fixed.faces, process=False)
    assert mesh.is_winding_consistent
    for comp in mesh.split(only_watertight=False):
        assert comp.is_watertight and comp.volume > 0


def test_labels_survive_repair_through_the_importer(tmp_path, two_part) -> None:
    vertices, faces, labels, _ = _broken(two_part)
    path = tmp_path / "broken.ply"
    trimesh.Trimesh(vertices, faces, process=False).export(path)
    sidecar = tmp_path / "broken.labels.json"
    sidecar.write_text(
        json.dumps(
            {
                "level": "face",
                "count": len(faces),
                "parts": [
                    {
                        "name": "body",
                        "affordances": ["contain"],
                        "faces": np.flatnonzero(labels == 0).tolist(),
                    },
                    {
                        "name": "handle",
                        "affordances": ["grasp"],
                        "faces": np.flatnonzero(labels == 1).tolist(),
                    },
                ],
            }
        )
    )
    obj = load_labeled_mesh(path, sidecar, category="Mug", units="m", collision="hull")
    handle, body = obj.part("handle").mesh, obj.part("body").mesh
    assert len(handle.faces) == 12 and len(body.faces) == 12
    assert handle.extents == pytest.approx([0.03, 0.02, 0.06], rel=1e-6)
    assert body.extents == pytest.approx([0.08, 0.08, 0.10], rel=1e-6)
    assert handle.is_watertight and handle.volume > 0 and body.volume > 0
    assert obj.extents == pytest.approx([0.11, 0.08, 0.10], rel=1e-6)  # stray vertex gone
    assert obj.params["dropped_degenerate_faces"] == 1
    assert obj.params["dropped_duplicate_faces"] == 1
    assert obj.params["flipped_faces"] >= 1


def test_repair_rejects_out_of_range_indices() -> None:
    with pytest.raises(ValueError, match="3 vertices; the file is corrupt"):
        repair_mesh(np.zeros((3, 3)), np.array([[0, 1, 5]]))
