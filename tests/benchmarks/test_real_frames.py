"""affsim.benchmarks.real_frames: the frames are rotations, and a frame-bound predictor is caught."""

from __future__ import annotations

import json

import numpy as np

from affsim import vocab
from affsim.benchmarks import real_frames
from affsim.benchmarks.real_frames import FRAMES, FramesConfig, run


class TopOfTheFrame:
    """Scores the upper half of the cloud in the frame it is given (y up, as the files)."""

    def predict_batch(self, points: np.ndarray, questions: list[str]) -> np.ndarray:
        y = points[..., 1]
        return (y > np.median(y, axis=1, keepdims=True)).astype(np.float32)


def _knife(folder) -> None:
    # A stick along y whose upper half is the handle.
    y = np.linspace(-1, 1, 256, dtype=np.float32)
    xyz = np.stack([0.05 * np.sin(40 * y), y, 0.05 * np.cos(40 * y)], 1).astype(np.float32)
    labels = np.zeros((256, vocab.NUM_AFFORDANCES), bool)
    labels[:, vocab.AFFORDANCE_INDEX["grasp"]] = y > 0
    np.savez(
        folder / "knife_test.npz",
        xyz=xyz,
        labels=labels,
        annotated=np.array(["grasp"]),
        category="Knife",
        shape_id="test",
    )


def test_frames_are_rotations() -> None:
    for _, up, rotation in FRAMES:
        assert up in ("y", "z")
        if rotation is not None:
            assert np.allclose(rotation @ rotation.T, np.eye(3))
            assert np.isclose(np.linalg.det(rotation), 1.0)


def test_a_predictor_that_reads_the_frame_scores_differently_upside_down(tmp_path) -> None:
    _knife(tmp_path)
    cfg = FramesConfig(
        folder=str(tmp_path), questions_per_pair=2, out=str(tmp_path / "out"), results=False
    )
    result = run(cfg, predictors_for=lambda up: {"top": TopOfTheFrame()}, progress=False)
    by_frame = {f["frame"]: f["summary"]["top"]["knife_grasp_iou"] for f in result["frames"]}
    assert by_frame["as stored (y up)"] > 0.95
    assert by_frame["upside down (y down)"] < 0.05
    saved = json.loads((tmp_path / "out" / "real_frames.json").read_text())
    assert [f["frame"] for f in saved["frames"]] == [f[0] for f in FRAMES]
    assert "Knife grasp" in real_frames.to_markdown(result)
