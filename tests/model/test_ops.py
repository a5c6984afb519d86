"""affsim.model.backbones.ops against brute-force numpy on small, hand-checkable cases."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import torch

from affsim.model.backbones import ops
from affsim.model.backbones.ops import farthest_point_sample, gather, interpolate, knn


@pytest.fixture(autouse=True)
def _one_thread() -> Iterator[None]:
    """One intra-op thread: tiny tensors, and parallel regions stall on a busy machine."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _fps_numpy(xyz: np.ndarray, m: int) -> list[int]:
    picks = [0]
    d = np.full(len(xyz), np.inf)
    for _ in range(m - 1):
        d = np.minimum(d, ((xyz - xyz[picks[-1]]) ** 2).sum(-1))
        picks.append(int(np.argmax(d)))
    return picks


def _cloud(b: int, n: int, seed: int = 0) -> torch.Tensor:
    return torch.from_numpy(np.random.default_rng(seed).normal(size=(b, n, 3)).astype(np.float32))


def test_fps_on_a_line_picks_the_ends_first() -> None:
    # Point 0 sits at x = 3 of the integers 0..9: the farthest is 9, then 0 (the
    # farthest from {3, 9}), then the middle of the longest gap, 6.
    x = np.array([3, 0, 1, 2, 4, 5, 6, 7, 8, 9], dtype=np.float32)
    xyz = torch.from_numpy(np.stack([x, 0 * x, 0 * x], -1))[None]
    idx = farthest_point_sample(xyz, 4)[0].tolist()
    assert x[idx].tolist() == [3, 9, 0, 6]


def test_fps_matches_brute_force_and_is_batched() -> None:
    xyz = _cloud(3, 200)
    idx = farthest_point_sample(xyz, 50)
    assert idx.shape == (3, 50) and idx.dtype == torch.long
    for b in range(3):
        assert idx[b].tolist() == _fps_numpy(xyz[b].numpy(), 50)


def test_fps_all_points_is_a_permutation_and_deterministic() -> None:
    xyz = _cloud(2, 64)
    idx = farthest_point_sample(xyz, 64)
    assert (idx.sort(dim=1).values == torch.arange(64)).all()
    assert torch.equal(idx, farthest_point_sample(xyz, 64))


def test_fps_float64_and_bad_m() -> None:
    xyz = _cloud(1, 30).double()
    assert farthest_point_sample(xyz, 5)[0].tolist() == _fps_numpy(xyz[0].numpy(), 5)
    with pytest.raises(ValueError, match="31"):
        farthest_point_sample(xyz, 31)
    with pytest.raises(ValueError, match=r"\(B, N, 3\)"):
        farthest_point_sample(xyz[0], 3)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64, torch.float16])
def test_fps_numpy_path_picks_what_the_torch_loop_picks(dtype) -> None:
    # CPU tensors take the numpy loop (faster); other devices the torch loop.
    # Both must give the same indices, so a checkpoint's predictions do not
    # depend on where FPS ran.
    for seed in range(4):
        xyz = (_cloud(2, 4096, seed) * (1 + seed)).to(dtype)
        pts = xyz if dtype == torch.float64 else xyz.float()
        assert torch.equal(farthest_point_sample(xyz, 1024), ops._fps_torch(pts, 1024))
    assert farthest_point_sample(xyz, 8).dtype == torch.long


def test_knn_of_a_grid() -> None:
    g = np.stack(np.meshgrid(np.arange(5), np.arange(5), indexing="ij"), -1).reshape(-1, 2)
    xyz = torch.from_numpy(np.c_[g, np.zeros(len(g))].astype(np.float32))[None]
    centre = 2 * 5 + 2  # grid point (2, 2)
    # k = 5: itself, then its 4 axis neighbours at distance 1 (the diagonals at
    # sqrt(2) come next, so there is no tie at the cut).
    idx = knn(xyz[:, [centre]], xyz, 5)[0, 0].tolist()
    assert idx[0] == centre
    assert sorted(idx[1:]) == sorted([centre - 5, centre + 5, centre - 1, centre + 1])
    # A corner's 3 nearest: itself and its 2 axis neighbours.
    assert sorted(knn(xyz[:, [0]], xyz, 3)[0, 0].tolist()) == [0, 1, 5]


