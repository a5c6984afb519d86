"""EncodeInstruction: Text -> ASCII codes for RL libraries."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.envs.wrappers import EncodeInstruction, decode_instruction, encode_instruction
from tests.envs.helpers import make


def test_codes_round_trip() -> None:
    codes = encode_instruction("Where's the handle?", 32)
    assert codes.dtype == np.uint8 and codes.shape == (32,) and codes[-1] == 0
    assert decode_instruction(codes) == "Where's the handle?"
    with pytest.raises(ValueError, match="more than 4"):
        encode_instruction("too long", 4)


def test_wrapped_observation_is_in_its_space() -> None:
    env = EncodeInstruction(make("affsim/Touch-v0"))
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space
    assert decode_instruction(obs["instruction"]) == info["question"]
