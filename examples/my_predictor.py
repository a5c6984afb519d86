"""A whole affordance model for affsim in 20 lines: the higher a point, the more it scores.

affsim eval-policy --predictor ./examples/my_predictor.py:HeightPredictor --env affsim/Touch-v0 --episodes 10
affsim eval-seg --predictor ./examples/my_predictor.py:HeightPredictor --data DATASET
python examples/my_predictor.py   # the same through the Python API, two episodes
"""

import numpy as np


class HeightPredictor:
    """The Predictor protocol (envs/predictor.py): (N, 3) points + question -> (N,) in [0, 1]."""

    def __init__(self, power: float = 2.0) -> None:
        self.power = power  # > 1 narrows the region to the top of the object

    def predict(self, points: np.ndarray, instruction: str) -> np.ndarray:
        z = np.asarray(points, dtype=np.float32)[:, 2]  # z is up in affsim's clouds
        height = (z - z.min()) / max(float(np.ptp(z)), 1e-6)
        return (height**self.power).astype(np.float32)

    def predict_batch(self, points: np.ndarray, instructions: list[str]) -> np.ndarray:
        return np.stack([self.predict(p, q) for p, q in zip(points, instructions, strict=True)])


if __name__ == "__main__":
    from affsim.envs.evaluate import evaluate_policy, format_summary

    # overwrite: a second run of this script replaces the first one's results
    result = evaluate_policy("affsim/Touch-v0", HeightPredictor(), episodes=2, overwrite=True)
    print(format_summary(result))
