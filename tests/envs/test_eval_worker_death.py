"""eval-policy --workers 2 when a worker of the vector env dies: no hang, no lost record.

The killed worker's batch runs again in a fresh vector env with the same seeds
and the same policy draws, so the records are those of an uninterrupted run;
a worker that keeps dying stops the run with a message naming --resume.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from affsim.envs import eval_episodes
from affsim.envs.evaluate import EvalConfig, WorkerDied, run

SMALL = {"categories": ["Mug", "Knife"], "n_points": 512, "n_cameras": 1}


def _records(path: Path) -> list[dict]:
    if not path.exists():
        return []
    lines = path.read_text().splitlines()
    out = []
    for line in lines:
        try:
            r = json.loads(line)
        except json.JSONDecodeError:  # a line being written
            continue
        if "episode" in r:
            out.append(r)
    return out


@pytest.mark.subprocess
@pytest.mark.slow
def test_a_killed_worker_loses_no_record_and_the_run_finishes(tmp_path: Path) -> None:
    psutil = pytest.importorskip("psutil")
    script = Path(sys.executable).with_name("affsim")
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    args = ["eval-policy", "--env", "affsim/Touch-v0", "--policy", "random", "--episodes", "10"]
    args += ["--env-kwargs", json.dumps(SMALL), "--no-progress"]
    proc = subprocess.Popen(
        [str(script), *args, "--workers", "2", "-o", "killed.json"],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 240
        while len(_records(tmp_path / "killed.jsonl")) < 4:  # midway: 2 of 5 batches done
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "eval-policy made no progress in 240 s"
            time.sleep(0.1)
        workers = [
            c
            for c in psutil.Process(proc.pid).children()
            if "spawn_main" in " ".join(c.cmdline())  # not the resource tracker
        ]
        assert len(workers) == 2, [c.cmdline() for c in workers]
        os.kill(workers[0].pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=240)  # a hang fails here instead of blocking CI
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert "died at episodes" in err and "fresh vector env" in err and "Traceback" not in err
    killed = json.loads((tmp_path / "killed.json").read_text())["records"]
    whole = run(
        EvalConfig(
            env="affsim/Touch-v0",
            policy="random",
            episodes=10,
            env_kwargs=SMALL,
            out=str(tmp_path / "whole.json"),
            progress=False,
        )
    )
    assert killed == whole.records  # same episodes, same random draws, none lost
    assert _records(tmp_path / "killed.jsonl") == killed


class _DeadVectorEnv:
    """A vector env whose worker is gone: every reset finds the pipe closed."""

    made = 0

    def __init__(self) -> None:
        type(self).made += 1
        self.processes: list = []

    def reset_async(self, seed=None) -> None:
        pass

    def reset_wait(self, timeout=None):
        raise EOFError

    def close(self, terminate: bool = False) -> None:
        pass


def test_a_worker_that_keeps_dying_stops_the_run_naming_resume(tmp_path: Path, monkeypatch) -> None:
    cfg = EvalConfig(
        env="affsim/Touch-v0",
        policy="random",
        episodes=4,
        workers=2,
        env_kwargs=SMALL,
        out=str(tmp_path / "e.json"),
        progress=False,
        worker_retries=1,
    )
    _DeadVectorEnv.made = 0
    monkeypatch.setattr(eval_episodes, "make_vector_env", lambda cfg, kwargs, policy: _DeadVectorEnv())
    with pytest.raises(WorkerDied, match=r"episodes 0-1 \(2 tries.*--resume to continue"):
        run(cfg)
    assert _DeadVectorEnv.made == 2  # the first try and one retry
    assert not (tmp_path / "e.json").exists()  # no summary of a run that did not finish
    assert (tmp_path / "e.jsonl").exists()  # the header: --resume continues from it
