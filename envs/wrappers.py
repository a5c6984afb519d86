"""Wrappers for RL libraries that do not take Gymnasium's Text space.

Stable-baselines3 (and most RL code) wants every observation entry to be a
numpy array; :class:`EncodeInstruction` turns the instruction into a fixed
length ``uint8`` array of ASCII codes (0-padded), and ``decode_instruction``
turns it back.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


def encode_instruction(text: str, length: int) -> np.ndarray:
    """(length,) uint8 ASCII codes of ``text``, 0-padded (ValueError if too long or not ASCII)."""
    codes = np.frombuffer(text.encode("ascii"), dtype=np.uint8)
    if len(codes) > length:
        raise ValueError(f"instruction has {len(codes)} characters, more than {length}")
    out = np.zeros(length, dtype=np.uint8)
    out[: len(codes)] = codes
    return out


def decode_instruction(codes: np.ndarray) -> str:
    """Inverse of :func:`encode_instruction`."""
    b = np.asarray(codes, dtype=np.uint8).tobytes()
    return b.split(b"\0", 1)[0].decode("ascii")


class EncodeInstruction(gym.ObservationWrapper):
    """Replace ``obs["instruction"]`` (Text) by ``Box(0, 127, (max_length,), uint8)`` codes."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        text = env.observation_space["instruction"]
        if not isinstance(text, spaces.Text):
            raise TypeError(f"expected a Text 'instruction' space, got {text}")
        self.max_length = text.max_length
        self.observation_space = spaces.Dict(
            {
                **env.observation_space.spaces,
                "instruction": spaces.Box(0, 127, shape=(self.max_length,), dtype=np.uint8),
            }
        )

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        return {
            **observation,
            "instruction": encode_instruction(observation["instruction"], self.max_length),
        }
