"""Gymnasium's RecordVideo on every affsim env (the video extra): a short, readable MP4 each."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import RecordVideo

from affsim.envs.registration import ENV_IDS
from tests.envs.helpers import small
from tests.helpers import sweep

pytest.importorskip("moviepy", reason="the video extra (pip install -e '.[video]')")
iio = pytest.importorskip("imageio.v3")

W, H = 160, 120  # even sizes: the H.264 encoder needs them


@pytest.mark.subprocess
@pytest.mark.parametrize("env_id", sweep(ENV_IDS))  # Touch-v0 fast, the rest slow
def test_record_video_writes_a_readable_clip(env_id: str, tmp_path: Path) -> None:
    settings = {**small(env_id), "n_points": 256}
    env = gym.make(env_id, render_mode="rgb_array", render_width=W, render_height=H, **settings)
    env = RecordVideo(
        env, str(tmp_path / "videos"), episode_trigger=lambda episode: True, disable_logger=True
    )
    env.reset(seed=0)
    steps = 0
    for _ in range(6):  # one-step envs end at once; GraspControl gets six steps
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        steps += 1
        if terminated or truncated:
            break
    env.close()  # writes the clip of the episode being recorded
    clips = sorted((tmp_path / "videos").glob("*.mp4"))
    assert [c.name for c in clips] == ["rl-video-episode-0.mp4"]
    assert clips[0].stat().st_size > 1000
    frames = iio.imread(clips[0], plugin="FFMPEG")
    assert frames.shape == (steps + 1, H, W, 3) and frames.dtype == np.uint8  # reset + each step
    assert frames.std() > 5  # a rendered scene, not a blank frame
    if "GraspControl" not in env_id:
        assert steps == 1  # a one-step env: before and after its action
