"""The released default 3D-ADLLM reads the question: pinned known-good cases.

Two affordances of one procedural object (seeds 7 and 8, a fixed 2048-point
sample), each asked with its first closed-set question: each mask must find
its own region and the two masks must hardly overlap.  A model that ignores
the question (one mask whatever is asked) gives an overlap of 1 and fails.
Measured with the default released on 2026-12-17 (23:23 UTC): IoU 0.58-0.99,
overlaps 0.00-0.03.  Statistical figures live in benchmarks/ (segmentation).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from affsim import instructions, vocab
from affsim.model.predictor import AffordancePredictor
from affsim.objects import make_object

CHECKPOINT = Path(__file__).resolve().parents[2] / "model" / "checkpoints" / "adllm"
PAIRS = {"Mug": ("grasp", "contain"), "Knife": ("grasp", "cut"), "Chair": ("sit", "support")}


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


@pytest.fixture(scope="module")
def predictor() -> AffordancePredictor:
    return AffordancePredictor.from_checkpoint(CHECKPOINT)


@pytest.mark.real_llm
@pytest.mark.slow
@pytest.mark.parametrize("seed", [7, 8])
@pytest.mark.parametrize("category", sorted(PAIRS))
def test_the_mask_follows_the_question(predictor, category: str, seed: int) -> None:
    sample = make_object(category, seed).sample_points(2048, np.random.default_rng(0))
    points = sample.xyz.astype(np.float32)
    masks = {}
    for aff in PAIRS[category]:
        pool = instructions.instructions(category, aff, "closed", "both")
        masks[aff] = predictor.predict(points, instructions.choose(pool, None, index=0)) >= 0.5
        truth = sample.labels[:, vocab.AFFORDANCE_INDEX[aff]]
        assert _iou(masks[aff], truth) >= 0.5, (
            f"{category} {aff}: IoU {_iou(masks[aff], truth):.2f}"
        )
    a, b = masks.values()
    assert _iou(a, b) <= 0.1, f"{category}: the two questions' masks overlap {_iou(a, b):.2f}"
