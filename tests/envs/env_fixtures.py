"""Helpers of the env tests: small settings and a constructor."""

from __future__ import annotations

import gymnasium as gym

import envs  # noqa: F401  (registers the ids)

ENV_IDS = ("affsim/Touch-v0", "affsim/Grasp-v0")
# Mug and Knife have both tasks; one camera keeps check_env's dozen resets cheap.
SMALL = {"categories": ["Mug", "Knife"], "n_points": 512, "n_cameras": 1}


def make(env_id: str, **kwargs) -> gym.Env:
    return gym.make(env_id, **{**SMALL, **kwargs})
