import numpy as np
import pytest
import trimesh

from affsim.objects import geometry as g
from affsim.objects.surface import bisect_to_size, hidden_mask, visible_surface


def _convex_ok(piece: trimesh.Trimesh) -> bool:
    return piece.is_watertight and piece.volume > 0 and piece.is_convex


def test_box_and_cylinder_pieces_equal_their_surfaces() -> None:
    b = g.box([0.1, 0.2, 0.3], center=[1, 0, 0])
    assert b.mesh.volume == pytest.approx(0.006)
    c = g.cylinder(0.05, [0, 0, 0], [0, 0, 0.2], sections=64)
    assert c.mesh.volume == pytest.approx(np.pi * 0.05**2 * 0.2, rel=0.01)
    assert all(_convex_ok(p) for p in (*b.pieces, *c.pieces))


def test_capsule_spans_its_end_points() -> None:
    c = g.capsule(0.1, (0, 0, 0), (0, 0, 1))
    assert np.allclose(c.mesh.bounds, [[-0.1, -0.1, -0.1], [0.1, 0.1, 1.1]], atol=1e-3)
    d = g.capsule(0.02, (1, 1, 0), (1, 2, 0))
    assert np.allclose(d.mesh.bounds[:, 1], [0.98, 2.02], atol=1e-3)


def test_convex_mesh_has_outward_normals() -> None:
    rng = np.random.default_rng(0)
    m = g.convex_mesh(rng.normal(size=(50, 3)))
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0


def test_lathe_solid_pieces_match_volume() -> None:
    s = g.lathe_solid([[0.03, 0.0], [0.05, 0.05], [0.02, 0.12]], sections=48)
    assert s.mesh.is_watertight
    assert sum(p.volume for p in s.pieces) == pytest.approx(s.mesh.volume, rel=1e-6)


def test_lathe_shell_volume_and_orientation() -> None:
    r, h, t = 0.04, 0.1, 0.004
    s = g.lathe_shell([[r, 0.0], [r, h]], t, bottom=t, sections=64, wedges=32)
    expected = np.pi * (r**2 - (r - t) ** 2) * (h - t) + np.pi * r**2 * t
    assert s.mesh.is_watertight
    assert s.mesh.volume == pytest.approx(expected, rel=0.02)
    assert sum(p.volume for p in s.pieces) == pytest.approx(expected, rel=0.05)
    assert all(_convex_ok(p) for p in s.pieces)
    # Outer wall faces point away from the axis, cavity faces toward it.
    c, n = s.mesh.triangles_center, s.mesh.face_normals
    radial = np.linalg.norm(c[:, :2], axis=1)
    side = np.abs(n[:, 2]) < 0.5
    outward = np.einsum("ij,ij->i", n[:, :2], c[:, :2]) > 0
    assert outward[side & (radial > r - t / 4)].all()
    assert (~outward[side & (radial < r - 3 * t / 4)]).all()


def test_shell_pieces_stay_out_of_the_cavity() -> None:
    s = g.lathe_shell([[0.1, 0.0], [0.1, 0.05]], 0.003, bottom=0.003)
    inner = s.mesh.triangles_center[s.mesh.face_normals[:, 0] * s.mesh.triangles_center[:, 0] < 0]
    probes = inner * 0.97  # just inside the cavity
    probes[:, 2] = 0.03
    assert not hidden_mask(probes, np.zeros_like(probes), s.pieces).any()


def test_tube_is_closed_and_covered() -> None:
    path = g.arc([0, 0, 0], 0.03, 0, np.pi, count=20)
    t = g.tube(path, 0.005)
    assert t.mesh.is_watertight and t.mesh.is_winding_consistent and t.mesh.volume > 0
    bent = g.tube([[0, 0, 0], [0, 0, 0.1], [0.05, 0, 0.15]], 0.005)
    assert bent.mesh.is_winding_consistent and bent.mesh.volume > 0, "outward normals"
    assert len(t.pieces) == 19 and all(_convex_ok(p) for p in t.pieces)
    ring = g.tube(g.arc([0, 0, 0], 0.03, 0, 2 * np.pi, count=24)[:-1], 0.004, closed=True)
    assert ring.mesh.is_watertight and ring.mesh.volume > 0


def test_bad_inputs_raise() -> None:
    with pytest.raises(ValueError, match="positive"):
        g.box([0.1, 0, 0.1])
    with pytest.raises(ValueError, match="increasing z"):
        g.lathe_shell([[0.1, 0.1], [0.1, 0.0]], 0.01)
    with pytest.raises(ValueError, match="two"):
        g.tube([[0, 0, 0]], 0.01)


def test_bisection_keeps_area_and_bounds_edges() -> None:
    tri = np.array([[[0, 0, 0], [1.0, 0, 0], [0, 0.01, 0]]])
    fine = bisect_to_size(tri, 0.05)
    area = (
        0.5
        * np.linalg.norm(np.cross(fine[:, 1] - fine[:, 0], fine[:, 2] - fine[:, 0]), axis=1).sum()
    )
    assert area == pytest.approx(0.005)
    edges = np.linalg.norm(fine - np.roll(fine, 1, axis=1), axis=2)
    assert edges.max() <= 0.05 + 1e-12
    # bisecting a sliver grows ~3x per halving of the edge bound, below uniform 4x splits
    assert len(bisect_to_size(tri, 0.025)) <= 3 * len(fine) < 4 * len(fine)


def test_hidden_faces_under_a_key_are_removed() -> None:
    deck = g.box([0.2, 0.2, 0.02], center=[0, 0, 0.01])
    key = g.box([0.05, 0.05, 0.01], center=[0, 0, 0.025])
    tris, normals, owner = visible_surface([deck.mesh, key.mesh], [*deck.pieces, *key.pieces], 0.01)
    centers = tris.mean(axis=1)
    # no deck face survives under the key, and the key's bottom is gone
    under = (
        (owner == 0)
        & (np.abs(centers[:, 0]) < 0.02)
        & (np.abs(centers[:, 1]) < 0.02)
        & (centers[:, 2] > 0.019)
    )
    assert not under.any()
    assert not ((owner == 1) & (normals[:, 2] < -0.9)).any()
    # the exposed deck top and the key top remain
    area = 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    top = (owner == 0) & (normals[:, 2] > 0.9)
    assert area[top].sum() == pytest.approx(0.2 * 0.2 - 0.05 * 0.05, rel=0.05)
