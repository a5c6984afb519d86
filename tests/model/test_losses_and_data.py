"""Mask losses, unbalanced factors and batch collation, on hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from affsim import vocab
from affsim.model.data import normalize_points, unbalanced_factors
from affsim.model.losses import bce_loss, dice_loss, mask_loss


def test_dice_of_a_perfect_and_a_disjoint_prediction() -> None:
    target = torch.tensor([[1.0, 1.0, 0.0, 0.0]])
    perfect = torch.tensor([[50.0, 50.0, -50.0, -50.0]])
    disjoint = -perfect
    assert dice_loss(perfect, target, eps=0.0).item() == pytest.approx(0.0, abs=1e-6)
    assert dice_loss(disjoint, target, eps=0.0).item() == pytest.approx(1.0, abs=1e-6)
    # p = 0.5 everywhere: 1 - 2*1 / (2 + 2) = 0.5 with eps 0
    half = torch.zeros(1, 4)
    assert dice_loss(half, target, eps=0.0).item() == pytest.approx(0.5)


def test_bce_of_zero_logits_is_log_two() -> None:
    assert bce_loss(torch.zeros(2, 5), torch.ones(2, 5)).tolist() == pytest.approx(
        [math.log(2)] * 2
    )


def test_mask_loss_weights_and_variants() -> None:
    logits = torch.tensor([[0.0, 0.0], [0.0, 0.0]])
    target = torch.tensor([[1.0, 0.0], [1.0, 1.0]])
    bce = math.log(2)
    dice0 = 1 - (2 * 0.5 + 1) / (1 + 1 + 1)  # sample 0: p sum 1, t sum 1, inter 0.5
    dice1 = 1 - (2 * 1.0 + 1) / (1 + 2 + 1)
    both = mask_loss(logits, target, kind="bce+dice").item()
    assert both == pytest.approx(((bce + dice0) + (bce + dice1)) / 2)
    assert mask_loss(logits, target, kind="bce").item() == pytest.approx(bce)
    assert mask_loss(logits, target, kind="dice").item() == pytest.approx((dice0 + dice1) / 2)
    weighted = mask_loss(logits, target, torch.tensor([2.0, 0.0]), kind="dice").item()
    assert weighted == pytest.approx(2 * dice0 / 2)
    with pytest.raises(ValueError, match="unknown mask loss"):
        mask_loss(logits, target, kind="focal")


def test_unbalanced_factors_follow_the_paper() -> None:
    counts = np.zeros(19, dtype=np.int64)
    counts[0] = 1600  # background
    counts[1 + vocab.AFFORDANCE_INDEX["grasp"]] = 100
    counts[1 + vocab.AFFORDANCE_INDEX["cut"]] = 1600
    w = unbalanced_factors(counts)
    assert w[vocab.AFFORDANCE_INDEX["grasp"]] == pytest.approx(2.0)  # (1600/100)^(1/4)
    assert w[vocab.AFFORDANCE_INDEX["cut"]] == pytest.approx(1.0)
    # absent affordances take the largest weight of the present ones
    assert w[vocab.AFFORDANCE_INDEX["sit"]] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="shape"):
        unbalanced_factors(np.ones(18))


def test_normalize_points_centres_into_the_unit_sphere() -> None:
    pts = torch.tensor([[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 1.0, 0.0]]]) + 5.0
    out = normalize_points(pts)
    assert out.norm(dim=-1).max().item() == pytest.approx(1.0)
    centre = (out.amax(1) + out.amin(1)) / 2
    assert torch.allclose(centre, torch.zeros(1, 3), atol=1e-6)
    with pytest.raises(ValueError, match=r"\(B, N, 3\)"):
        normalize_points(torch.zeros(4, 3))


def test_dense_label_loss_counts_dice_of_present_labels_only() -> None:
    from affsim.model.losses import dense_label_loss

    labels = torch.zeros(1, 10, 3)
    labels[0, :4, 1] = 1  # only label 1 is present
    good = torch.full((1, 10, 3), -20.0)
    good[0, :4, 1] = 20.0
    assert float(dense_label_loss(good, labels)) < 1e-3
    # predicting an absent label costs BCE, but no Dice term of its own
    wrong = good.clone()
    wrong[0, :, 2] = 20.0
    bce_only = torch.nn.functional.binary_cross_entropy_with_logits(wrong, labels)
    assert float(dense_label_loss(wrong, labels)) == pytest.approx(float(bce_only), abs=1e-3)
    # missing the present label costs its Dice (about 1) on top of BCE
    miss = torch.full((1, 10, 3), -20.0)
    assert float(dense_label_loss(miss, labels)) > 1.0
