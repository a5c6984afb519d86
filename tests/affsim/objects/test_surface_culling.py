"""The fast hidden-face culling (sorted probes, blocked plane tests, one pass for
every part) against the plain definition: a face is hidden when the probe just
outside it lies deeper than ``depth`` behind every plane of some convex piece."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.benchmarks.culling import plain_visible_surface
from affsim.objects import make_object
from affsim.objects.labeled import SURFACE_EDGE_FRACTION
from affsim.objects.surface import bisect_to_size, hidden_mask, visible_surface


@pytest.mark.parametrize(
    ("category", "seed"),
    [("Keyboard", 3), ("Mug", 5), ("Chair", 1), ("Bag", 2), ("Microwave", 4), ("Scissors", 0)],
)
def test_visible_surface_is_the_plain_definition(category: str, seed: int) -> None:
    obj = make_object(category, seed)
    meshes = [p.mesh for p in obj.parts]
    pieces = [q for p in obj.parts for q in p.pieces]
    max_edge = SURFACE_EDGE_FRACTION * float(np.linalg.norm(obj.extents))
    fast = visible_surface(meshes, pieces, max_edge)
    plain = plain_visible_surface(meshes, pieces, max_edge)
    assert all(np.array_equal(a, b) for a, b in zip(fast, plain, strict=True))
    # and the culling removes something: joints between parts are hidden faces
    total = sum(len(bisect_to_size(m.triangles, max_edge)) for m in meshes)
    assert len(fast[0]) < total


def test_a_probe_inside_a_cube_is_hidden_one_outside_is_not() -> None:
    import trimesh

    cube = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    centers = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.049], [0.0, 0.0, 0.2]])
    up = np.tile([0.0, 0.0, 1.0], (3, 1))
    # the second probe ends 0.05 m: at the face, not deeper than DEPTH inside
    assert hidden_mask(centers, up, [cube]).tolist() == [True, False, False]
    assert hidden_mask(np.zeros((0, 3)), np.zeros((0, 3)), [cube]).shape == (0,)
