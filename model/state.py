"""Strict state dicts of model parts: a missing or unexpected key is an error."""

from __future__ import annotations

from collections.abc import Mapping

import torch
from torch import nn


def parts_state_dict(parts: Mapping[str, nn.Module]) -> dict[str, torch.Tensor]:
    """The state of named sub-modules, keys prefixed ``"{part}."``."""
    return {f"{name}.{k}": v for name, mod in parts.items() for k, v in mod.state_dict().items()}


def load_parts_state_dict(
    parts: Mapping[str, nn.Module], state: Mapping[str, torch.Tensor], *, what: str = "checkpoint"
) -> None:
    """Load ``state`` into named sub-modules; every key must match exactly.

    Raises:
        KeyError: naming the missing and the unexpected keys (never skipped
            silently: a half-loaded model would evaluate as a worse model).
        ValueError: on a shape mismatch, naming the key and both shapes.
    """
    check_state(parts_state_dict(parts), state, what=what)
    for name, mod in parts.items():
        prefix = f"{name}."
        mod.load_state_dict({k[len(prefix) :]: v for k, v in state.items() if k.startswith(prefix)})


class StateMismatchError(KeyError, ValueError):
    """A state dict's keys differ from the model's (a KeyError, and a ValueError
    like every other bad-checkpoint error)."""


def check_state(
    expected: Mapping[str, torch.Tensor],
    state: Mapping[str, torch.Tensor],
    *,
    what: str = "checkpoint",
) -> None:
    """Raise unless ``state`` has exactly the keys and shapes of ``expected``.

    Raises:
        StateMismatchError: naming the missing and the unexpected keys.
        ValueError: on a shape mismatch, naming the key and both shapes.
    """
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    if missing or unexpected:
        raise StateMismatchError(
            f"{what} does not match the model: {len(missing)} missing keys {missing[:5]}, "
            f"{len(unexpected)} unexpected keys {unexpected[:5]}; was it written for another "
            "model kind or configuration?"
        )
    for k, v in state.items():
        if tuple(v.shape) != tuple(expected[k].shape):
            raise ValueError(
                f"{what}: shape mismatches: {k} has shape {tuple(v.shape)}, the model "
                f"expects {tuple(expected[k].shape)}"
            )
