"""Importer limits: memory of the hull helpers and CoACD's face budget and effort."""

from __future__ import annotations

import tracemalloc

import coacd
import numpy as np
import pytest
import trimesh

from affsim.importers import CoacdConfig
from affsim.importers import coacd_cache as cc
from affsim.importers.hulls import is_flat, principal_axes, safe_hull


def _sphere_points(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    p = rng.normal(size=(n, 3))
    return 0.1 * p / np.linalg.norm(p, axis=1, keepdims=True)


def test_hull_helpers_never_build_an_n_by_n_matrix(monkeypatch) -> None:
    real = np.linalg.svd

    def thin_only(a, full_matrices=True, **kwargs):
        assert not full_matrices, f"full SVD of a {np.shape(a)} array builds an N x N matrix"
        return real(a, full_matrices=full_matrices, **kwargs)

    monkeypatch.setattr(np.linalg, "svd", thin_only)
    pts = _sphere_points(20_000)
    tracemalloc.start()
    try:
        assert not is_flat(pts, 1e-3)
        hull = safe_hull(pts, 1e-3)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert hull.is_watertight and hull.volume > 0
    # A full SVD would ask for 20k x 20k float64 = 3.2 GB.
    assert peak < 50e6


def test_principal_axes_of_one_or_two_points_are_three_axes() -> None:
    for pts in (np.zeros((1, 3)), np.array([[0.0, 0, 0], [0.1, 0, 0]])):
        axes = principal_axes(pts - pts.mean(axis=0))
        assert axes.shape == (3, 3)
        assert np.allclose(axes @ axes.T, np.eye(3))
    # A single point still gives a slab with volume.
    assert safe_hull(np.zeros((1, 3)), 1e-3).volume > 0


def test_coacd_refuses_a_mesh_over_its_face_budget_without_a_simplifier(
    monkeypatch, tmp_path
) -> None:
    def never(*args, **kwargs):
        raise AssertionError("CoACD ran on a mesh over its face budget")

    monkeypatch.setattr(coacd, "run_coacd", never)

    def no_simplifier(self, *args, **kwargs):
        raise ModuleNotFoundError("No module named 'fast_simplification'")

    monkeypatch.setattr(trimesh.Trimesh, "simplify_quadric_decimation", no_simplifier)
    sphere = trimesh.creation.icosphere(subdivisions=3)  # 1280 faces
    config = CoacdConfig(max_faces=500)
    with pytest.raises(ValueError, match=r"1280 faces.*max_faces=500.*simplify_quadric_decimation"):
        cc.decompose(sphere.vertices, sphere.faces, config, tmp_path)
    assert cc.DEFAULT_COACD.max_faces == cc.MAX_FACES == 20_000


def test_coacd_cuts_the_simplified_mesh_when_a_simplifier_exists(monkeypatch, tmp_path) -> None:
    small = trimesh.creation.icosphere(subdivisions=1)  # 80 faces
    seen = []

    def fake_simplify(self, face_count=None, **kwargs):
        seen.append(face_count)
        return small

    def fake_coacd(mesh, **kwargs):
        seen.append(len(mesh.indices))
        return [(np.asarray(small.vertices), np.asarray(small.faces))]

    monkeypatch.setattr(trimesh.Trimesh, "simplify_quadric_decimation", fake_simplify)
    monkeypatch.setattr(coacd, "run_coacd", fake_coacd)
    sphere = trimesh.creation.icosphere(subdivisions=3)
    # In this process (timeout_s=None), where the monkeypatched coacd is.
    config = CoacdConfig(max_faces=500, timeout_s=None)
    (piece,) = cc.decompose(sphere.vertices, sphere.faces, config, tmp_path)
    assert seen == [500, 80] and piece.volume > 0


def test_coacd_effort_settings_are_bounded() -> None:
    for kwargs in (
        {"mcts_iterations": 10**6},
        {"preprocess_resolution": 10_000},
        {"resolution": 10**7},
        {"max_faces": 2},
        {"mcts_iterations": True},
        {"timeout_s": 0},
        {"timeout_s": float("inf")},
    ):
        with pytest.raises(ValueError, match=next(iter(kwargs))):
            CoacdConfig(**kwargs)


def test_a_part_over_the_budget_is_simplified_by_the_installed_simplifier() -> None:
    # fast-simplification is a dependency: an 82k-face sphere (CoACD did not
    # finish on it in minutes) reaches CoACD at the budget, still closed.
    sphere = trimesh.creation.icosphere(subdivisions=6)  # 81,920 faces
    v, f = cc.within_budget(sphere.vertices, sphere.faces, CoacdConfig())
    assert len(sphere.faces) == 81_920 and len(f) <= cc.MAX_FACES
    small = trimesh.Trimesh(v, f)
    assert small.is_watertight and abs(small.volume - sphere.volume) < 0.01 * sphere.volume
