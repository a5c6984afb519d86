"""The fixtures the checkpoint, dataset and CLI cases need: a tiny dataset and a
one-step tiny-LLM training run, built once per run and copied into a case's
work folder (the child finds them through ``AFFSIM_BAD_INPUTS_FIXTURES``)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path


def fixture_build(root: Path) -> dict:
    """The ``BuildConfig`` fields of the tiny fixture dataset at ``root``."""
    return {
        "out": str(root),
        "shapes_per_category": 5,
        "categories": ("Mug", "Knife"),
        "views": ("full", "partial"),
        "n_points": 256,
        "n_views": 1,
        "split_fractions": (0.6, 0.2, 0.2),
    }


def copy_fixture(work: Path, name: str) -> Path:
    """Copy the fixture ``name`` (``dataset`` or ``run``) into ``work``; the copy."""
    src = Path(os.environ["AFFSIM_BAD_INPUTS_FIXTURES"]) / name
    dst = work / name
    shutil.copytree(src, dst)
    return dst


def prepare_fixtures(root: Path) -> Path:
    """A tiny dataset and a one-step tiny-LLM training run (its checkpoint) under ``root``."""
    from affsim.dataset.build import BuildConfig, build

    root.mkdir(parents=True, exist_ok=True)
    ds = root / "dataset"
    if not (ds / "manifest.json").exists():
        build(BuildConfig(**fixture_build(ds)), progress=False)
    run = root / "run"
    if not (run / "checkpoint" / "config.json").exists():
        from affsim.model.train import run_train
        from affsim.model.train_config import TrainConfig

        run_train(
            TrainConfig(
                data=str(ds),
                out=str(run),
                llm="tiny",
                no_rops=True,
                steps=1,
                batch_size=2,
                val_items=2,
                warmup_steps=1,
                views=("full",),
                point_groups=8,
                point_group_size=16,
                point_encoder_dim=32,
                point_encoder_depth=1,
                threads=1,
                backbone_overrides={
                    "dims": (16, 32),
                    "strides": (1, 4),
                    "blocks": 1,
                    "k": 8,
                    "out_dim": 16,
                },
            ),
            progress=False,
        )
    return root
