"""The Predictor protocols: how envs talk to an affordance model (never through torch).

A model (in ``model/``) implements :class:`Predictor`; ``PredictorPolicy``
consumes it.  Any object with these two methods qualifies (``isinstance(obj,
Predictor)`` checks that the methods exist, not their signatures).

:class:`InformedPredictor` is the opt-in seam for *informed references*
(``affsim.model.priors.WholeObject`` and ``CategoryPrior``): objects with
``predict_item(points, category, affordance)``.  ``PredictorPolicy`` hands
them the episode's true category and asked affordance from the reset
``info`` (``info["category"]``, ``info["affordance"]``) instead of the
instruction, so their success is a reference told the ground truth a model
must infer from the question, not a model's.  An object with both
interfaces is treated as informed (as ``affsim.model.evaluation.predict_items``
does).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from affsim.checks import check_scores as _check_scores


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


@runtime_checkable
class InformedPredictor(Protocol):
    """Per-point scores of a cloud, told its true category and the asked affordance.

    ``predict_items(points (B, N, 3), categories, affordances) -> (B, N)`` is
    optional: ``PredictorPolicy.act_batch`` uses it when present and calls
    ``predict_item`` per cloud otherwise.
    """

    def predict_item(self, points: np.ndarray, category: str, affordance: str) -> np.ndarray:
        """Scores of one cloud for the asked affordance of its category.

        Args:
            points: (N, 3) float32.
            category: the object's category (canonical name, ``info["category"]``).
            affordance: the asked affordance (canonical name, ``info["affordance"]``).

        Returns:
            (N,) float32 in [0, 1].
        """
        ...


def is_informed(predictor: object) -> bool:
    """Whether ``predictor`` opts in to being told the category and affordance."""
    return isinstance(predictor, InformedPredictor)


def check_scores(scores: object, n: int) -> np.ndarray:
    """A predictor's output as (n,) float32 in [0, 1]; a clear ValueError otherwise.

    The predictor contract's settings of :func:`affsim.checks.check_scores`.
    """
    return _check_scores(scores, (n,), source="predictor", dtype=np.float32)
