"""make demo's video: an executed oracle grasp, filmed physics step by physics step."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from affsim.benchmarks.clip import ClipConfig, record_grasp

pytest.importorskip("moviepy", reason="the video extra (pip install -e '.[video]')")
iio = pytest.importorskip("imageio.v3")


@pytest.mark.slow
@pytest.mark.subprocess
def test_the_clip_of_an_executed_grasp(tmp_path: Path) -> None:
    cfg = ClipConfig(out=str(tmp_path), width=160, height=120, fps=10)
    clip = record_grasp(cfg)
    assert clip.path == tmp_path / "grasp_oracle_Mug_1000.mp4" and clip.path.exists()
    assert [p.name for p in tmp_path.iterdir()] == [clip.path.name]  # no temporary left
    frames = iio.imread(clip.path, plugin="FFMPEG")
    assert frames.shape[1:] == (120, 160, 3) and frames.dtype == np.uint8
    # the grasp's physics (a few simulated seconds) at 10 frames a second, and a held end
    assert 25 <= len(frames) <= clip.frames and clip.frames == len(frames)
    assert np.abs(frames[0].astype(int) - frames[len(frames) // 2]).mean() > 1  # it moves
    assert clip.info["replayed_as_scored"]  # the filmed grasp is the one the env scored
    assert clip.info["category"] == "Mug" and isinstance(clip.info["success"], bool)


def test_clip_config_is_checked() -> None:
    with pytest.raises(ValueError, match="width must be an even integer >= 16, got 161"):
        ClipConfig(width=161)
    with pytest.raises(ValueError, match="fps must be an integer in"):
        ClipConfig(fps=0)
