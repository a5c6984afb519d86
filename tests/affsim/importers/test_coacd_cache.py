"""CoACD pieces: run once, then read from the on-disk cache."""

from __future__ import annotations

import json
import time
from dataclasses import replace

import coacd
import numpy as np
import pytest
import trimesh

from affsim.importers import CoacdConfig, convex_pieces, load_labeled_mesh
from affsim.importers import coacd_cache as cc
from affsim.io import CACHE_ENV, OLD_CACHE_ENV

# Fast settings for a tiny mesh: a few pieces, a short tree search; in this
# process (timeout_s=None), so that the spies below see CoACD's calls.
FAST = CoacdConfig(max_convex_hull=4, mcts_iterations=30, resolution=500, timeout_s=None)


@pytest.fixture
def counted(monkeypatch):
    """Count calls of coacd.run_coacd (the real one still runs)."""
    calls = []
    real = coacd.run_coacd

    def spy(*args, **kwargs):
        calls.append(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(coacd, "run_coacd", spy)
    return calls


def test_l_shape_runs_coacd_once_then_hits_the_cache(
    tmp_path, l_shape, counted, monkeypatch
) -> None:
    t0 = time.perf_counter()
    first = convex_pieces(l_shape, FAST, tmp_path)
    t1 = time.perf_counter()
    assert len(counted) == 1 and counted[0]["max_convex_hull"] == 4
    assert counted[0]["preprocess_mode"] == "auto"  # closed: CoACD's own choice
    assert 2 <= len(first) <= 4
    assert all(p.is_watertight and p.volume > 0 for p in first)
    # The pieces fill the L, not its convex hull (which would add a 0.07^2 square).
    assert sum(p.volume for p in first) < 1.25 * l_shape.volume
    assert len(list(tmp_path.glob("*.npz"))) == 1

    def refuse(*args, **kwargs):
        raise AssertionError("CoACD ran although the decomposition is cached")

    monkeypatch.setattr(coacd, "run_coacd", refuse)
    t2 = time.perf_counter()
    second = convex_pieces(l_shape, FAST, tmp_path)
    t3 = time.perf_counter()
    assert len(second) == len(first)
    for a, b in zip(first, second, strict=True):
        assert np.allclose(np.sort(a.vertices, axis=0), np.sort(b.vertices, axis=0))
    assert t3 - t2 < 0.5 * (t1 - t0)


def test_open_parts_skip_manifold_remeshing(tmp_path, l_shape, monkeypatch) -> None:
    # Drop the top cap: an open surface, like any part cut out of a larger mesh.
    top = l_shape.triangles_center[:, 2] > 0.0199
    open_l = l_shape.submesh([np.flatnonzero(~top)], append=True)
    assert not open_l.is_watertight
    modes = []

    def fake(mesh, **kwargs):
        # CoACD on an open surface takes ~40 s even without remeshing; only
        # the mode it is asked to use matters here.
        modes.append(kwargs["preprocess_mode"])
        hull = trimesh.Trimesh(mesh.vertices, mesh.indices).convex_hull
        return [[np.asarray(hull.vertices), np.asarray(hull.faces)]]

    monkeypatch.setattr(coacd, "run_coacd", fake)
    convex_pieces(open_l, FAST, tmp_path)
    convex_pieces(l_shape, FAST, tmp_path)
    assert modes == ["off", "auto"]
    remesh = replace(FAST, open_preprocess="on")
    convex_pieces(open_l, remesh, tmp_path)
    assert modes[-1] == "on"


def test_key_changes_with_mesh_and_settings(l_shape) -> None:
    v, f = l_shape.vertices, l_shape.faces
    base = cc.cache_key(v, f, FAST)
    assert base == cc.cache_key(v.copy(), f.copy(), FAST)
    assert base != cc.cache_key(v * 1.01, f, FAST)
    assert base != cc.cache_key(v, f[::-1], FAST)
    assert base != cc.cache_key(
        v, f, CoacdConfig(max_convex_hull=5, mcts_iterations=30, resolution=500)
    )
    # Settings that only decide whether CoACD runs do not change its result.
    same = CoacdConfig(max_convex_hull=4, mcts_iterations=30, resolution=500, hull_below_faces=10)
    assert base == cc.cache_key(v, f, same)


def test_cache_folder_from_argument_env_or_home(tmp_path, monkeypatch) -> None:
    # $AFFSIM_CACHE_DIR is affsim's cache folder (affsim.io.cache_dir); CoACD's is coacd/ in it.
    monkeypatch.delenv(CACHE_ENV, raising=False)
    monkeypatch.delenv(OLD_CACHE_ENV, raising=False)
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "env"))
    assert cc.cache_root(tmp_path / "arg") == tmp_path / "arg"
    assert cc.cache_root() == tmp_path / "env" / "coacd"
    monkeypatch.delenv(CACHE_ENV)
    assert cc.cache_root().parts[-3:] == (".cache", "affsim", "coacd")


