"""Mask losses of 3D-AffordanceLLM: BCE + Dice, weighted per sample."""

from __future__ import annotations

from typing import Literal

import torch
import torch.nn.functional as F

MaskLoss = Literal["bce+dice", "bce", "dice"]
MASK_LOSSES: tuple[str, ...] = ("bce+dice", "bce", "dice")


def dice_loss(logits: torch.Tensor, target: torch.Tensor, eps: float = 1.0) -> torch.Tensor:
    """Soft Dice loss per sample (LISA's form, smoothing ``eps``).

    Args:
        logits: (B, N) mask logits.
        target: (B, N) in [0, 1].

    Returns:
        (B,) ``1 - (2 |p t| + eps) / (|p| + |t| + eps)``.
    """
    p = logits.sigmoid()
    inter = (p * target).sum(-1)
    return 1 - (2 * inter + eps) / (p.sum(-1) + target.sum(-1) + eps)


def bce_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Binary cross-entropy per sample, averaged over points: (B, N) -> (B,)."""
    return F.binary_cross_entropy_with_logits(logits, target, reduction="none").mean(-1)


def mask_loss(
    logits: torch.Tensor,
    target: torch.Tensor,
    weights: torch.Tensor | None = None,
    kind: MaskLoss = "bce+dice",
) -> torch.Tensor:
    """The weighted mask loss of a batch.

    Args:
        logits: (B, N) mask logits.
        target: (B, N) ground truth in [0, 1].
        weights: (B,) per-sample factor (the asked affordance's unbalanced
            factor); ``None`` weighs every sample 1.
        kind: "bce+dice" (the paper), or one term alone for the ablations.

    Returns:
        Scalar: ``sum_b w_b l_b / B`` (the weights rescale, they do not renormalise,
        so a batch of rare affordances pulls harder).
    """
    if kind not in MASK_LOSSES:
        raise ValueError(f"unknown mask loss {kind!r}; valid: {', '.join(MASK_LOSSES)}")
    per_sample = torch.zeros(logits.shape[0], dtype=logits.dtype, device=logits.device)
    if kind in ("bce+dice", "bce"):
        per_sample = per_sample + bce_loss(logits, target)
    if kind in ("bce+dice", "dice"):
        per_sample = per_sample + dice_loss(logits, target)
    if weights is not None:
        per_sample = per_sample * weights.to(per_sample)
    return per_sample.mean()


def dense_label_loss(logits: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
    """The dense label head's loss: BCE over every (point, label) plus the Dice
    loss of each label present in a cloud.

    BCE alone sat at the label marginal on all 23 categories (most of the 18
    columns are empty for any one cloud, so its gradient is mostly "stay
    negative"); Dice of the present labels is what moved the regions (per
    present label IoU 0.43 after 400 steps, measured with the Point Transformer).

    Args:
        logits: (C, N, L) label logits.
        labels: (C, N, L) in [0, 1].

    Returns:
        Scalar.
    """
    bce, dice, present = dense_label_parts(logits, labels)
    return bce + dice / present.clamp(min=1)


def dense_label_parts(
    logits: torch.Tensor, labels: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The parts of :func:`dense_label_loss` over different normalisers.

    A distributed step (:mod:`affsim.model.train_dist`) weighs each rank's
    part by its share of the normaliser: the BCE is a mean over clouds (all
    of the same N and L), the Dice a mean over the labels present in a cloud,
    whose count differs between shards.

    Returns:
        The BCE (scalar), the sum of the present labels' Dice losses (scalar)
        and the number of present labels (scalar, long).
    """
    bce = F.binary_cross_entropy_with_logits(logits, labels)
    p = logits.sigmoid()
    present = labels.sum(1) > 0  # (C, L)
    dice = 1 - (2 * (p * labels).sum(1) + 1) / (p.sum(1) + labels.sum(1) + 1)
    return bce, (dice * present).sum(), present.sum()
