"""Implausible meshes are refused at import: absurd sizes, too few faces, no volume."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from affsim.importers import load_labeled_mesh
from affsim.importers.build import build_object
from affsim.importers.sidecar import FaceLabels


def _labels(n_faces: int) -> FaceLabels:
    return FaceLabels(np.zeros(n_faces, np.int64), ("body",), (frozenset({"grasp"}),), (None,))


def test_implausible_sizes_are_refused_naming_extent_and_fix() -> None:
    box = trimesh.creation.box(extents=[0.08, 0.08, 0.1])
    v, f = np.asarray(box.vertices), np.asarray(box.faces)
    with pytest.raises(ValueError, match=r"(?s)m across.*units='auto'.*scale=.*5 mm to 5 m"):
        build_object(v * 1e30, f, _labels(12), category="Mug", collision="hull")
    with pytest.raises(ValueError, match=r"(?s)0.0001 m across.*units='m'"):
        build_object(v * 1e-3, f, _labels(12), category="Mug", units="m", collision="hull")
    with pytest.raises(ValueError, match="scale=100"):
        build_object(v, f, _labels(12), category="Mug", units="m", scale=100, collision="hull")
    # The fixes the message names work.
    fit = build_object(v * 1e30, f, _labels(12), category="Mug", units="fit", collision="hull")
    assert np.isclose(np.ptp(fit.parts[0].mesh.vertices, axis=0).max(), 0.1)


def test_degenerate_meshes_are_refused_at_import(tmp_path) -> None:
    tri = trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], [[0, 1, 2]], process=False)
    path = tmp_path / "tri.obj"
    tri.export(path)
    labels = tmp_path / "tri.labels.json"
    labels.write_text(json.dumps({"labels": {"grasp": [1]}}))
    with pytest.raises(ValueError, match=r"1 face\(s\) after repair.*at least 4"):
        load_labeled_mesh(path, labels, category="Mug", units="m", collision="hull")
    flat = trimesh.Trimesh(
        [[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0], [0.05, 0.05, 0]],
        [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
        process=False,
    )
    with pytest.raises(ValueError, match="flat"):
        build_object(flat.vertices, flat.faces, _labels(4), category="Mug", units="m")
