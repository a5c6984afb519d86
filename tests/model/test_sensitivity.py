"""Question sensitivity: mask overlap and swapped mIoU on hand-made masks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from affsim.model.sensitivity import mask_overlap, question_sensitivity, swap_affordance

# Two items of a 6-point cloud: item 0 asks grasp (region A), whose shape also
# has pour (region B); item 1 asks pour (B), swapped to grasp (A).
A = np.array([1, 1, 0, 0, 0, 0], bool)
B = np.array([0, 1, 1, 1, 0, 0], bool)
OWN_GT = np.stack([A, B])
SWAP_GT = np.stack([B, A])
AFFS, CATS = ["grasp", "pour"], ["Mug", "Mug"]


def test_mask_overlap_by_hand() -> None:
    assert mask_overlap(A, B)[0] == pytest.approx(1 / 4)  # {1} of {0, 1, 2, 3}
    assert mask_overlap(A, A)[0] == 1.0
    empty = np.zeros(6, bool)
    assert mask_overlap(empty, empty)[0] == 1.0  # identical masks, even empty ones
    assert mask_overlap(A, empty)[0] == 0.0
    assert mask_overlap(OWN_GT, SWAP_GT).tolist() == [0.25, 0.25]
    with pytest.raises(ValueError, match="same"):
        mask_overlap(A, np.zeros(5, bool))


def test_swap_affordance_is_deterministic_and_never_the_own() -> None:
    present = ("pour", "grasp", "contain")
    picks = [swap_affordance("grasp", present, i) for i in range(4)]
    assert picks == ["contain", "pour", "contain", "pour"]
    assert swap_affordance("grasp", ("grasp",), 3) is None
    assert swap_affordance("grasp", (), 0) is None


def test_a_predictor_that_ignores_the_question() -> None:
    # the same mask whatever is asked: the whole handle-and-body blob
    blob = np.array([1, 1, 1, 0, 0, 0], np.float32)
    scores = np.stack([blob, blob])
    s = question_sensitivity(scores, scores.copy(), OWN_GT, SWAP_GT, AFFS, CATS)
    assert s.n == 2 and s.overlap == 1.0
    assert s.swapped_miou_c == s.miou_c and s.swapped_miou_i == s.miou_i
    assert s.overlap_gt == pytest.approx(0.25)
    # IoU(blob, A) = 2/3, IoU(blob, B) = 2/4
    assert s.miou_i == pytest.approx((2 / 3 + 2 / 4) / 2)


def test_a_perfect_reader_of_the_question() -> None:
    own, swapped = OWN_GT.astype(np.float32), SWAP_GT.astype(np.float32)
    s = question_sensitivity(own, swapped, OWN_GT, SWAP_GT, AFFS, CATS)
    assert s.miou_c == 1.0 and s.miou_i == 1.0
    assert s.overlap == pytest.approx(s.overlap_gt) == pytest.approx(0.25)
    # its swapped answers are the other region: IoU(B, A) = 1/4 per item and per class
    assert s.swapped_miou_i == pytest.approx(0.25) and s.swapped_miou_c == pytest.approx(0.25)
    assert s.as_dict()["n"] == 2


def test_no_items_and_bad_shapes() -> None:
    empty = np.zeros((0, 6))
    s = question_sensitivity(empty, empty, empty, empty, [], [])
    assert s.n == 0 and math.isnan(s.overlap)
    with pytest.raises(ValueError, match=r"\(B, N\)"):
        question_sensitivity(OWN_GT[0], OWN_GT[0], OWN_GT[0], OWN_GT[0], AFFS, CATS)
    with pytest.raises(ValueError, match="2 items but 1 affordances"):
        question_sensitivity(OWN_GT, OWN_GT, OWN_GT, SWAP_GT, ["grasp"], CATS)
