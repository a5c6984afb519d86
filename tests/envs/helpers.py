"""Helpers of the env tests: small settings and a constructor."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from affsim import envs  # noqa: F401  (registers the ids)

ENV_IDS = ("affsim/Touch-v0", "affsim/Grasp-v0")
# Mug and Knife have both tasks; one camera keeps check_env's dozen resets cheap.
SMALL = {"categories": ["Mug", "Knife"], "n_points": 512, "n_cameras": 1}
# The articulated ids' own: a microwave's door and a door's leaf show enough
# points at 512 (a door's handle would not, and redraw every reset).
SMALL_ARTICULATED = {
    "affsim/Open-v0": {"categories": ["Microwave"], "n_points": 512, "n_cameras": 1},
    "affsim/Push-v0": {"categories": ["Door"], "n_points": 512, "n_cameras": 1},
}


def small(env_id: str) -> dict:
    """The small settings of ``env_id``."""
    return SMALL_ARTICULATED.get(env_id, SMALL)


def make(env_id: str, **kwargs) -> gym.Env:
    return gym.make(env_id, **{**small(env_id), **kwargs})


class TopOfCategory:
    """A tiny informed predictor: told the category and affordance, it scores the top half.

    It has no ``predict``: only the informed interface, so a policy must pass
    it ``info["category"]`` and ``info["affordance"]``.  ``asked`` records them.
    """

    def __init__(self, fraction: float = 0.5) -> None:
        self.fraction = fraction
        self.asked: list[tuple[str, str]] = []

    def predict_item(self, points, category: str, affordance: str):
        self.asked.append((category, affordance))
        z = np.asarray(points)[:, 2]
        return (z >= np.quantile(z, 1.0 - self.fraction)).astype(np.float32)


def top_of_category(fraction: float = 0.5) -> TopOfCategory:
    """``tests.envs.helpers:top_of_category`` for eval-policy's ``--predictor``."""
    return TopOfCategory(fraction)