def test_corrupt_cache_file_is_recomputed(tmp_path, l_shape, counted) -> None:
    key = cc.cache_key(l_shape.vertices, l_shape.faces, FAST)
    (tmp_path / f"{key}.npz").write_bytes(b"not an npz")
    with pytest.warns(UserWarning, match="unreadable CoACD cache"):
        pieces = convex_pieces(l_shape, FAST, tmp_path)
    assert len(counted) == 1 and pieces
    with np.load(tmp_path / f"{key}.npz", allow_pickle=False) as data:
        assert int(data["vertex_counts"].sum()) == len(data["vertices"])


def test_small_convex_and_flat_parts_skip_coacd(counted) -> None:
    box = trimesh.creation.box([0.1, 0.05, 0.02])
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)  # 1280 faces, convex
    panel = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])
    two_boxes = trimesh.util.concatenate([box, box.copy().apply_translation([0.3, 0.0, 0.0])])
    assert len(convex_pieces(box)) == 1
    assert len(convex_pieces(sphere)) == 1
    (slab,) = convex_pieces(panel)
    assert slab.volume == pytest.approx(1e-3, rel=1e-6)  # thickened to min_thickness
    assert len(convex_pieces(two_boxes)) == 2  # one hull per connected component
    assert counted == []


def test_importer_uses_cache_on_second_load(tmp_path, l_shape, counted) -> None:
    mesh_path = tmp_path / "l.ply"
    l_shape.export(mesh_path)
    labels = tmp_path / "l.json"
    labels.write_text(json.dumps({"labels": {"support": [1] * len(l_shape.faces)}}))
    kwargs = dict(category="Table", units="m", coacd=FAST, cache_dir=tmp_path / "cache")
    a = load_labeled_mesh(mesh_path, labels, **kwargs)
    b = load_labeled_mesh(mesh_path, labels, **kwargs)
    assert len(counted) == 1
    assert a.part_names == ("support",) and len(a.parts[0].pieces) == len(b.parts[0].pieces) >= 2


def test_config_validation_quotes_the_value() -> None:
    with pytest.raises(ValueError, match=r"threshold must be in \(0, 1\], got 0"):
        CoacdConfig(threshold=0)
    with pytest.raises(ValueError, match="max_convex_hull must be >= 1 or -1"):
        CoacdConfig(max_convex_hull=0)
    with pytest.raises(ValueError, match="preprocess_mode must be"):
        CoacdConfig(preprocess_mode="yes")


@pytest.mark.subprocess
def test_the_bounded_child_run_gives_the_same_pieces(tmp_path, l_shape) -> None:
    here = cc._run_coacd(l_shape.vertices, l_shape.faces, FAST)
    child = cc._run_coacd(l_shape.vertices, l_shape.faces, replace(FAST, timeout_s=300))
    assert len(child) == len(here)
    for (va, fa), (vb, fb) in zip(here, child, strict=True):
        assert np.array_equal(np.asarray(va, float), vb) and np.array_equal(np.asarray(fa), fb)


@pytest.mark.subprocess
def test_a_coacd_run_past_its_timeout_is_stopped_with_the_fixes(l_shape) -> None:
    # The child interpreter alone takes longer than this to start: CoACD never
    # finishes in time, and the run must end with an error, not run on.
    t0 = time.perf_counter()
    with pytest.raises(TimeoutError, match=r"did not finish within 0.2 s.*collision='hull'"):
        cc._run_coacd(l_shape.vertices, l_shape.faces, replace(FAST, timeout_s=0.2))
    assert time.perf_counter() - t0 < 30
