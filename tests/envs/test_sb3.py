"""stable-baselines3's env checker (an optional dependency: skipped without it)."""

from __future__ import annotations

import warnings

import pytest

from affsim.envs.wrappers import EncodeInstruction, decode_instruction
from tests.envs.helpers import make

env_checker = pytest.importorskip(
    "stable_baselines3.common.env_checker",
    reason="stable-baselines3 is not installed (optional: pip install --no-deps stable-baselines3)",
)


@pytest.mark.slow
def test_sb3_check_env(env_id: str) -> None:
    # SB3 takes no Text observations: the wrapper turns the instruction into codes.
    env = EncodeInstruction(make(env_id))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3's advice on the (N, 3) point Box; errors still fail
        env_checker.check_env(env, warn=True)
    obs, info = env.reset(seed=0)
    assert decode_instruction(obs["instruction"]) == info["question"]
    env.close()
