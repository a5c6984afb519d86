"""Point-cloud primitives in plain torch: FPS, kNN, gather, inverse-distance upsampling.

No compiled extensions: everything is batched tensor code that runs on whatever
device its inputs live on.  Index tensors are ``torch.long``; neighbour searches
run under ``torch.no_grad`` because indices carry no gradient.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

# Elements of one (B, chunk, N) distance block in `knn`.  2**22 float32 values
# (16 MiB) keep a block in cache-friendly sizes, which measured ~1.5x faster than
# one (8, 2048, 2048) block on 2 cores, and bound memory when M and N are large
# (8 x 8192 x 8192 in one go would be 2 GiB).
_KNN_BLOCK_ELEMENTS = 1 << 22


def _check_points(name: str, x: Tensor) -> None:
    if x.dim() != 3 or x.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (B, N, 3), got {tuple(x.shape)}")


@torch.no_grad()
def farthest_point_sample(xyz: Tensor, m: int) -> Tensor:
    """Farthest-point sampling, deterministic, starting at index 0.

    Each step picks the point whose distance to the already chosen set is
    largest (ties go to the lowest index, as ``argmax`` does).  Starting at index
    0 (as the reference CUDA kernels of PointNet++ do) rather than at a random
    point keeps the library free of global RNG; a caller that wants random starts
    permutes the points first.

    Args:
        xyz: (B, N, 3) point coordinates.
        m: number of points to pick, 1 <= m <= N.

    Returns:
        (B, m) long indices into N; row b lists the picks in the order chosen, so
        ``idx[:, 0] == 0``.
    """
    _check_points("xyz", xyz)
    n = xyz.shape[1]
    if not 1 <= m <= n:
        raise ValueError(f"m must be in [1, N={n}], got {m}")
    # Float32 at least, since half-precision distances would make the picks
    # depend on rounding.
    pts = xyz if xyz.dtype == torch.float64 else xyz.float()
    if xyz.device.type == "cpu":
        # numpy's per-op overhead is a fraction of torch's for these tiny ops:
        # 3.4x faster for 4096 -> 1024 points (the predictor's reduction), with
        # the same float arithmetic, so the same picks (tested).
        return torch.from_numpy(_fps_numpy(pts.detach().numpy(), m))
    return _fps_torch(pts, m)


def _fps_numpy(pts: np.ndarray, m: int) -> np.ndarray:
    """:func:`farthest_point_sample` on a (B, N, 3) float array; (B, m) int64."""
    b, n, _ = pts.shape
    px, py, pz = (np.ascontiguousarray(pts[..., k]) for k in range(3))
    rows = np.arange(b)
    idx = np.zeros((b, m), dtype=np.int64)
    min_d2 = np.full((b, n), np.inf, dtype=pts.dtype)
    d2, t = np.empty_like(min_d2), np.empty_like(min_d2)
    far = np.zeros(b, dtype=np.int64)
    for i in range(1, m):
        # ((dx^2 + dy^2) + dz^2), the order of the torch loop below
        np.subtract(px, px[rows, far][:, None], out=d2)
        np.multiply(d2, d2, out=d2)
        np.subtract(py, py[rows, far][:, None], out=t)
        np.multiply(t, t, out=t)
        d2 += t
        np.subtract(pz, pz[rows, far][:, None], out=t)
        np.multiply(t, t, out=t)
        d2 += t
        np.minimum(min_d2, d2, out=min_d2)
        far = min_d2.argmax(axis=1)
        idx[:, i] = far
    return idx


def _fps_torch(pts: Tensor, m: int) -> Tensor:
    """:func:`farthest_point_sample` with torch ops (any device); (B, m) long."""
    b, n, _ = pts.shape
    idx = torch.zeros(b, m, dtype=torch.long, device=pts.device)
    # Work on one (B, N) coordinate plane at a time: each op then stays under
    # torch's CPU parallel grain (32768 elements) for typical sizes and runs on
    # one thread.  The loop's ops are tiny, and a parallel region on a shared
    # machine waits for a descheduled thread (milliseconds per op), measured 2x
    # to 100x slower than this serial form.
    planes = pts.permute(2, 0, 1).contiguous()  # (3, B, N)
    px, py, pz = planes
    min_d2 = torch.full((b, n), float("inf"), dtype=pts.dtype, device=pts.device)
    far = torch.zeros(b, 1, dtype=torch.long, device=pts.device)
    for i in range(1, m):
        lx, ly, lz = planes.gather(2, far[None].expand(3, b, 1))  # 3 x (B, 1)
        d2 = (px - lx).square_()
        dy = py - ly
        d2.addcmul_(dy, dy)
        dz = pz - lz
        d2.addcmul_(dz, dz)
        torch.minimum(min_d2, d2, out=min_d2)
        far = min_d2.argmax(dim=1, keepdim=True)  # (B, 1)
        idx[:, i] = far[:, 0]
    return idx


@torch.no_grad()
def knn(query: Tensor, ref: Tensor, k: int) -> Tensor:
    """Indices of the k nearest reference points of each query point.

    Args:
        query: (B, M, C) query points (C = 3 for coordinates; any C works, which
            DGCNN uses for neighbours in feature space).
        ref: (B, N, C) reference points.
        k: neighbours per query, 1 <= k <= N.

    Returns:
        (B, M, k) long indices into N, nearest first.  A query point that is also
        a reference point comes first itself unless it has a duplicate.
    """
    if query.dim() != 3 or ref.dim() != 3 or query.shape[-1] != ref.shape[-1]:
        raise ValueError(
            f"query (B, M, C) and ref (B, N, C) must agree in B and C, got {tuple(query.shape)} and {tuple(ref.shape)}"
        )
    if query.shape[0] != ref.shape[0]:
        raise ValueError(f"batch sizes differ: {query.shape[0]} vs {ref.shape[0]}")
    b, m, _ = query.shape
    n = ref.shape[1]
    if not 1 <= k <= n:
        raise ValueError(f"k must be in [1, N={n}], got {k}")
    chunk = max(1, _KNN_BLOCK_ELEMENTS // max(1, b * n))
    # cdist uses the matrix-product form for large inputs: fast, and its
    # rounding (~1e-7 of |x|^2) is far below neighbour spacings of unit-sphere
    # clouds, so only near-exact ties can swap order.
    idxs = [
        torch.cdist(query[:, s : s + chunk], ref).topk(k, dim=-1, largest=False, sorted=True)[1]
        for s in range(0, m, chunk)
    ]
    return idxs[0] if len(idxs) == 1 else torch.cat(idxs, 1)


def gather(x: Tensor, idx: Tensor) -> Tensor:
    """Rows of x picked by idx, per batch element (differentiable in x).

    Args:
        x: (B, N, C) features (or (B, N) for per-point scalars).
        idx: (B, M, ...) long indices into N, any trailing shape.

    Returns:
        (B, M, ..., C) (or (B, M, ...) when x is (B, N)).
    """
    if x.shape[0] != idx.shape[0]:
        raise ValueError(f"batch sizes differ: x {tuple(x.shape)} vs idx {tuple(idx.shape)}")
    b = x.shape[0]
    flat = idx.reshape(b, -1)
    if x.dim() == 2:
        return x.gather(1, flat).reshape(idx.shape)
    c = x.shape[-1]
    # torch.gather with an expanded index beats advanced indexing on CPU in the
    # backward pass (scatter_add vs index_put with accumulate).
    out = x.gather(1, flat[..., None].expand(b, flat.shape[1], c))
    return out.reshape(*idx.shape, c)


def interpolate(xyz_dst: Tensor, xyz_src: Tensor, feats_src: Tensor, k: int = 3) -> Tensor:
    """Inverse-distance weighted interpolation from the k nearest source points.

    PointNet++'s feature propagation: weights are 1 / (distance + 1e-8),
    normalised over the k neighbours, so a destination point that coincides with
    a source point takes (almost exactly) that point's features.

    Args:
        xyz_dst: (B, N, 3) points to interpolate at.
        xyz_src: (B, M, 3) points carrying features.
        feats_src: (B, M, C) their features.
        k: neighbours; clipped to M (M = 1 broadcasts the single feature).

    Returns:
        (B, N, C) interpolated features (differentiable in feats_src).
    """
    _check_points("xyz_dst", xyz_dst)
    _check_points("xyz_src", xyz_src)
    if feats_src.shape[:2] != xyz_src.shape[:2]:
        raise ValueError(
            f"feats_src {tuple(feats_src.shape)} does not match xyz_src {tuple(xyz_src.shape)}"
        )
    k = min(k, xyz_src.shape[1])
    idx = knn(xyz_dst, xyz_src, k)  # (B, N, k)
    with torch.no_grad():
        # Exact distances to the k picks: cdist's matrix-product form loses the
        # small ones to cancellation, and the smallest dominate the weights.
        dist = (gather(xyz_src, idx) - xyz_dst[:, :, None]).norm(dim=-1)
        w = 1.0 / (dist + 1e-8)
        w = (w / w.sum(-1, keepdim=True)).to(feats_src.dtype)
    return (gather(feats_src, idx) * w[..., None]).sum(-2)