def test_knn_matches_brute_force_in_any_dimension() -> None:
    rng = np.random.default_rng(1)
    for c in (3, 7):
        q = rng.normal(size=(2, 40, c)).astype(np.float32)
        r = rng.normal(size=(2, 90, c)).astype(np.float32)
        idx = knn(torch.from_numpy(q), torch.from_numpy(r), 6).numpy()
        d = ((q[:, :, None] - r[:, None]) ** 2).sum(-1)
        np.testing.assert_array_equal(idx, np.argsort(d, axis=-1)[..., :6])


def test_knn_chunking_gives_the_same_answer(monkeypatch: pytest.MonkeyPatch) -> None:
    xyz = _cloud(2, 300)
    full = knn(xyz, xyz, 8)
    monkeypatch.setattr(ops, "_KNN_BLOCK_ELEMENTS", 2 * 300 * 7)  # chunks of 7 queries
    assert torch.equal(knn(xyz, xyz, 8), full)
    assert full.shape == (2, 300, 8) and (full[..., 0] == torch.arange(300)).all()


def test_knn_rejects_bad_k() -> None:
    xyz = _cloud(1, 10)
    with pytest.raises(ValueError, match="11"):
        knn(xyz, xyz, 11)


def test_gather_values_shapes_and_gradient() -> None:
    x = torch.arange(2 * 5 * 3, dtype=torch.float32).reshape(2, 5, 3).requires_grad_()
    idx = torch.tensor([[[4, 0], [1, 1]], [[2, 3], [0, 0]]])  # (B=2, M=2, k=2)
    out = gather(x, idx)
    assert out.shape == (2, 2, 2, 3)
    assert torch.equal(out[1, 0, 1], x[1, 3]) and torch.equal(out[0, 0, 0], x[0, 4])
    out.sum().backward()
    # Row 1 of sample 0 was picked twice, row 0 of sample 1 twice.
    assert x.grad[0, 1].tolist() == [2.0] * 3 and x.grad[1, 0].tolist() == [2.0] * 3
    assert x.grad[0, 2].tolist() == [0.0] * 3
    assert torch.equal(gather(x[..., 0], idx), out[..., 0])


def test_interpolate_hand_cases() -> None:
    src = torch.tensor([[[0.0, 0, 0], [2, 0, 0], [10, 0, 0]]])
    feats = torch.tensor([[[1.0, 0], [3, 1], [100, 5]]])
    dst = torch.tensor([[[0.0, 0, 0], [1, 0, 0], [0.5, 0, 0]]])
    out = interpolate(dst, src, feats, k=2)
    # On a source point: its feature.  Halfway: the mean.  At 0.5: weights 1/0.5
    # and 1/1.5, i.e. 3/4 and 1/4.
    torch.testing.assert_close(out[0, 0], feats[0, 0])
    torch.testing.assert_close(out[0, 1], torch.tensor([2.0, 0.5]))
    torch.testing.assert_close(out[0, 2], torch.tensor([1.5, 0.25]))
    # One source point: broadcast, whatever k asks for.
    torch.testing.assert_close(
        interpolate(dst, src[:, :1], feats[:, :1]), feats[:, :1].expand(1, 3, 2)
    )


def test_interpolate_matches_brute_force_and_has_gradient() -> None:
    rng = np.random.default_rng(2)
    dst = rng.normal(size=(2, 50, 3)).astype(np.float32)
    src = rng.normal(size=(2, 20, 3)).astype(np.float32)
    feats = rng.normal(size=(2, 20, 4)).astype(np.float32)
    d = np.sqrt(((dst[:, :, None] - src[:, None]) ** 2).sum(-1))
    idx = np.argsort(d, -1)[..., :3]
    w = 1 / (np.take_along_axis(d, idx, -1) + 1e-8)
    w /= w.sum(-1, keepdims=True)
    expected = np.stack([(feats[b][idx[b]] * w[b][..., None]).sum(1) for b in range(2)])
    f = torch.from_numpy(feats).requires_grad_()
    out = interpolate(torch.from_numpy(dst), torch.from_numpy(src), f)
    np.testing.assert_allclose(out.detach().numpy(), expected, rtol=1e-5, atol=1e-6)
    out.sum().backward()
    # Each destination spreads weight 1 over its neighbours.
    torch.testing.assert_close(f.grad.sum(), torch.tensor(2 * 50 * 4.0))
