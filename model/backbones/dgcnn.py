"""DGCNN segmentation network (Wang et al. 2019) in pure torch.

EdgeConv blocks on dynamic graphs: each block rebuilds the k-nearest-neighbour
graph in its input's feature space (the first block's input is xyz), applies a
shared MLP to the edge features [x_j - x_i, x_i] and max-pools over the
neighbours.  The blocks' outputs are concatenated, lifted to an embedding and
max-pooled over the points into a global feature, which is concatenated back to
every point before the segmentation MLP.

The first linear layer of each edge MLP is evaluated per point rather than per
edge: W [x_j - x_i; x_i] = W_a x_j + (W_b - W_a) x_i, so it costs N instead of
N * k products.  The parameters (and maths) are those of the reference layer.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from affsim.model.backbones.layers import PointNorm, input_features, mlp
from affsim.model.backbones.ops import gather, knn

_LeakyReLU = functools.partial(nn.LeakyReLU, 0.2)


@dataclass(frozen=True)
class DgcnnConfig:
    """Shape of the DGCNN segmentation network (defaults: the reference semantic-segmentation net)."""

    k: int = 20  # neighbours in each dynamic graph (self included)
    # Edge-MLP widths of each EdgeConv block (the reference's conv1-2, conv3-4, conv5).
    edge_mlps: tuple[tuple[int, ...], ...] = ((64, 64), (64, 64), (64,))
    emb_dim: int = 1024  # width of the per-point embedding max-pooled into the global feature
    head_dims: tuple[int, ...] = (512, 256)  # segmentation MLP before the output layer
    in_channels: int = 0  # extra per-point input features beside xyz
    out_dim: int = 128  # width of the returned per-point features

    def __post_init__(self) -> None:
        if not isinstance(self.k, int) or self.k < 1:
            raise ValueError(f"k must be a positive int, got {self.k!r}")
        if not self.edge_mlps or any(
            not w or any(not isinstance(c, int) or c < 1 for c in w) for w in self.edge_mlps
        ):
            raise ValueError(
                f"edge_mlps must be non-empty tuples of positive ints, got {self.edge_mlps!r}"
            )
        if any(not isinstance(c, int) or c < 1 for c in (*self.head_dims, self.emb_dim)):
            raise ValueError(
                f"emb_dim and head_dims must be positive ints, got {self.emb_dim!r}, {self.head_dims!r}"
            )
        if not isinstance(self.in_channels, int) or self.in_channels < 0:
            raise ValueError(f"in_channels must be a non-negative int, got {self.in_channels!r}")
        if not isinstance(self.out_dim, int) or self.out_dim < 1:
            raise ValueError(f"out_dim must be a positive int, got {self.out_dim!r}")


class EdgeConv(nn.Module):
    """kNN graph in feature space + edge MLP on [x_j - x_i, x_i] + max over neighbours."""

    def __init__(self, c_in: int, widths: tuple[int, ...], k: int) -> None:
        super().__init__()
        self.k = k
        # The reference's first 1x1 conv over 2 * c_in edge channels, without bias (BN follows).
        self.first = nn.Linear(2 * c_in, widths[0], bias=False)
        self.first_norm = nn.Sequential(PointNorm(widths[0]), _LeakyReLU())
        self.rest = mlp(widths, act=_LeakyReLU) if len(widths) > 1 else nn.Identity()

    def forward(self, x: Tensor) -> Tensor:
        """(B, N, C_in) -> (B, N, widths[-1])."""
        c = x.shape[-1]
        nbr = knn(x, x, min(self.k, x.shape[1]))  # (B, N, k), in feature space
        w_diff, w_centre = self.first.weight[:, :c], self.first.weight[:, c:]
        per_nbr = x @ w_diff.T  # W_a x_j
        per_centre = x @ (w_centre - w_diff).T  # (W_b - W_a) x_i
        edge = gather(per_nbr, nbr) + per_centre[:, :, None]  # (B, N, k, widths[0])
        return self.rest(self.first_norm(edge)).max(dim=2).values


class Dgcnn(nn.Module):
    """Dense per-point features from DGCNN.

    Example:
        >>> cfg = DgcnnConfig(k=4, edge_mlps=((8,), (8,)), emb_dim=16, head_dims=(16,), out_dim=8)
        >>> Dgcnn(cfg)(torch.rand(2, 64, 3)).shape
        torch.Size([2, 64, 8])

    No sampling anywhere: outputs follow any permutation of the input points
    (up to ties in the kNN graphs).
    """

    def __init__(self, cfg: DgcnnConfig | None = None) -> None:
        super().__init__()
        self.cfg = cfg = cfg or DgcnnConfig()
        self.out_dim = cfg.out_dim
        c, blocks = 3 + cfg.in_channels, []
        for widths in cfg.edge_mlps:
            blocks.append(EdgeConv(c, widths, cfg.k))
            c = widths[-1]
        self.blocks = nn.ModuleList(blocks)
        concat = sum(w[-1] for w in cfg.edge_mlps)
        self.embed = mlp((concat, cfg.emb_dim), act=_LeakyReLU)
        widths = (cfg.emb_dim + concat, *cfg.head_dims)
        hidden = [mlp(widths, act=_LeakyReLU)] if cfg.head_dims else []
        self.head = nn.Sequential(*hidden, nn.Linear(widths[-1], cfg.out_dim))

    def forward(self, xyz: Tensor, feats: Tensor | None = None) -> Tensor:
        """Per-point features.

        Args:
            xyz: (B, N, 3) normalised coordinates.
            feats: (B, N, in_channels) extra input features, required iff
                ``in_channels > 0``; they join xyz in the first graph's space.

        Returns:
            (B, N, out_dim).
        """
        x = input_features(xyz, feats, self.cfg.in_channels)
        outs = []
        for block in self.blocks:
            x = block(x)
            outs.append(x)
        local = torch.cat(outs, dim=-1)  # (B, N, sum of block widths)
        glob = self.embed(local).max(dim=1, keepdim=True).values  # (B, 1, emb_dim)
        return self.head(torch.cat([glob.expand(-1, local.shape[1], -1), local], dim=-1))
