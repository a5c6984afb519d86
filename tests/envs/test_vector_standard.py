"""The standard vectorisation paths, not only ``affsim.envs.make_vec``.

A process that has rendered (every reset does) used to hang any worker it
forked in that worker's first render, and Gymnasium's shared memory turned
the instructions into "000...".  Each fork path runs in a subprocess
(tests/envs/vector_paths.py) with a timeout, so a regression fails instead
of hanging the test run; it must reset and step within 60 s of the parent's
reset and return the instructions single envs give for the same seeds.
"""

from __future__ import annotations

import copy
import json
import os
import pickle
import string
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector.utils import (
    create_shared_memory,
    read_from_shared_memory,
    write_to_shared_memory,
)

from affsim.envs import registration
from affsim.envs.registration import InstructionText, SharedTexts
from tests.envs.helpers import SMALL

SCRIPT = Path(__file__).with_name("vector_paths.py")
ROOT = SCRIPT.parents[2]
BAR_S = 60.0  # the bar: a reset and a step within this, after a parent reset
TIMEOUT_S = 180  # the whole subprocess: imports, the parent's resets, workers, the path

sys.path.insert(0, str(SCRIPT.parent))
from tests.envs.vector_paths import PATHS, SAME_STEP_PATHS  # noqa: E402


def _run_path(path: str) -> dict:
    env = {
        **os.environ,
        "MUJOCO_GL": "egl",
        "HF_HUB_OFFLINE": "1",
        "OMP_NUM_THREADS": "1",
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    try:
        proc = subprocess.run(
            [sys.executable, str(SCRIPT), path],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT_S,
        )
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"{path}: no result in {TIMEOUT_S} s (a worker hung?)\n{exc.stderr}")
    assert proc.returncode == 0, f"{path} failed:\n{proc.stderr[-4000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


# One path in the fast tier (gym.make_vec with the async default, the one users call);
# the others, SB3's make_vec_env (~14 s: it imports torch in each worker) among them,
# in the full suite.
@pytest.mark.subprocess
@pytest.mark.parametrize(
    "path",
    [
        pytest.param(p, marks=pytest.mark.slow if p != "gym.make_vec-async" else ())
        for p in PATHS
        if p != "foreign-context"
    ],
)
def test_vector_path_after_a_parent_render(path: str) -> None:
    if path.startswith("sb3"):
        pytest.importorskip("stable_baselines3")
    out = _run_path(path)
    assert out["seconds"] < BAR_S, out
    assert out["reset"] == out["expected"], out
    assert out["parent_after"] == out["expected"][0] and out["parent_frame"], out
    assert out["after_step"] == out["expected"], out  # the finished episodes' instructions
    if path == "os.fork":
        assert out["child_status"] == 0
    else:
        assert out["terminated"] == [True, True]
    if path in SAME_STEP_PATHS:
        assert out["next"] == out["expected_next"], out  # each next episode, reset in the step


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_foreign_gl_context_across_fork_is_an_error_not_a_hang() -> None:
    out = _run_path("foreign-context")
    assert out["error"] is not None and "spawn" in out["error"], out
    assert out["warned"] and out["own_renderer_works"], out


# --------------------------------------------------- in process (no fork, fast)


def test_instruction_text_reads_live_through_shared_memory() -> None:
    space = InstructionText(16, charset=string.printable)
    assert space == gym.spaces.Text(16, charset=string.printable)
    memory = create_shared_memory(space, n=2)
    view = read_from_shared_memory(space, memory, n=2)  # read once, as AsyncVectorEnv does
    write_to_shared_memory(space, 0, "pick it up", memory)
    write_to_shared_memory(space, 1, "press here", memory)
    assert isinstance(view, SharedTexts) and len(view) == 2
    assert view == ("pick it up", "press here") and view[1] == "press here"
    write_to_shared_memory(space, 1, "pour", memory)
    assert list(view) == ["pick it up", "pour"]
    # What AsyncVectorEnv(copy=True) hands out, and what pickles: plain tuples of str.
    assert copy.deepcopy(view) == ("pick it up", "pour") and type(copy.deepcopy(view)) is tuple
    assert type(pickle.loads(pickle.dumps(view))) is tuple


def test_plain_make_vec_is_one_real_episode_per_step() -> None:
    venv = gym.make_vec("affsim/Touch-v0", 2, **SMALL)
    assert isinstance(venv, gym.vector.SyncVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    obs, _ = venv.reset(seed=[0, 1])
    for _ in range(2):  # next-step autoreset would make the second step a bare reset
        first = obs["instruction"]
        obs, reward, terminated, _, info = venv.step(np.zeros((2, 6), np.float32))
        assert terminated.all() and reward.shape == (2,)
        assert info["final_info"]["success"].shape == (2,)
        assert tuple(o["instruction"] for o in info["final_obs"]) == tuple(first)
    venv.close()


def test_plain_make_vec_keeps_a_multi_step_envs_mode_and_time_limit() -> None:
    venv = gym.make_vec("affsim/GraspControl-v0", 1, **SMALL)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert (
        venv.envs[0].spec.max_episode_steps
        == registration.ENVS["affsim/GraspControl-v0"].max_episode_steps
    )
    venv.close()


def test_explicit_next_step_vector_env_warns_once(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(registration, "_warned_next_step", False)
    with pytest.warns(UserWarning, match="NEXT_STEP") as caught:
        gym.make_vec("affsim/Touch-v1", 2, vectorization_mode="sync", **SMALL).close()
    ours = [w for w in caught if "NEXT_STEP" in str(w.message)]
    assert len(ours) == 1 and ours[0].filename == __file__  # once, at the caller's line
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once per process; same-step is silent
        gym.make_vec("affsim/Touch-v1", 1, vectorization_mode="sync", **SMALL).close()
        monkeypatch.setattr(registration, "_warned_next_step", False)
        gym.make_vec(
            "affsim/Touch-v1",
            1,
            vectorization_mode="sync",
            vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP},
            **SMALL,
        ).close()
