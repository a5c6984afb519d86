"""Point-BERT style point-token encoder (Yu et al. 2022), the 3D-AffordanceLLM point encoder.

The cloud is cut into ``num_groups`` local patches: farthest-point-sampled
centres, each with its ``group_size`` nearest points in coordinates relative to
the centre.  A mini-PointNet embeds each patch into one token, a learned MLP of
the centre gives its positional embedding, and a pre-norm transformer mixes the
tokens behind a CLS token.  Layout follows Point-BERT's ``Encoder`` and
``PointTransformer`` (positional embedding added before every block, final
LayerNorm).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from affsim.model.backbones.layers import mlp
from affsim.model.backbones.ops import farthest_point_sample, gather, knn


@dataclass(frozen=True)
class PointBertConfig:
    """Shape of the Point-BERT encoder."""

    num_groups: int = 64  # patches (FPS centres) = tokens after CLS
    group_size: int = 32  # nearest points per patch, centre included
    dim: int = 256  # token width (transformer and mini-PointNet output)
    depth: int = 4  # transformer blocks
    heads: int = 4  # attention heads; must divide dim
    mlp_ratio: float = 2.0  # transformer MLP hidden width / dim
    dropout: float = 0.0  # attention and MLP dropout (training only)

    def __post_init__(self) -> None:
        for name in ("num_groups", "group_size", "dim", "heads"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        if not isinstance(self.depth, int) or self.depth < 0:
            raise ValueError(f"depth must be a non-negative int, got {self.depth!r}")
        if self.dim % self.heads:
            raise ValueError(f"dim ({self.dim!r}) must be divisible by heads ({self.heads!r})")
        if not self.mlp_ratio > 0:
            raise ValueError(f"mlp_ratio must be > 0, got {self.mlp_ratio!r}")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"dropout must be in [0, 1), got {self.dropout!r}")


class PatchEmbed(nn.Module):
    """Point-BERT's mini-PointNet: (B, G, S, 3) patches -> (B, G, dim) tokens."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        # Widths 128/256/512 as in Point-BERT's Encoder (independent of dim).
        self.first = mlp((3, 128, 256), last_act=False)
        self.second = mlp((512, 512, dim), last_act=False)

    def forward(self, patches: Tensor) -> Tensor:
        """(B, G, S, 3) centred patches -> (B, G, dim)."""
        f = self.first(patches)  # (B, G, S, 256)
        pooled = f.max(dim=2, keepdim=True).values
        f = torch.cat([pooled.expand_as(f), f], dim=-1)  # (B, G, S, 512)
        return self.second(f).max(dim=2).values


