"""The settings of ``affsim eval-seg``: its config, its report's name and path, its arguments.

:class:`EvalSegConfig` (validated, with the JSON path :attr:`EvalSegConfig.out_path`
named after what is evaluated), :func:`checkpoint_name`, :func:`check_output`
(never replace an earlier report by accident) and :func:`config_from_args`.
"""

from __future__ import annotations

import argparse
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from affsim.dataset.build import VIEWS
from affsim.instructions import INSTRUCTION_SPLITS, STYLES
from affsim.model.metrics import DEFAULT_THRESHOLD
from affsim.plugins import predictor_label, spec_name
from affsim.vocab import SPLITS


@dataclass(frozen=True)
class EvalSegConfig:
    """``affsim eval-seg``."""

    checkpoint: str | None = None  # checkpoint of a trained model (or give predictor)
    data: str = ""  # folder of a built affsim dataset
    split: str = "test"  # shape split: train, val or test
    views: tuple[str, ...] = ("full",)  # "full" and/or "partial" (every partial view)
    instruction_split: str | None = None  # train/closed/paraphrase/open; None: closed off train
    style: str = "both"  # questions: reasoning, template or both
    threshold: float = DEFAULT_THRESHOLD  # binary mask = scores >= threshold
    batch_size: int = 8  # clouds per predict_batch call
    max_items: int | None = None  # evaluate only the first N items (a quick look)
    # JSON path; None: reports/eval-seg/{name}_{split}.json (see out_path)
    out: str | None = None
    device: str = "cpu"  # torch device of the model
    # instead of a checkpoint: "MODULE:FACTORY" / "PATH.py:FACTORY" (called with
    # predictor_kwargs), or a predictor object itself (the Python API)
    predictor: Any = None
    predictor_kwargs: dict[str, Any] = field(default_factory=dict)  # the factory's kwargs (JSON)
    overwrite: bool = False  # replace an existing out_path (else an existing one is an error)

    def __post_init__(self) -> None:
        if (self.checkpoint is None) == (self.predictor is None):
            raise ValueError(
                "give exactly one of checkpoint (--checkpoint) and predictor (--predictor), got "
                f"checkpoint={self.checkpoint!r}, predictor={self.predictor!r}"
            )
        names = ("data", "device") if self.checkpoint is None else ("checkpoint", "data", "device")
        for name in names:
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise ValueError(f"{name} must be a non-empty string, got {value!r}")
        if isinstance(self.predictor, str) and not self.predictor:
            raise ValueError("predictor must be a non-empty MODULE:FACTORY string, got ''")
        if self.predictor_kwargs and not isinstance(self.predictor, str):
            raise ValueError(
                f"predictor_kwargs {self.predictor_kwargs!r} need a MODULE:FACTORY predictor"
            )
        json.dumps(self.predictor_kwargs)  # JSON-serialisable: fail early if not
        if self.split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {self.split!r}")
        views = (self.views,) if isinstance(self.views, str) else tuple(self.views)
        if not views or any(v not in VIEWS for v in views):
            raise ValueError(f"views must be a non-empty subset of {VIEWS}, got {self.views!r}")
        object.__setattr__(self, "views", views)
        if self.instruction_split is not None and self.instruction_split not in INSTRUCTION_SPLITS:
            raise ValueError(
                f"instruction_split must be one of {INSTRUCTION_SPLITS} or None, got {self.instruction_split!r}"
            )
        if self.style not in STYLES:
            raise ValueError(f"style must be one of {STYLES}, got {self.style!r}")
        if not isinstance(self.threshold, (int, float)) or not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"threshold must be in [0, 1], got {self.threshold!r}")
        if not isinstance(self.batch_size, int) or self.batch_size <= 0:
            raise ValueError(f"batch_size must be a positive integer, got {self.batch_size!r}")
        if self.max_items is not None and (
            not isinstance(self.max_items, int) or self.max_items <= 0
        ):
            raise ValueError(
                f"max_items must be a positive integer or None, got {self.max_items!r}"
            )

    @property
    def questions(self) -> str:
        """The instruction split asked: given, or closed (train on the train split)."""
        return self.instruction_split or ("train" if self.split == "train" else "closed")

    @property
    def out_path(self) -> Path:
        """Where the JSON goes: ``out``, or a name of what made it.

        ``reports/eval-seg/{name}_{split}.json``, with the views, the questions,
        the question style and ``first{max_items}`` added where they are not the
        defaults (full; closed, or train on the train split; both; all items).
        """
        if self.out is not None:
            return Path(self.out)
        parts = [self.name, self.split]
        if self.views != ("full",):
            parts.append("+".join(self.views))
        if self.questions != ("train" if self.split == "train" else "closed"):
            parts.append(self.questions)
        if self.style != "both":
            parts.append(self.style)
        if self.max_items is not None:
            parts.append(f"first{self.max_items}")
        safe = re.sub(r"[^\w.+-]+", "_", "_".join(parts)).strip("_.") or "predictor"
        return Path("reports/eval-seg") / f"{safe}.json"

    @property
    def name(self) -> str:
        """What is evaluated: the checkpoint's name, ``module.Factory`` or the predictor's name."""
        if self.checkpoint is not None:
            return checkpoint_name(self.checkpoint)
        if isinstance(self.predictor, str):
            return spec_name(self.predictor)
        return predictor_label(self.predictor)


