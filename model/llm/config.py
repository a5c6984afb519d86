"""Which language model 3D-ADLLM loads and how it adapts it (:class:`LlmConfig`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SYSTEM_PROMPT = "Find the part."
"""3D-ADLLM's default system message.  The chat prefix before the point tokens
is 12 tokens with it and 24 with SmolLM2's default ("You are a helpful AI
assistant named SmolLM, trained by Hugging Face"), which says nothing about
the task and costs every training step."""

PAD_TOKEN = "<pad>"
"""Added only when a tokenizer has no pad token of its own."""

BACKENDS: tuple[str, ...] = ("smollm2", "tiny")
DTYPES: tuple[str, ...] = ("float32", "bfloat16", "float16")


@dataclass(frozen=True)
class LlmConfig:
    """Which language model to load and how to adapt it.

    Stored in checkpoints (``to_dict`` / ``from_dict``), so a path backend must
    exist where the checkpoint is loaded.
    """

    # "smollm2" (the offline wheel), "tiny" (random 2-layer Llama for tests) or a
    # path to a local Hugging Face causal-LM folder.
    backend: str = "smollm2"
    # Keep only the first K decoder layers (speed; see the module docstring); None = all.
    num_layers: int | None = None
    # Wrap the frozen model with LoRA adapters (peft).
    lora: bool = True
    # LoRA rank r.
    lora_rank: int = 8
    # LoRA scaling numerator (scale = alpha / r).
    lora_alpha: int = 16
    # Dropout on the LoRA branch input, active in train() mode only.
    lora_dropout: float = 0.05
    # Module names (suffixes) that get LoRA adapters.
    lora_targets: tuple[str, ...] = ("q_proj", "k_proj", "v_proj", "o_proj")
    # Train the <AFF> rows of the input embedding and of lm_head (with or without LoRA).
    train_aff_token: bool = True
    # Weight dtype of the base model; the GGUF de-quantises to float32.
    dtype: str = "float32"
    # Seeds the tiny model's weights, the new token rows' noise and the LoRA init.
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.backend, str) or not self.backend:
            raise ValueError(f"LlmConfig.backend must be a non-empty string, got {self.backend!r}")
        if self.backend not in BACKENDS and not Path(self.backend).expanduser().is_dir():
            raise ValueError(
                f"unknown LLM backend {self.backend!r}: expected one of {', '.join(map(repr, BACKENDS))} "
                "or the path of an existing local Hugging Face model folder"
            )
        if self.num_layers is not None and (
            isinstance(self.num_layers, bool)
            or not isinstance(self.num_layers, int)
            or self.num_layers < 1
        ):
            raise ValueError(
                f"LlmConfig.num_layers must be None or an int >= 1, got {self.num_layers!r}"
            )
        for name in ("lora", "train_aff_token"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"LlmConfig.{name} must be a bool, got {getattr(self, name)!r}")
        if (
            isinstance(self.lora_rank, bool)
            or not isinstance(self.lora_rank, int)
            or self.lora_rank < 1
        ):
            raise ValueError(f"LlmConfig.lora_rank must be an int >= 1, got {self.lora_rank!r}")
        if (
            isinstance(self.lora_alpha, bool)
            or not isinstance(self.lora_alpha, int | float)
            or self.lora_alpha <= 0
        ):
            raise ValueError(f"LlmConfig.lora_alpha must be > 0, got {self.lora_alpha!r}")
        if (
            isinstance(self.lora_dropout, bool)
            or not isinstance(self.lora_dropout, int | float)
            or not 0.0 <= self.lora_dropout < 1.0
        ):
            raise ValueError(f"LlmConfig.lora_dropout must be in [0, 1), got {self.lora_dropout!r}")
        # JSON gives lists; keep the field hashable.
        if isinstance(self.lora_targets, list):
            object.__setattr__(self, "lora_targets", tuple(self.lora_targets))
        if (
            not isinstance(self.lora_targets, tuple)
            or not self.lora_targets
            or not all(isinstance(t, str) and t for t in self.lora_targets)
        ):
            raise ValueError(
                f"LlmConfig.lora_targets must be a non-empty tuple of module names, got {self.lora_targets!r}"
            )
        if self.dtype not in DTYPES:
            raise ValueError(
                f"LlmConfig.dtype must be one of {', '.join(map(repr, DTYPES))}, got {self.dtype!r}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"LlmConfig.seed must be an int >= 0, got {self.seed!r}")

    def to_dict(self) -> dict[str, Any]:
        """Returns a JSON-serialisable dict (tuples become lists)."""
        d = dataclasses.asdict(self)
        d["lora_targets"] = list(self.lora_targets)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> LlmConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error (a typo must not pass)."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ValueError(
                f"unknown LlmConfig keys {unknown}: valid keys are {', '.join(sorted(names))}"
            )
        return cls(**dict(d))
