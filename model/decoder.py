"""The Affordance Decoder f_AFD: two-way cross-attention, then a per-point mask.

A small SAM-style two-way transformer.  The tokens are a learnable mask query
plus the prompt (the projected <AFF> hidden state for 3D-ADLLM, or a projected
text feature for ROPS); the keys are the dense per-point features of the point
backbone with a positional encoding of their coordinates.  Each layer lets the
tokens attend to the points and the points attend back, so the point features
become instruction-specific; the mask logit of a point is the dot product of
the refined mask query with its refined feature, plus two terms:

* **a direct term** ``<W_q prompt, MLP(feature_i)>``: the prompt read against
  each point's backbone feature before attention mixes the points.  Without it
  the mask path did not start: overfitting 512 ROPS items of three categories
  (batch 8, 1024 points), the two-way decoder alone kept its mask loss flat at
  the prior for 200 steps at lr 3e-3 while a dense label head on the same
  backbone features fell from 0.63 to 0.03 BCE (the features were good, the
  decoder could not read them), and at lr 1e-3 it left the plateau only after
  ~70 steps; with the direct term the mask IoU was 0.45 at step 100 and 0.71
  at step 200.  Our reading: every point's feature in the two-way layers gets
  the same token mixture added and is then layer-normalised, so at the start
  the final keys differ little between points and the query's gradient mostly
  moves the overall level.
* **a learned bias**: asked regions cover a minority of the points (about a
  fifth on the procedural library), so logits that start around 0 first spend
  their steps on "predict nothing" (BCE falls, Dice does not).  The trainer
  sets the bias to the log-odds of the training data's region share before
  the first step (:meth:`AffordanceDecoder.set_prior`).

Both are switched by the config (``direct``, ``logit_bias``); checkpoints
written before them have neither.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn


@dataclass(frozen=True)
class AffordanceDecoderConfig:
    """Shape of the Affordance Decoder."""

    point_dim: int = 64  # width of the backbone's per-point features (input)
    dim: int = 128  # width of tokens and points inside the decoder
    depth: int = 2  # two-way layers (the paper: 2)
    heads: int = 4  # attention heads
    mlp_dim: int = 256  # hidden width of the token MLP
    fourier_features: int = 32  # frequencies of the coordinate encoding
    logit_bias: bool = True  # a learned bias on the logits (see the module docstring)
    direct: bool = True  # the direct prompt . feature term (see the module docstring)

    def __post_init__(self) -> None:
        for name in ("point_dim", "dim", "depth", "heads", "mlp_dim", "fourier_features"):
            if getattr(self, name) < 1:
                raise ValueError(
                    f"AffordanceDecoderConfig.{name} must be >= 1, got {getattr(self, name)}"
                )
        if self.dim % self.heads:
            raise ValueError(f"dim {self.dim} must be divisible by heads {self.heads}")


class FourierPositionEncoding(nn.Module):
    """Random Fourier features of xyz (fixed, a buffer), then a linear map: (B,N,3) -> (B,N,D)."""

    def __init__(self, num_features: int, dim: int) -> None:
        super().__init__()
        gen = torch.Generator().manual_seed(0)  # a fixed basis: part of the architecture
        self.register_buffer("basis", torch.randn(3, num_features, generator=gen) * math.pi)
        self.proj = nn.Linear(2 * num_features, dim)

    def forward(self, xyz: torch.Tensor) -> torch.Tensor:
        phase = xyz @ self.basis.to(xyz.dtype)
        return self.proj(torch.cat([phase.sin(), phase.cos()], dim=-1))


class TwoWayLayer(nn.Module):
    """Token self-attention, token->point, token MLP, point->token attention."""

    def __init__(self, dim: int, heads: int, mlp_dim: int, skip_first_pe: bool) -> None:
        super().__init__()
        self.self_attn = nn.MultiheadAttention(dim, heads, batch_first=True)
        self.token_to_point = nn.MultiheadAttention(dim, heads, batch_first=True)
        self.point_to_token = nn.MultiheadAttention(dim, heads, batch_first=True)
        self.mlp = nn.Sequential(nn.Linear(dim, mlp_dim), nn.GELU(), nn.Linear(mlp_dim, dim))
        self.norms = nn.ModuleList(nn.LayerNorm(dim) for _ in range(4))
        self.skip_first_pe = skip_first_pe

    def forward(
        self,
        tokens: torch.Tensor,
        token_pe: torch.Tensor,
        points: torch.Tensor,
        point_pe: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        if self.skip_first_pe:
            # SAM: the first layer replaces the tokens by their self-attention
            # (their positional code is the tokens themselves at that point).
            tokens = self.self_attn(tokens, tokens, tokens, need_weights=False)[0]
        else:
            q = tokens + token_pe
            tokens = tokens + self.self_attn(q, q, tokens, need_weights=False)[0]
        tokens = self.norms[0](tokens)
        q, k = tokens + token_pe, points + point_pe
        tokens = self.norms[1](tokens + self.token_to_point(q, k, points, need_weights=False)[0])
        tokens = self.norms[2](tokens + self.mlp(tokens))
        q, k = tokens + token_pe, points + point_pe
        points = self.norms[3](points + self.point_to_token(k, q, tokens, need_weights=False)[0])
        return tokens, points


class AffordanceDecoder(nn.Module):
    """Per-point mask logits from point features and prompt tokens.

    ``forward(point_feats (B, N, point_dim), xyz (B, N, 3), prompt (B, P, dim))
    -> logits (B, N)``.
    """

    def __init__(self, cfg: AffordanceDecoderConfig) -> None:
        super().__init__()
        self.cfg = cfg
        d = cfg.dim
        self.point_in = nn.Sequential(nn.Linear(cfg.point_dim, d), nn.LayerNorm(d))
        self.position = FourierPositionEncoding(cfg.fourier_features, d)
        self.mask_query = nn.Parameter(torch.randn(1, 1, d) * 0.02)
        self.layers = nn.ModuleList(
            TwoWayLayer(d, cfg.heads, cfg.mlp_dim, skip_first_pe=i == 0) for i in range(cfg.depth)
        )
        self.final_attn = nn.MultiheadAttention(d, cfg.heads, batch_first=True)
        self.final_norm = nn.LayerNorm(d)
        self.query_head = nn.Sequential(nn.Linear(d, d), nn.GELU(), nn.Linear(d, d))
        self.point_head = nn.Sequential(nn.Linear(d, d), nn.GELU(), nn.Linear(d, d))
        if cfg.direct:
            self.direct_query = nn.Linear(d, d)
            self.direct_key = nn.Sequential(nn.Linear(cfg.point_dim, d), nn.GELU(), nn.Linear(d, d))
        # A buffer when disabled, so the forward pass is one code path.
        if cfg.logit_bias:
            self.logit_bias = nn.Parameter(torch.zeros(()))
        else:
            self.register_buffer("logit_bias", torch.zeros(()), persistent=False)

    @torch.no_grad()
    def set_prior(self, share: float) -> None:
        """Start the logits at the log-odds of a region share in (0, 1)."""
        if not self.cfg.logit_bias:
            raise ValueError("this decoder has no logit bias (AffordanceDecoderConfig.logit_bias)")
        if not 0.0 < share < 1.0:
            raise ValueError(f"a region share must be in (0, 1), got {share!r}")
        self.logit_bias.fill_(math.log(share / (1.0 - share)))

    def forward(
        self, point_feats: torch.Tensor, xyz: torch.Tensor, prompt: torch.Tensor
    ) -> torch.Tensor:
        if prompt.ndim != 3 or prompt.shape[-1] != self.cfg.dim:
            raise ValueError(f"prompt must be (B, P, {self.cfg.dim}), got {tuple(prompt.shape)}")
        b = point_feats.shape[0]
        points = self.point_in(point_feats)
        point_pe = self.position(xyz)
        tokens = torch.cat([self.mask_query.expand(b, -1, -1), prompt], dim=1)
        token_pe = tokens
        for layer in self.layers:
            tokens, points = layer(tokens, token_pe, points, point_pe)
        q, k = tokens + token_pe, points + point_pe
        tokens = self.final_norm(tokens + self.final_attn(q, k, points, need_weights=False)[0])
        query = self.query_head(tokens[:, 0])  # (B, D)
        keys = self.point_head(points)  # (B, N, D)
        logits = torch.einsum("bd,bnd->bn", query, keys)
        if self.cfg.direct:
            direct_q = self.direct_query(prompt.mean(dim=1))  # (B, D)
            logits = logits + torch.einsum("bd,bnd->bn", direct_q, self.direct_key(point_feats))
        return logits / math.sqrt(self.cfg.dim) + self.logit_bias
