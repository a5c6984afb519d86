"""Stage 1 of 3D-ADLLM: Referring Object Part Segmentation (ROPS).

The point backbone f_PB and the Affordance Decoder f_AFD learn to segment the
part that a referring expression names ("the handle of the mug"), prompted by
the frozen sentence embedding of the expression instead of an LLM hidden state.
Stage 2 (IRAS) starts its backbone and decoder from these weights.

Beside the referred part's mask, the segmenter can carry a dense head: a linear
map from the backbone's per-point features to the 18 affordance labels of
every point, trained with BCE (``dense_head``).  One referred part per sample
is a sparse signal for a backbone that starts from random weights: on all 23
categories the mask loss alone sat on the "predict nothing" plateau for
hundreds of steps.  The dense head supervises every point of every cloud, and
the labels it learns are the regions stage 2 asks about (3D-ADLLM can route
its prompt through them, see :mod:`affsim.model.adllm`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch
from torch import nn

from affsim.model.backbones import build_backbone
from affsim.model.decoder import AffordanceDecoder, AffordanceDecoderConfig
from affsim.vocab import NUM_AFFORDANCES

TEXT_DIM = 384  # all-MiniLM-L6-v2


@dataclass(frozen=True)
class SegmenterConfig:
    """Point backbone + Affordance Decoder, shared by ROPS and 3D-ADLLM."""

    backbone: str = "point_transformer"  # a name of model.backbones.BACKBONES
    backbone_overrides: dict = field(default_factory=dict)  # config fields of that backbone
    decoder_dim: int = 128  # width inside the decoder
    decoder_depth: int = 2  # two-way layers
    decoder_heads: int = 4
    # A learned bias on the mask logits, started at the region prior (see
    # model.decoder); checkpoints written before it existed have none.
    logit_bias: bool = True
    # A per-point affordance-label head on the backbone (see the module docstring).
    dense_head: bool = True
    # The decoder's direct prompt . feature term (model.decoder).
    direct: bool = True

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> SegmenterConfig:
        """A stored config; a field it lacks predates that field and takes the
        value that reproduces the architecture it was written with."""
        return cls(**{**LEGACY_SEGMENTER, **d})


LEGACY_SEGMENTER = {"logit_bias": False, "dense_head": False, "direct": False}


@dataclass(frozen=True, eq=False)
class SegmenterOutput:
    """Mask logits (B, N) and, with a dense head, label logits (B, N, 18)."""

    mask_logits: torch.Tensor
    dense_logits: torch.Tensor | None


class PointSegmenter(nn.Module):
    """``backbone`` (dense per-point features) + ``decoder`` (mask from a prompt)."""

    def __init__(self, cfg: SegmenterConfig) -> None:
        super().__init__()
        self.backbone = build_backbone(cfg.backbone, **cfg.backbone_overrides)
        self.decoder = AffordanceDecoder(
            AffordanceDecoderConfig(
                point_dim=self.backbone.out_dim,
                dim=cfg.decoder_dim,
                depth=cfg.decoder_depth,
                heads=cfg.decoder_heads,
                logit_bias=cfg.logit_bias,
                direct=cfg.direct,
            )
        )
        self.dense = nn.Linear(self.backbone.out_dim, NUM_AFFORDANCES) if cfg.dense_head else None
        self.backbone_frozen = False

    def freeze_backbone(self) -> None:
        """Stop training the backbone: no gradients, BatchNorm statistics fixed,
        and its forward pass runs without building a graph (a cheaper step)."""
        self.backbone_frozen = True
        self.backbone.requires_grad_(False)
        self.backbone.eval()

    def train(self, mode: bool = True) -> PointSegmenter:
        super().train(mode)
        if self.backbone_frozen:
            self.backbone.eval()
        return self

    def dense_logits(self, xyz: torch.Tensor) -> torch.Tensor:
        """The dense head's label logits (C, N, 18) of normalised clouds (C, N, 3)."""
        if self.dense is None:
            raise ValueError("this segmenter has no dense head (SegmenterConfig.dense_head)")
        if self.backbone_frozen:
            with torch.no_grad():
                return self.dense(self.backbone(xyz))
        return self.dense(self.backbone(xyz))

    def segment(
        self, xyz: torch.Tensor, prompt: torch.Tensor, cloud: torch.Tensor | None = None
    ) -> SegmenterOutput:
        """Mask logits and the dense head's label logits.

        Args:
            xyz: (C, N, 3) normalised clouds.
            prompt: (B, P, decoder_dim), one per mask.
            cloud: (B,) long, the cloud of each prompt; None means B == C, one each.

        Returns:
            mask logits (B, N); dense logits (C, N, 18), once per cloud (None
            without the head).
        """
        if self.backbone_frozen:
            with torch.no_grad():
                feats = self.backbone(xyz)
        else:
            feats = self.backbone(xyz)
        dense = None if self.dense is None else self.dense(feats)
        if cloud is not None:
            feats, xyz = feats[cloud], xyz[cloud]
        return SegmenterOutput(self.decoder(feats, xyz, prompt), dense)

    def forward(self, xyz: torch.Tensor, prompt: torch.Tensor) -> torch.Tensor:
        """Mask logits: xyz (B, N, 3) normalised, prompt (B, P, decoder_dim) -> (B, N)."""
        return self.segment(xyz, prompt).mask_logits


def mlp(d_in: int, d_hidden: int, d_out: int) -> nn.Sequential:
    """Two linear layers with a GELU: the projections between modalities."""
    return nn.Sequential(nn.Linear(d_in, d_hidden), nn.GELU(), nn.Linear(d_hidden, d_out))


class RopsModel(nn.Module):
    """ROPS: segment a referred part from text features.

    ``forward(xyz (B, N, 3), text_features (B, 384)) -> logits (B, N)``.
    """

    def __init__(self, cfg: SegmenterConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.segmenter = PointSegmenter(cfg)
        self.text_proj = mlp(TEXT_DIM, cfg.decoder_dim, cfg.decoder_dim)

    def segment(
        self, xyz: torch.Tensor, text_features: torch.Tensor, cloud: torch.Tensor | None = None
    ) -> SegmenterOutput:
        """Mask and dense logits (see :meth:`PointSegmenter.segment`)."""
        return self.segmenter.segment(xyz, self.text_proj(text_features)[:, None], cloud)

    def forward(self, xyz: torch.Tensor, text_features: torch.Tensor) -> torch.Tensor:
        return self.segment(xyz, text_features).mask_logits
