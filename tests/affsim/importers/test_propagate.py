"""Label spreading over shared edges."""

from __future__ import annotations

import numpy as np
import trimesh

from affsim.importers.propagate import dissolve_small_parts, fill_across_edges


def _strip(count: int) -> trimesh.Trimesh:
    """A flat strip of 2 * count unit-area triangles, each sharing edges with the next."""
    x = np.arange(count + 1, dtype=float)
    verts = np.concatenate(
        [np.c_[x, np.zeros_like(x), np.zeros_like(x)], np.c_[x, np.ones_like(x), np.zeros_like(x)]]
    )
    n = count + 1
    faces = [[i, i + 1, n + i + 1] for i in range(count)] + [
        [i, n + i + 1, n + i] for i in range(count)
    ]
    order = np.argsort([min(f[0], f[2] - n) + 0.5 * (k >= count) for k, f in enumerate(faces)])
    return trimesh.Trimesh(verts, np.array(faces)[order], process=False)


def test_fill_reaches_every_connected_face() -> None:
    mesh = _strip(10)
    scores = np.zeros((20, 1))
    known = np.zeros(20, dtype=bool)
    scores[0], known[0] = 1.0, True
    scores[19], known[19] = 0.0, True
    reached = fill_across_edges(mesh, scores, known)
    assert reached.all()
    assert scores[1, 0] == 1.0 and scores[18, 0] == 0.0


def test_rare_seam_sets_dissolve_but_isolated_pieces_stay() -> None:
    strip = _strip(50)  # 100 faces
    island = trimesh.creation.box([0.01, 0.01, 0.01])  # tiny separate piece
    mesh = trimesh.util.concatenate([strip, island])
    labels = np.zeros((len(mesh.faces), 18), dtype=bool)
    labels[:50, 0] = True  # grasp on half the strip
    labels[50:100, 1] = True  # contain on the other half
    labels[49, 1] = True  # a one-face "grasp+contain" seam artefact
    labels[100:, 2] = True  # the island: its own, tiny, affordance
    out = dissolve_small_parts(mesh, labels, 0.01)
    assert not (out[:100, 0] & out[:100, 1]).any()
    assert out[100:, 2].all() and not out[100:, :2].any()
