"""Tiny meshes for the importer tests, built in memory."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh


def _box(extents, centre) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (8, 3) and outward faces (12, 3) of an axis-aligned box."""
    b = trimesh.creation.box(extents=extents)
    return np.asarray(b.vertices) + np.asarray(centre, float), np.asarray(b.faces)


@pytest.fixture
def two_part() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A mug-like box body and a box handle in one mesh, metres, z up.

    Returns vertices (16, 3), faces (24, 3) and the part of each face
    (0: body, faces 0-11; 1: handle, faces 12-23).  The object spans
    x in [0.10, 0.21], y in [0.20, 0.28], z in [0.05, 0.15]: off-centre and
    off the floor, so placement has work to do.
    """
    bv, bf = _box([0.08, 0.08, 0.10], [0.14, 0.24, 0.10])
    hv, hf = _box([0.03, 0.02, 0.06], [0.195, 0.24, 0.10])
    vertices = np.concatenate([bv, hv])
    faces = np.concatenate([bf, hf + len(bv)])
    part = np.repeat([0, 1], 12)
    return vertices, faces, part


@pytest.fixture
def l_shape() -> trimesh.Trimesh:
    """A closed, non-convex L-shaped slab (two boxes fused), 320 faces."""
    arm, width, height = 0.1, 0.03, 0.02
    poly = np.array(
        [[0, 0], [arm, 0], [arm, width], [width, width], [width, arm], [0, arm]], dtype=float
    )
    n = len(poly)
    verts = np.concatenate([np.c_[poly, np.zeros(n)], np.c_[poly, np.full(n, height)]])
    caps = [[0, 1, 2], [0, 2, 3], [0, 3, 5], [3, 4, 5]]
    faces = [c[::-1] for c in caps] + [[i + n for i in c] for c in caps]
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, j, j + n], [i, j + n, i + n]]
    mesh = trimesh.Trimesh(verts, np.array(faces), process=False)
    # Subdivide past the 50-face shortcut so the part really goes through CoACD.
    return mesh.subdivide().subdivide()


@pytest.fixture
def parts_doc(two_part) -> dict:
    """A parts-format JSON sidecar for the two_part mesh."""
    part = two_part[2]
    return {
        "format": "affsim-labels-v1",
        "level": "face",
        "parts": [
            {
                "name": "body",
                "affordances": ["contain", "wrap_grasp"],
                "faces": np.flatnonzero(part == 0).tolist(),
            },
            {
                "name": "handle",
                "affordances": ["grasp"],
                "faces": np.flatnonzero(part == 1).tolist(),
            },
        ],
    }


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    """Keep every test's CoACD cache out of the user's ~/.cache."""
    monkeypatch.setenv("AFFSIM_CACHE_DIR", str(tmp_path / "coacd-cache"))
