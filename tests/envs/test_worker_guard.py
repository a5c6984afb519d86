"""affsim.envs.make_vec names a dead worker and closes without hanging (run in a child with a timeout)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

CHILD = """
import os, signal, time
import numpy as np
from affsim import envs
from affsim.envs.worker_guard import WorkerDiedError
venv = envs.make_vec("affsim/Touch-v1", 2, "async", categories=["Mug"], n_points=256, n_cameras=1)
venv.reset(seed=0)
venv.step(np.zeros((2, 6), dtype=np.float32))
os.kill(venv.processes[1].pid, signal.SIGKILL)  # and step at once, before it is reaped
try:
    venv.step(np.zeros((2, 6), dtype=np.float32))
except WorkerDiedError as err:
    print("ERR", err)
t = time.perf_counter()
venv.close()
print("CLOSED", round(time.perf_counter() - t, 2), venv.closed)
# a worker killed between calls: close() alone must not wait for its reply
venv = envs.make_vec("affsim/Touch-v1", 2, "async", categories=["Mug"], n_points=256, n_cameras=1)
venv.reset(seed=0)
os.kill(venv.processes[0].pid, signal.SIGKILL)
venv.processes[0].join()
t = time.perf_counter()
venv.close()
print("CLOSED2", round(time.perf_counter() - t, 2), venv.closed)
"""


@pytest.mark.subprocess
@pytest.mark.slow
def test_a_killed_worker_is_named_and_close_returns(tmp_path) -> None:
    env = {**os.environ, "MUJOCO_GL": "egl", "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, "-c", CHILD],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert done.returncode == 0, done.stderr
    err = next(line for line in done.stdout.splitlines() if line.startswith("ERR"))
    assert "worker 1" in err and "killed by SIGKILL" in err and "make a new one" in err
    closed = next(line for line in done.stdout.splitlines() if line.startswith("CLOSED"))
    assert closed.endswith("True") and float(closed.split()[1]) < 30
    closed2 = next(line for line in done.stdout.splitlines() if line.startswith("CLOSED2"))
    assert closed2.endswith("True") and float(closed2.split()[1]) < 30
