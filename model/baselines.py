"""Baselines measured against 3D-ADLLM, on the same data and metrics.

* :class:`OpenAdModel`, OpenAD-style (Nguyen et al., 2023): dense point
  features projected into the sentence-embedding space; a point's score for a
  text is the cosine similarity to the text's embedding, scaled by a learned
  temperature.  ``classify`` labels every point with one of the 18 affordance
  names or "none"; for a free-language instruction the question's own
  embedding competes with the embedding of "none" (a two-way softmax), so the
  same model answers both name queries and questions.
* :class:`ClosedSetSegmenter`: a label head with 18 per-point sigmoid outputs
  (one per affordance) and a question classifier on the frozen sentence
  embedding; the mask for a question is the classifier-weighted mix of the
  label maps.  It can only ever answer with the 18 trained affordances.

Both reuse the point backbones of :mod:`affsim.model.backbones` and take frozen text
features (all-MiniLM-L6-v2, :class:`affsim.model.text_encoder.TextEncoder`) as input.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from affsim import vocab
from affsim.model.backbones import build_backbone
from affsim.model.rops import TEXT_DIM, mlp

CLASS_TEXTS: tuple[str, ...] = ("none", *(vocab.display_name(a) for a in vocab.AFFORDANCES))


@dataclass(frozen=True)
class BaselineConfig:
    """Shape of a baseline."""

    kind: str = "openad"  # "openad" or "closed_set"
    backbone: str = "dgcnn"  # "pointnet2" or "dgcnn" (OpenAD's two), or "point_transformer"
    backbone_overrides: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in BASELINES:
            raise ValueError(f"unknown baseline {self.kind!r}; valid: {', '.join(BASELINES)}")

    def to_dict(self) -> dict:
        return asdict(self)


class OpenAdModel(nn.Module):
    """``forward(xyz (B, N, 3), text_features (B, 384)) -> logits (B, N)``.

    ``class_features`` (19, 384) are the embeddings of :data:`CLASS_TEXTS`
    ("none" first), computed once by the caller's text encoder and kept as a
    buffer so that a checkpoint carries them.
    """

    def __init__(self, cfg: BaselineConfig, class_features: torch.Tensor) -> None:
        super().__init__()
        self.cfg = cfg
        self.backbone = build_backbone(cfg.backbone, **cfg.backbone_overrides)
        self.point_proj = mlp(self.backbone.out_dim, TEXT_DIM, TEXT_DIM)
        # OpenAD starts the temperature at CLIP's 1/0.07.
        self.log_scale = nn.Parameter(torch.tensor(math.log(1 / 0.07)))
        self.register_buffer("class_features", F.normalize(class_features.float(), dim=-1))

    def point_embeddings(self, xyz: torch.Tensor) -> torch.Tensor:
        """(B, N, 3) -> (B, N, 384) unit-length point embeddings."""
        return F.normalize(self.point_proj(self.backbone(xyz)), dim=-1)

    def forward(
        self, xyz: torch.Tensor, text_features: torch.Tensor, cloud: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Mask logits (B, N); with ``cloud`` (B,) the clouds xyz (C, N, 3) are
        embedded once each and shared by their prompts."""
        phi = self.point_embeddings(xyz)
        if cloud is not None:
            phi = phi[cloud]
        t = F.normalize(text_features.to(phi), dim=-1)
        cos_text = torch.einsum("bnd,bd->bn", phi, t)
        cos_none = phi @ self.class_features[0].to(phi)
        # log(p_text / p_none) of the two-way softmax over {text, "none"}.
        return self.log_scale.exp() * (cos_text - cos_none)

    def classify(self, xyz: torch.Tensor) -> torch.Tensor:
        """Per-point class logits over :data:`CLASS_TEXTS`: (B, N, 3) -> (B, N, 19)."""
        return self.log_scale.exp() * self.point_embeddings(xyz) @ self.class_features.T


class ClosedSetSegmenter(nn.Module):
    """``forward(xyz, text_features) -> logits (B, N)``; see the module docstring."""

    def __init__(self, cfg: BaselineConfig, class_features: torch.Tensor | None = None) -> None:
        super().__init__()
        self.cfg = cfg
        self.backbone = build_backbone(cfg.backbone, **cfg.backbone_overrides)
        self.label_head = mlp(self.backbone.out_dim, self.backbone.out_dim, vocab.NUM_AFFORDANCES)
        self.question_head = mlp(TEXT_DIM, TEXT_DIM, vocab.NUM_AFFORDANCES)

    def label_logits(self, xyz: torch.Tensor) -> torch.Tensor:
        """(B, N, 3) -> (B, N, 18) per-affordance logits."""
        return self.label_head(self.backbone(xyz))

    def question_logits(self, text_features: torch.Tensor) -> torch.Tensor:
        """(B, 384) -> (B, 18): which affordance a question asks for."""
        return self.question_head(text_features)

    @staticmethod
    def combine(label_logits: torch.Tensor, question_logits: torch.Tensor) -> torch.Tensor:
        """Mask logits (B, N) of the classifier-weighted mix of the label maps."""
        mix = question_logits.softmax(-1).to(label_logits)
        p = torch.einsum("bnc,bc->bn", label_logits.sigmoid(), mix).clamp(1e-6, 1 - 1e-6)
        return torch.logit(p)

    def forward(
        self, xyz: torch.Tensor, text_features: torch.Tensor, cloud: torch.Tensor | None = None
    ) -> torch.Tensor:
        labels = self.label_logits(xyz)
        if cloud is not None:
            labels = labels[cloud]
        return self.combine(labels, self.question_logits(text_features.to(xyz)))


BASELINES = {"openad": OpenAdModel, "closed_set": ClosedSetSegmenter}


def build_baseline(cfg: BaselineConfig, class_features: torch.Tensor) -> nn.Module:
    """The baseline of ``cfg.kind`` (class_features: (19, 384) embeddings of CLASS_TEXTS)."""
    return BASELINES[cfg.kind](cfg, class_features)
