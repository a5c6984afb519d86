"""Shared settings of the model tests: a tiny dataset and tiny model configs.

Imported as ``from tests.model.helpers import ...``.
"""

from __future__ import annotations

from pathlib import Path

from affsim.dataset.build import BuildConfig, build

# A 3D-ADLLM small enough to train a few steps in a test: the tiny random Llama
# (SmolLM2's tokenizer), 8 point tokens, a narrow Point Transformer.
TINY_BACKBONE = {"dims": (16, 32), "strides": (1, 4), "blocks": 1, "k": 8, "out_dim": 16}
TINY_TRAIN = {
    "llm": "tiny",
    "point_groups": 8,
    "point_group_size": 16,
    "point_encoder_dim": 32,
    "point_encoder_depth": 1,
    "batch_size": 2,
    "val_items": 4,
    "log_every": 1,
    "warmup_steps": 1,
    "views": ("full",),
}


def build_tiny_dataset(out: Path) -> Path:
    """Mug and Knife, 5 shapes each (train, val and test), 256 points, full + 1 partial view."""
    cfg = BuildConfig(
        out=str(out),
        shapes_per_category=5,
        categories=("Mug", "Knife"),
        views=("full", "partial"),
        n_points=256,
        n_views=1,
        split_fractions=(0.6, 0.2, 0.2),
    )
    build(cfg, progress=False)
    return out
