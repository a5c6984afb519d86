"""Evaluate an affordance predictor on an IRAS split: the 3D-AffordanceLLM tables.

``affsim eval-seg --checkpoint C --data DIR --split test --views full,partial``
``affsim eval-seg --predictor ./mypred.py:Factory --data DIR`` (any Predictor)

This module runs the command: it makes the predictor (a checkpoint's, or any
``MODULE:FACTORY``), evaluates it and writes the summary and one record per
item as JSON (atomically).  The pieces, one job per module, are re-exported
here: :mod:`affsim.model.eval_config` (the settings, the report's name),
:mod:`affsim.model.eval_scoring` (score the items, compute the metrics) and
:mod:`affsim.model.eval_tables` (the Markdown tables).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any

from affsim.dataset.reader import IrasDataset
from affsim.io import write_json
from affsim.model.eval_config import EvalSegConfig, check_output, checkpoint_name, config_from_args
from affsim.model.eval_scoring import (
    BatchPredictor,
    SegEvalResult,
    evaluate_predictor,
    predict_items,
)
from affsim.model.eval_tables import format_tables
from affsim.plugins import call_factory

__all__ = [
    "BatchPredictor",
    "EvalSegConfig",
    "SegEvalResult",
    "check_output",
    "checkpoint_name",
    "config_from_args",
    "evaluate_predictor",
    "format_tables",
    "load_predictor",
    "main_from_args",
    "predict_items",
    "run_eval_seg",
]


def load_predictor(spec: str, kwargs: dict[str, Any] | None = None) -> BatchPredictor:
    """``FACTORY(**kwargs)`` of ``MODULE:FACTORY`` or ``PATH.py:FACTORY`` (:mod:`affsim.plugins`).

    Raises:
        ValueError: the spec cannot be resolved, or what it makes has neither
            ``predict_batch`` nor ``predict_items``.
    """
    obj = call_factory(spec, kwargs)
    _check_predictor(obj, spec)
    return obj


def _check_predictor(obj: object, what: str) -> None:
    if not any(callable(getattr(obj, m, None)) for m in ("predict_batch", "predict_items")):
        raise ValueError(
            f"{what} gave a {type(obj).__name__}, which has neither predict_batch(points, "
            "instructions) nor predict_items(points, categories, affordances)"
        )


def run_eval_seg(cfg: EvalSegConfig) -> SegEvalResult:
    """Load the checkpoint's (or make the given) predictor, evaluate it, write the JSON.

    Raises:
        FileNotFoundError: the checkpoint or the dataset does not exist.
        ValueError: the dataset has no items for these settings, or the
            predictor cannot be made.
    """
    if cfg.checkpoint is not None and not Path(cfg.checkpoint).exists():
        raise FileNotFoundError(
            f"--checkpoint {cfg.checkpoint} does not exist (a checkpoint folder holds config.json "
            "and model.safetensors, e.g. model/checkpoints/adllm)"
        )
    if not Path(cfg.data).is_dir():
        raise FileNotFoundError(
            f"--data {cfg.data} is not a folder: build a dataset first (affsim dataset build "
            f"--out {cfg.data}) or give the folder of one"
        )
    check_output(cfg)
    dataset = IrasDataset(
        cfg.data,
        cfg.split,
        views=cfg.views,
        instruction_split=cfg.instruction_split,
        style=cfg.style,
    )
    if len(dataset) == 0:
        raise ValueError(
            f"{cfg.data} has no IRAS items in split {cfg.split!r} with views {list(cfg.views)}"
        )
    if cfg.checkpoint is None:
        predictor = cfg.predictor
        if isinstance(predictor, str):
            predictor = load_predictor(predictor, cfg.predictor_kwargs)
        else:
            _check_predictor(predictor, "predictor")
        source = {
            "predictor_spec": cfg.predictor if isinstance(cfg.predictor, str) else None,
            "predictor_kwargs": cfg.predictor_kwargs,
        }
    else:
        # imported here: it pulls in torch and the model, which the CLI's --help must not
        from affsim.model.predictor import AffordancePredictor

        predictor = AffordancePredictor.from_checkpoint(
            cfg.checkpoint, device=cfg.device, batch_size=cfg.batch_size
        )
        source = {"checkpoint": cfg.checkpoint, "device": cfg.device}
    result = evaluate_predictor(
        predictor,
        dataset,
        threshold=cfg.threshold,
        batch_size=cfg.batch_size,
        max_items=cfg.max_items,
    )
    result = replace(result, settings={**source, "name": cfg.name, **result.settings})
    out = write_json(cfg.out_path, result.as_dict())
    return replace(result, out=Path(out))


def main_from_args(args: argparse.Namespace) -> str:
    """Run ``affsim eval-seg``; returns what to print."""
    result = run_eval_seg(config_from_args(args))
    return f"{format_tables(result)}\n\nwrote {result.out}"
