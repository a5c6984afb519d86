"""The Predictor protocol: how envs talk to an affordance model (never through torch).

A model (in ``model/``) implements it; ``PredictorPolicy`` consumes it.  Any
object with these two methods qualifies (``isinstance(obj, Predictor)`` checks
that the methods exist, not their signatures).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Predictor(Protocol):
    """Per-point affordance scores for an instruction.

    Point clouds are world (or object) frame; the model normalises them itself.
    """

    def predict(self, points: np.ndarray, instruction: str) -> np.ndarray:
        """Scores of one cloud.

        Args:
            points: (N, 3) float32.
            instruction: the question, free text.

        Returns:
            (N,) float32 in [0, 1]: how much each point answers the instruction.
        """
        ...

    def predict_batch(self, points: np.ndarray, instructions: Sequence[str]) -> np.ndarray:
        """Scores of a batch of clouds.

        Args:
            points: (B, N, 3) float32.
            instructions: B questions.

        Returns:
            (B, N) float32 in [0, 1].
        """
        ...


def check_scores(scores: object, n: int) -> np.ndarray:
    """A predictor's output as (n,) float32 in [0, 1]; a clear ValueError otherwise."""
    s = np.asarray(scores)
    if s.shape != (n,):
        raise ValueError(f"predictor returned scores of shape {s.shape}, expected ({n},)")
    if not np.issubdtype(s.dtype, np.floating) and s.dtype != np.bool_:
        raise ValueError(f"predictor returned {s.dtype} scores, expected float32 in [0, 1]")
    s = s.astype(np.float32)
    if not np.all(np.isfinite(s)) or s.min(initial=0.0) < 0.0 or s.max(initial=0.0) > 1.0:
        raise ValueError(
            f"predictor scores must be finite and in [0, 1], got range [{np.nanmin(s)}, {np.nanmax(s)}]"
        )
    return s