class Attention(nn.Module):
    """Multi-head self-attention over tokens (fused scaled-dot-product kernel)."""

    def __init__(self, dim: int, heads: int, dropout: float) -> None:
        super().__init__()
        self.heads = heads
        self.dropout = dropout
        self.qkv = nn.Linear(dim, 3 * dim)
        self.proj = nn.Linear(dim, dim)
        self.proj_drop = nn.Dropout(dropout)

    def forward(self, x: Tensor) -> Tensor:
        """(B, T, dim) -> (B, T, dim)."""
        b, t, d = x.shape
        q, k, v = self.qkv(x).view(b, t, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        y = F.scaled_dot_product_attention(
            q, k, v, dropout_p=self.dropout if self.training else 0.0
        )
        return self.proj_drop(self.proj(y.transpose(1, 2).reshape(b, t, d)))


class Block(nn.Module):
    """Pre-norm transformer block: x + attn(LN x), then x + MLP(LN x)."""

    def __init__(self, dim: int, heads: int, mlp_ratio: float, dropout: float) -> None:
        super().__init__()
        hidden = max(1, round(dim * mlp_ratio))
        self.norm1 = nn.LayerNorm(dim)
        self.attn = Attention(dim, heads, dropout)
        self.norm2 = nn.LayerNorm(dim)
        self.mlp = nn.Sequential(
            nn.Linear(dim, hidden),
            nn.GELU(),
            nn.Dropout(dropout),
            nn.Linear(hidden, dim),
            nn.Dropout(dropout),
        )

    def forward(self, x: Tensor) -> Tensor:
        """(B, T, dim) -> (B, T, dim)."""
        x = x + self.attn(self.norm1(x))
        return x + self.mlp(self.norm2(x))


class PointBertEncoder(nn.Module):
    """Point cloud -> CLS token + one token per patch.

    Example:
        >>> enc = PointBertEncoder(PointBertConfig(num_groups=8, group_size=4, dim=32, depth=1))
        >>> enc(torch.rand(2, 64, 3)).shape
        torch.Size([2, 9, 32])

    Patches are chosen by `farthest_point_sample` from index 0, so the tokens
    depend on the input order only through which point comes first; any
    permutation that keeps point 0 in place leaves them unchanged.
    """

    def __init__(self, cfg: PointBertConfig | None = None) -> None:
        super().__init__()
        self.cfg = cfg = cfg or PointBertConfig()
        self.out_dim = cfg.dim
        self.patch_embed = PatchEmbed(cfg.dim)
        self.pos_embed = nn.Sequential(nn.Linear(3, 128), nn.GELU(), nn.Linear(128, cfg.dim))
        self.cls_token = nn.Parameter(torch.empty(1, 1, cfg.dim))
        self.cls_pos = nn.Parameter(torch.empty(1, 1, cfg.dim))
        # Point-BERT's init for the two free vectors; everything else keeps
        # torch's default init (seeded by the caller).
        nn.init.trunc_normal_(self.cls_token, std=0.02)
        nn.init.trunc_normal_(self.cls_pos, std=0.02)
        self.blocks = nn.ModuleList(
            Block(cfg.dim, cfg.heads, cfg.mlp_ratio, cfg.dropout) for _ in range(cfg.depth)
        )
        self.norm = nn.LayerNorm(cfg.dim)

    def group(self, xyz: Tensor) -> tuple[Tensor, Tensor]:
        """Cut the cloud into patches.

        Args:
            xyz: (B, N, 3) points, N >= max(num_groups, group_size).

        Returns:
            patches (B, G, S, 3) relative to their centres, nearest first;
            centres (B, G, 3).
        """
        if xyz.dim() != 3 or xyz.shape[-1] != 3:
            raise ValueError(f"xyz must have shape (B, N, 3), got {tuple(xyz.shape)}")
        n = xyz.shape[1]
        if n < max(self.cfg.num_groups, self.cfg.group_size):
            raise ValueError(
                f"need N >= num_groups ({self.cfg.num_groups}) and >= group_size ({self.cfg.group_size}), got N={n}"
            )
        centres = gather(xyz, farthest_point_sample(xyz, self.cfg.num_groups))
        idx = knn(centres, xyz, self.cfg.group_size)  # (B, G, S)
        return gather(xyz, idx) - centres[:, :, None], centres

    def encode(self, xyz: Tensor) -> tuple[Tensor, Tensor]:
        """Tokens and the patch centres they belong to.

        Args:
            xyz: (B, N, 3) normalised points.

        Returns:
            tokens (B, 1 + G, dim), CLS first, after the final LayerNorm;
            centres (B, G, 3), aligned with ``tokens[:, 1:]``.
        """
        patches, centres = self.group(xyz)
        tokens = self.patch_embed(patches)  # (B, G, dim)
        b = tokens.shape[0]
        x = torch.cat([self.cls_token.expand(b, -1, -1), tokens], dim=1)
        pos = torch.cat([self.cls_pos.expand(b, -1, -1), self.pos_embed(centres)], dim=1)
        for block in self.blocks:
            x = block(x + pos)
        return self.norm(x), centres

    def forward(self, xyz: Tensor) -> Tensor:
        """(B, N, 3) points -> (B, 1 + num_groups, dim) tokens, CLS first."""
        return self.encode(xyz)[0]
