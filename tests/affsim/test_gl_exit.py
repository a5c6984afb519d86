"""A process that rendered exits quietly (no 'Exception ignored' from a slot's __del__)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

SCRIPT = """
import gymnasium as gym
import affsim.envs
env = gym.make("affsim/Grasp-v0", categories=["Mug"], n_points=256, n_cameras=1)
env.reset(seed=0)
print("rendered")
"""


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_rendering_process_exits_without_a_del_traceback(tmp_path) -> None:
    env = {**os.environ, "MUJOCO_GL": "egl", "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0 and "rendered" in done.stdout, done.stderr
    assert "Exception ignored" not in done.stderr and "Traceback" not in done.stderr, done.stderr
