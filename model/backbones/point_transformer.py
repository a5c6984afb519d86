"""Point Transformer (Zhao et al., ICCV 2021; v1) segmentation backbone in pure torch.

Vector self-attention over each point's k nearest neighbours with the
subtraction relation and a learned relative position encoding:

    y_i = sum_j softmax_j( gamma( phi(x_i) - psi(x_j) + delta_ij ) ) * ( alpha(x_j) + delta_ij ),
    delta_ij = theta(p_i - p_j),

where theta (position MLP) and gamma (attention MLP) are small MLPs and the
attention weights are shared by groups of ``share_planes`` channels, as in the
reference code.  Stages are joined by transition-down (FPS + kNN + max-pool)
and transition-up (inverse-distance interpolation + skip connection) in a U-Net;
the bottom of the U mixes in the per-sample mean feature, as the reference's
deepest TransitionUp does.  Neighbour indices depend only on coordinates, so
each resolution computes its kNN graph once and every block of the encoder and
decoder at that resolution reuses it.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from affsim.model.backbones.layers import PointNorm, input_features, mlp
from affsim.model.backbones.ops import farthest_point_sample, gather, interpolate, knn


@dataclass(frozen=True)
class PointTransformerConfig:
    """Shape of the Point Transformer U-Net.

    The paper's segmentation net has widths 32..512, strides 1, 4, 4, 4, 4 and
    1-5 attention blocks per stage, the finest stage included.  These defaults
    are a CPU-sized version: four stages, one block per stage in each half, and
    no attention at full resolution (``full_res_attention=False``), where one
    block costs as much as all coarser ones together: at 2048 points the finest
    stage is the stem MLP, the transition-up skip and the head, and its detail
    comes from the 512-point stage through interpolation.

    Measured (``python -m affsim.benchmarks.backbones``), batch 8 x 2048 on one torch
    thread of a shared 2-core Xeon (wall time = CPU time, so about one whole
    core): forward 0.6 s, forward + backward 1.2 s with these defaults; 1.2 s
    and 2.7 s with ``full_res_attention=True``.  Two threads on an idle machine
    should come in under 1 s; on the shared machine two threads were 2-7x
    slower than one, which is worth ``torch.set_num_threads(1)`` there.
    """

    dims: tuple[int, ...] = (32, 64, 128, 256)  # feature width per stage, finest first
    strides: tuple[int, ...] = (1, 4, 4, 4)  # point-count reduction entering each stage; first is 1
    k: int = 16  # neighbours for attention and transition-down
    blocks: int | tuple[int, ...] = 1  # attention blocks per encoder stage (int: every stage)
    decoder_blocks: int | tuple[int, ...] = (
        1  # attention blocks per decoder stage (int: every stage)
    )
    # Attention at stage 0 (all N points) too.  When False, stage 0 has no
    # blocks: an int count applies to the other stages, a tuple must start with 0.
    full_res_attention: bool = False
    share_planes: int = 8  # channel groups sharing one attention weight (divides every dim)
    in_channels: int = 0  # extra per-point input features beside xyz (normals, colour, ...)
    out_dim: int = 64  # width of the returned per-point features

    def __post_init__(self) -> None:
        n = len(self.dims)
        for name in ("blocks", "decoder_blocks"):
            value = getattr(self, name)
            counts = (value,) if isinstance(value, int) else tuple(value)
            if any(not isinstance(b, int) or b < 0 for b in counts):
                raise ValueError(f"{name} must be non-negative ints, got {value!r}")
            if not isinstance(value, int) and len(value) != n:
                raise ValueError(f"{name} needs one count per stage ({n} dims), got {value!r}")
            if not isinstance(value, int) and value[0] and not self.full_res_attention:
                raise ValueError(
                    f"{name}[0] is {value[0]!r} but full_res_attention is False (stage 0 has no blocks)"
                )
        if n < 1 or len(self.strides) != n:
            raise ValueError(
                f"dims and strides need the same non-zero length, got {self.dims!r} and {self.strides!r}"
            )
        if any(not isinstance(d, int) or d < 1 for d in self.dims):
            raise ValueError(f"dims must be positive ints, got {self.dims!r}")
        if self.strides[0] != 1 or any(not isinstance(s, int) or s < 1 for s in self.strides):
            raise ValueError(f"strides must be positive ints starting with 1, got {self.strides!r}")
        if not isinstance(self.k, int) or self.k < 1:
            raise ValueError(f"k must be a positive int, got {self.k!r}")
        if not isinstance(self.share_planes, int) or self.share_planes < 1:
            raise ValueError(f"share_planes must be a positive int, got {self.share_planes!r}")
        if any(d % self.share_planes for d in self.dims):
            raise ValueError(
                f"share_planes ({self.share_planes!r}) must divide every dim, got dims {self.dims!r}"
            )
        if not isinstance(self.in_channels, int) or self.in_channels < 0:
            raise ValueError(f"in_channels must be a non-negative int, got {self.in_channels!r}")
        if not isinstance(self.out_dim, int) or self.out_dim < 1:
            raise ValueError(f"out_dim must be a positive int, got {self.out_dim!r}")

    def _counts(self, value: int | tuple[int, ...]) -> tuple[int, ...]:
        if not isinstance(value, int):
            return tuple(value)
        first = value if self.full_res_attention else 0
        return (first,) + (value,) * (len(self.dims) - 1)

    @property
    def stage_blocks(self) -> tuple[int, ...]:
        """Encoder attention blocks of each stage, finest first."""
        return self._counts(self.blocks)

    @property
    def stage_decoder_blocks(self) -> tuple[int, ...]:
        """Decoder attention blocks of each stage, finest first."""
        return self._counts(self.decoder_blocks)


class PointTransformerLayer(nn.Module):
    """Vector self-attention over precomputed kNN neighbourhoods."""

    def __init__(self, dim: int, share_planes: int) -> None:
        super().__init__()
        self.share = share_planes
        self.q = nn.Linear(dim, dim)
        # psi and alpha in one layer, so the neighbours are gathered once.
        self.kv = nn.Linear(dim, 2 * dim)
        # theta: the reference's Linear(3, 3) + BN + ReLU + Linear(3, dim).
        self.pos = nn.Sequential(*mlp((3, 3)), nn.Linear(3, dim))
        # gamma: BN + ReLU on the relation, then two layers down to dim / share.
        self.attn = nn.Sequential(
            PointNorm(dim),
            nn.ReLU(),
            *mlp((dim, dim // share_planes)),
            nn.Linear(dim // share_planes, dim // share_planes),
        )

    def forward(self, xyz: Tensor, x: Tensor, nbr: Tensor) -> Tensor:
        """Attend over neighbours.

        Args:
            xyz: (B, N, 3) coordinates.
            x: (B, N, C) features.
            nbr: (B, N, k) neighbour indices into N.

        Returns:
            (B, N, C).
        """
        b, n, c = x.shape
        delta = self.pos(gather(xyz, nbr) - xyz[:, :, None])  # (B, N, k, C)
        key, val = gather(self.kv(x), nbr).split(c, dim=-1)  # 2 x (B, N, k, C)
        w = self.attn(key - self.q(x)[:, :, None] + delta).softmax(dim=2)  # (B, N, k, C / share)
        vals = (val + delta).view(b, n, -1, self.share, c // self.share)
        return (vals * w[:, :, :, None]).sum(2).reshape(b, n, c)


class PointTransformerBlock(nn.Module):
    """Residual bottleneck around one attention layer (the reference's Bottleneck)."""

    def __init__(self, dim: int, share_planes: int) -> None:
        super().__init__()
        self.pre = mlp((dim, dim))
        self.attn = PointTransformerLayer(dim, share_planes)
        self.attn_norm = nn.Sequential(PointNorm(dim), nn.ReLU())
        self.post = nn.Sequential(nn.Linear(dim, dim, bias=False), PointNorm(dim))

    def forward(self, xyz: Tensor, x: Tensor, nbr: Tensor) -> Tensor:
        """(B, N, C) -> (B, N, C)."""
        y = self.attn_norm(self.attn(xyz, self.pre(x), nbr))
        return torch.relu(x + self.post(y))


class TransitionDown(nn.Module):
    """FPS to N / stride points, then max-pool an MLP of each one's k neighbours."""

    def __init__(self, c_in: int, c_out: int, stride: int, k: int) -> None:
        super().__init__()
        self.stride, self.k = stride, k
        self.mlp = mlp((3 + c_in, c_out))

    def forward(self, xyz: Tensor, x: Tensor, graph: Tensor | None) -> tuple[Tensor, Tensor]:
        """Downsample.

        Args:
            xyz: (B, N, 3) points.
            x: (B, N, C_in) features.
            graph: (B, N, k) the points' kNN graph among themselves, or None
                when no block at this resolution built one.

        Returns:
            (B, M, 3) sampled points and (B, M, C_out) features, M = max(1, N // stride).
        """
        idx = farthest_point_sample(xyz, max(1, xyz.shape[1] // self.stride))
        new_xyz = gather(xyz, idx)
        if graph is None:
            nbr = knn(new_xyz, xyz, min(self.k, xyz.shape[1]))  # (B, M, k)
        else:
            # The sampled points are input points, so their neighbours among
            # the input are rows of the graph already built: no second search.
            nbr = gather(graph, idx)
        grouped = torch.cat([gather(xyz, nbr) - new_xyz[:, :, None], gather(x, nbr)], dim=-1)
        return new_xyz, self.mlp(grouped).max(dim=2).values


class TransitionUp(nn.Module):
    """Interpolate coarse features onto the finer points and add the skip features."""

    def __init__(self, c_coarse: int, c_fine: int) -> None:
        super().__init__()
        self.coarse = mlp((c_coarse, c_fine))
        self.skip = mlp((c_fine, c_fine))

    def forward(self, xyz: Tensor, skip: Tensor, xyz_coarse: Tensor, coarse: Tensor) -> Tensor:
        """Fine (B, N, 3), (B, N, C_fine); coarse (B, M, 3), (B, M, C_coarse) -> (B, N, C_fine)."""
        return self.skip(skip) + interpolate(xyz, xyz_coarse, self.coarse(coarse))


class GlobalMix(nn.Module):
    """Bottom of the U: each point's feature joined with its sample's mean feature."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.mix = mlp((2 * dim, dim))

    def forward(self, x: Tensor) -> Tensor:
        """(B, N, C) -> (B, N, C)."""
        return self.mix(torch.cat([x, x.mean(dim=1, keepdim=True).expand_as(x)], dim=-1))


class PointTransformer(nn.Module):
    """Dense per-point features from a Point Transformer U-Net.

    Example:
        >>> net = PointTransformer(PointTransformerConfig(dims=(16, 32), strides=(1, 4), k=8))
        >>> net(torch.rand(2, 256, 3)).shape
        torch.Size([2, 256, 64])

    Transition-down samples from point 0 (`farthest_point_sample`), so outputs
    follow any permutation of the input that keeps point 0 in place.
    """

    def __init__(self, cfg: PointTransformerConfig | None = None) -> None:
        super().__init__()
        self.cfg = cfg = cfg or PointTransformerConfig()
        self.out_dim = cfg.out_dim
        dims, s = cfg.dims, cfg.share_planes
        self.stem = mlp((3 + cfg.in_channels, dims[0]))
        self.down = nn.ModuleList(
            TransitionDown(dims[i - 1], dims[i], cfg.strides[i], cfg.k) for i in range(1, len(dims))
        )
        self.enc = nn.ModuleList(
            nn.ModuleList(PointTransformerBlock(d, s) for _ in range(nb))
            for d, nb in zip(dims, cfg.stage_blocks, strict=True)
        )
        self.bottom = GlobalMix(dims[-1])
        self.up = nn.ModuleList(TransitionUp(dims[i + 1], dims[i]) for i in range(len(dims) - 1))
        self.dec = nn.ModuleList(
            nn.ModuleList(PointTransformerBlock(d, s) for _ in range(nb))
            for d, nb in zip(dims, cfg.stage_decoder_blocks, strict=True)
        )
        self.head = mlp((dims[0], dims[0], cfg.out_dim), last_act=False)

    def forward(self, xyz: Tensor, feats: Tensor | None = None) -> Tensor:
        """Per-point features.

        Args:
            xyz: (B, N, 3) normalised coordinates.
            feats: (B, N, in_channels) extra input features, required iff
                ``in_channels > 0``.

        Returns:
            (B, N, out_dim).
        """
        x = self.stem(input_features(xyz, feats, self.cfg.in_channels))
        levels = []  # (xyz, features, kNN graph) per resolution, finest first
        nbr = None
        for i, blocks in enumerate(self.enc):
            if i > 0:
                xyz, x = self.down[i - 1](xyz, x, nbr)
            # Attention blocks of both halves and the next transition-down share
            # this graph; without blocks here the transition-down searches only
            # its sampled points' neighbours (N / stride queries, not N).
            attends = self.cfg.stage_blocks[i] or self.cfg.stage_decoder_blocks[i]
            nbr = knn(xyz, xyz, min(self.cfg.k, xyz.shape[1])) if attends else None
            for block in blocks:
                x = block(xyz, x, nbr)
            levels.append((xyz, x, nbr))
        x = self.bottom(x)
        for i in reversed(range(len(levels))):
            xyz, skip, nbr = levels[i]
            if i < len(levels) - 1:
                x = self.up[i](xyz, skip, levels[i + 1][0], x)
            for block in self.dec[i]:
                x = block(xyz, x, nbr)
        return self.head(x)
