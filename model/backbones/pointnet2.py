"""PointNet++ single-scale-grouping segmentation network (Qi et al. 2017) in pure torch.

Set abstraction: FPS centres, each grouped with its nearest points within a
ball (kNN capped by the radius: neighbours beyond it are replaced by the
nearest one, so the max-pool sees exactly the ball's points, as ball query
does), a shared MLP on [relative xyz, features] and a max-pool.  The last set
abstraction groups the whole cloud.  Feature propagation interpolates back
(inverse distance, 3 neighbours), concatenates the skip features and applies a
shared MLP.  Widths default to the reference SSG part-segmentation network.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from affsim.model.backbones.layers import input_features, mlp
from affsim.model.backbones.ops import farthest_point_sample, gather, interpolate, knn


@dataclass(frozen=True)
class PointNet2Config:
    """Shape of the PointNet++ SSG segmentation network."""

    npoints: tuple[int, ...] = (512, 128)  # centres of each local set abstraction
    radii: tuple[float | None, ...] = (0.2, 0.4)  # ball radius per local SA; None: plain kNN
    nsamples: tuple[int, ...] = (32, 64)  # neighbours per centre per local SA
    # Shared MLP widths of each SA, the last one grouping all points.
    sa_mlps: tuple[tuple[int, ...], ...] = ((64, 64, 128), (128, 128, 256), (256, 512, 1024))
    # Feature-propagation MLP widths, coarsest first (one per SA).
    fp_mlps: tuple[tuple[int, ...], ...] = ((256, 256), (256, 128), (128, 128, 128))
    in_channels: int = 0  # extra per-point input features beside xyz
    out_dim: int = 128  # width of the returned per-point features

    def __post_init__(self) -> None:
        n = len(self.npoints)
        if len(self.radii) != n or len(self.nsamples) != n:
            raise ValueError(
                f"npoints, radii and nsamples need the same length, got {self.npoints!r}, {self.radii!r}, {self.nsamples!r}"
            )
        if len(self.sa_mlps) != n + 1 or len(self.fp_mlps) != n + 1:
            raise ValueError(
                f"need {n + 1} sa_mlps and fp_mlps (one per local SA plus the global one), got {len(self.sa_mlps)} and {len(self.fp_mlps)}"
            )
        for name in ("npoints", "nsamples"):
            if any(not isinstance(v, int) or v < 1 for v in getattr(self, name)):
                raise ValueError(f"{name} must be positive ints, got {getattr(self, name)!r}")
        if any(r is not None and not r > 0 for r in self.radii):
            raise ValueError(f"radii must be positive or None, got {self.radii!r}")
        for name in ("sa_mlps", "fp_mlps"):
            widths = getattr(self, name)
            if any(not w or any(not isinstance(c, int) or c < 1 for c in w) for w in widths):
                raise ValueError(
                    f"{name} must be non-empty tuples of positive ints, got {widths!r}"
                )
        if not isinstance(self.in_channels, int) or self.in_channels < 0:
            raise ValueError(f"in_channels must be a non-negative int, got {self.in_channels!r}")
        if not isinstance(self.out_dim, int) or self.out_dim < 1:
            raise ValueError(f"out_dim must be a positive int, got {self.out_dim!r}")


class SetAbstraction(nn.Module):
    """FPS + ball grouping + shared MLP + max-pool; ``npoint=None`` groups everything."""

    def __init__(
        self, npoint: int | None, radius: float | None, nsample: int, c_in: int, widths: tuple
    ) -> None:
        super().__init__()
        self.npoint, self.radius, self.nsample = npoint, radius, nsample
        self.mlp = mlp((3 + c_in, *widths))

    def forward(self, xyz: Tensor, x: Tensor | None) -> tuple[Tensor, Tensor]:
        """(B, N, 3), (B, N, C_in) | None -> (B, M, 3), (B, M, C_out)."""
        if self.npoint is None:
            # Absolute coordinates, centre at the origin: the reference's group_all.
            grouped = xyz if x is None else torch.cat([xyz, x], dim=-1)
            return xyz.new_zeros(xyz.shape[0], 1, 3), self.mlp(grouped).max(
                dim=1, keepdim=True
            ).values
        n = xyz.shape[1]
        centres = gather(xyz, farthest_point_sample(xyz, min(self.npoint, n)))
        nbr = knn(centres, xyz, min(self.nsample, n))  # (B, M, S), nearest first
        rel = gather(xyz, nbr) - centres[:, :, None]
        if self.radius is not None:
            # Outside the ball: repeat the nearest neighbour (the centre itself).
            far = rel.norm(dim=-1, keepdim=True) > self.radius
            nbr = torch.where(far[..., 0], nbr[..., :1], nbr)
            rel = torch.where(far, rel[:, :, :1], rel)
        grouped = rel if x is None else torch.cat([rel, gather(x, nbr)], dim=-1)
        return centres, self.mlp(grouped).max(dim=2).values


class FeaturePropagation(nn.Module):
    """Interpolate coarse features to the finer points, join the skip, shared MLP."""

    def __init__(self, c_coarse: int, c_skip: int, widths: tuple) -> None:
        super().__init__()
        self.mlp = mlp((c_coarse + c_skip, *widths))

    def forward(
        self, xyz: Tensor, skip: Tensor | None, xyz_coarse: Tensor, coarse: Tensor
    ) -> Tensor:
        """Fine (B, N, 3), (B, N, C_skip) | None; coarse (B, M, 3), (B, M, C) -> (B, N, C_out)."""
        up = interpolate(xyz, xyz_coarse, coarse)
        return self.mlp(up if skip is None else torch.cat([up, skip], dim=-1))


class PointNet2(nn.Module):
    """Dense per-point features from PointNet++ SSG.

    Example:
        >>> cfg = PointNet2Config(npoints=(32,), radii=(0.5,), nsamples=(8,),
        ...                       sa_mlps=((16,), (32,)), fp_mlps=((32,), (16,)), out_dim=8)
        >>> PointNet2(cfg)(torch.rand(2, 128, 3)).shape
        torch.Size([2, 128, 8])

    Centres come from `farthest_point_sample` (from point 0): outputs follow any
    permutation of the input that keeps point 0 in place.
    """

    def __init__(self, cfg: PointNet2Config | None = None) -> None:
        super().__init__()
        self.cfg = cfg = cfg or PointNet2Config()
        self.out_dim = cfg.out_dim
        # The finest level's "features" are xyz (+ inputs), which FP1 takes as skip.
        c_levels = [3 + cfg.in_channels]
        sa = []
        for i, widths in enumerate(cfg.sa_mlps):
            local = i < len(cfg.npoints)
            c_in = c_levels[-1] if i > 0 else cfg.in_channels
            sa.append(
                SetAbstraction(
                    cfg.npoints[i] if local else None,
                    cfg.radii[i] if local else None,
                    cfg.nsamples[i] if local else 0,
                    c_in,
                    widths,
                )
            )
            c_levels.append(widths[-1])
        self.sa = nn.ModuleList(sa)
        fp = []
        c_coarse = c_levels[-1]
        for j, widths in enumerate(cfg.fp_mlps):
            fp.append(FeaturePropagation(c_coarse, c_levels[-2 - j], widths))
            c_coarse = widths[-1]
        self.fp = nn.ModuleList(fp)
        self.head = mlp((c_coarse, c_coarse, cfg.out_dim), last_act=False)

    def forward(self, xyz: Tensor, feats: Tensor | None = None) -> Tensor:
        """Per-point features.

        Args:
            xyz: (B, N, 3) normalised coordinates.
            feats: (B, N, in_channels) extra input features, required iff
                ``in_channels > 0``.

        Returns:
            (B, N, out_dim).
        """
        skip0 = input_features(xyz, feats, self.cfg.in_channels)
        levels = [(xyz, skip0)]
        x = skip0[..., 3:] if self.cfg.in_channels else None
        for sa in self.sa:
            xyz, x = sa(xyz, x)
            levels.append((xyz, x))
        x = levels[-1][1]
        for j, fp in enumerate(self.fp):
            fine_xyz, skip = levels[-2 - j]
            x = fp(fine_xyz, skip, levels[-1 - j][0], x)
        return self.head(x)