# Folder (or file) names that say nothing of the model: the folder above names it.
_GENERIC_CHECKPOINT_NAMES = (
    "checkpoint",
    "checkpoints",
    "best",
    "last",
    "latest",
    "final",
    "model",
    "config",
    "train_state",
)


def checkpoint_name(path: str | Path) -> str:
    """A checkpoint's name for reports: its folder's name (``model/checkpoints/adllm`` -> adllm).

    A training run's ``runs/r1/checkpoint`` is ``r1``, a file of a checkpoint
    folder (``.../adllm/model.safetensors``) names the folder, and any other
    file its stem.
    """
    p = Path(path)
    for _ in range(2):  # runs/r1/checkpoint/model.safetensors -> checkpoint -> r1
        if _bare(p).lower() in _GENERIC_CHECKPOINT_NAMES and p.parent.name:
            p = p.parent
    return _bare(p) or str(path)


def _bare(p: Path) -> str:
    # a weights file loses its suffix; a folder keeps its dots (adllm.v2)
    return (
        p.stem if p.suffix in (".safetensors", ".json", ".pt", ".pth", ".bin", ".ckpt") else p.name
    )


def check_output(cfg: EvalSegConfig) -> None:
    """Refuse to replace an earlier evaluation's JSON unless ``cfg.overwrite``.

    Raises:
        FileExistsError: naming ``--overwrite``.
    """
    if not cfg.overwrite and cfg.out_path.exists():
        raise FileExistsError(
            f"{cfg.out_path} exists (an earlier evaluation's results): give --overwrite "
            "(overwrite=True) to replace it, or another --out (eval-seg reruns in full)"
        )


# ------------------------------------------------------------------ the CLI
# (the arguments are defined in model.commands, which the affsim CLI loads)


def config_from_args(args: argparse.Namespace) -> EvalSegConfig:
    """The EvalSegConfig of parsed ``eval-seg`` arguments."""
    try:
        predictor_kwargs = json.loads(getattr(args, "predictor_kwargs", None) or "{}")
    except json.JSONDecodeError as err:
        raise ValueError(f"--predictor-kwargs is not valid JSON: {err}") from None
    if not isinstance(predictor_kwargs, dict):
        raise ValueError(f"--predictor-kwargs must be a JSON object, got {args.predictor_kwargs!r}")
    return EvalSegConfig(
        checkpoint=args.checkpoint,
        predictor=getattr(args, "predictor", None),
        predictor_kwargs=predictor_kwargs,
        data=args.data,
        split=args.split,
        views=tuple(v for v in args.views.split(",") if v),
        instruction_split=args.instruction_split,
        style=args.style,
        threshold=args.threshold,
        batch_size=args.batch_size,
        max_items=args.max_items,
        out=args.out,
        device=args.device,
        overwrite=bool(getattr(args, "overwrite", False)),
    )
