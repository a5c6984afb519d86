"""One standard vectorisation path, run after the parent has rendered (a script, not a test).

``python tests/envs/vector_paths.py PATH`` makes an env in this process,
resets and renders it (sensor and ``render()`` contexts both live), then
builds the vector env of PATH, resets it with known seeds and steps it once,
and prints one JSON line: the instructions it returned, the ones single envs
give for the same seeds, and the seconds the vector reset and step took.
test_vector_standard.py runs it in a subprocess with a timeout, because the
failure it guards against is a worker that hangs in its first render.
"""

from __future__ import annotations

import json
import os
import sys
import time
import warnings

import gymnasium as gym
import numpy as np

from affsim import envs  # noqa: F401  (registers the ids)
from affsim.envs.wrappers import EncodeInstruction, decode_instruction

ENV_ID = "affsim/Touch-v0"
KWARGS = {"categories": ["Mug", "Knife"], "n_points": 128, "n_cameras": 1}
SEEDS = (3, 4)
PATHS = (
    "os.fork",
    "gym.make_vec-async",
    "AsyncVectorEnv-fork",
    "sb3-make_vec_env",
    "foreign-context",
)
SAME_STEP_PATHS = ("AsyncVectorEnv-fork", "sb3-make_vec_env")


def _single() -> gym.Env:
    return gym.make(ENV_ID, **KWARGS)


def _texts(values) -> list[str]:
    return [decode_instruction(v) if isinstance(v, np.ndarray) else str(v) for v in values]


def run(path: str) -> dict:
    parent = gym.make(ENV_ID, render_mode="rgb_array", **KWARGS)
    expected = [parent.reset(seed=s)[1]["question"] for s in SEEDS]  # renders here
    parent.render()
    zeros = np.zeros((len(SEEDS), *parent.action_space.shape), np.float32)
    out: dict = {"path": path, "expected": expected}
    if path in SAME_STEP_PATHS:  # what each env's second episode is (reset right after its step)
        out["expected_next"] = []
        for s in SEEDS:
            parent.reset(seed=s)
            parent.step(zeros[0])
            out["expected_next"].append(parent.reset()[1]["question"])
    t0 = time.perf_counter()
    if path == "os.fork":  # the inherited env object itself renders in the child
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:
            q = parent.reset(seed=SEEDS[0])[1]["question"]
            os.write(w, q.encode())
            os._exit(0)
        os.close(w)
        _, status = os.waitpid(pid, 0)
        out["reset"] = [os.read(r, 4096).decode()]
        out["expected"] = expected[:1]
        out["child_status"] = status
        out["after_step"] = out["reset"]
    elif path in ("gym.make_vec-async", "AsyncVectorEnv-fork"):
        if path == "gym.make_vec-async":  # every default: fork, shared memory, next-step
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the next-step warning (tested elsewhere)
                venv = gym.make_vec(ENV_ID, len(SEEDS), vectorization_mode="async", **KWARGS)
        else:  # pipes and same-step: the other transport and autoreset
            venv = gym.vector.AsyncVectorEnv(
                [_single] * len(SEEDS),
                context="fork",
                shared_memory=False,
                autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
            )
        obs, _ = venv.reset(seed=list(SEEDS))
        out["reset"] = _texts(obs["instruction"])
        obs, _, terminated, _, info = venv.step(zeros)
        out["terminated"] = terminated.tolist()
        # Next-step: obs are the finished episodes'; same-step: info["final_obs"] holds them.
        if "final_obs" in info:
            out["after_step"] = _texts(o["instruction"] for o in info["final_obs"])
            out["next"] = _texts(obs["instruction"])
        else:
            out["after_step"] = _texts(obs["instruction"])
        out["autoreset_mode"] = str(venv.metadata["autoreset_mode"])
        venv.close()
    elif path == "sb3-make_vec_env":
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import SubprocVecEnv

        # As SB3 users write it, but forked: SB3's default start method (forkserver)
        # inherits nothing from this process (SB3_START_METHOD=forkserver runs that).
        venv = make_vec_env(
            ENV_ID,
            n_envs=len(SEEDS),
            env_kwargs=KWARGS,
            wrapper_class=EncodeInstruction,
            vec_env_cls=SubprocVecEnv,
            vec_env_kwargs={"start_method": os.environ.get("SB3_START_METHOD", "fork")},
        )
        venv.seed(SEEDS[0])  # sub-env i: SEEDS[0] + i
        obs = venv.reset()
        out["reset"] = _texts(obs["instruction"])
        obs, _, dones, infos = venv.step(zeros)
        out["terminated"] = dones.tolist()
        out["after_step"] = _texts(i["terminal_observation"]["instruction"] for i in infos)
        out["next"] = _texts(obs["instruction"])
        venv.close()
    elif path == "foreign-context":  # a live renderer affsim does not own: no hang, an error
        import mujoco

        model = parent.unwrapped.scene.model
        own = mujoco.Renderer(model, 32, 32)
        own.update_scene(parent.unwrapped.scene.data)
        own.render()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            venv = gym.vector.AsyncVectorEnv([_single] * len(SEEDS), context="fork")
            try:
                venv.reset(seed=list(SEEDS))
                out["error"] = None
            except Exception as exc:
                out["error"] = f"{type(exc).__name__}: {exc}"
        out["warned"] = any("could not release the EGL display" in str(w.message) for w in caught)
        venv.close(terminate=True)
        own.update_scene(parent.unwrapped.scene.data)
        out["own_renderer_works"] = bool(own.render().any())  # the fork left it alone
        own.close()
    else:
        raise SystemExit(f"unknown path {path!r}")
    out["seconds"] = time.perf_counter() - t0
    # The parent renders again after the fork (its closed renderers are rebuilt).
    out["parent_after"] = parent.reset(seed=SEEDS[0])[1]["question"]
    out["parent_frame"] = bool(parent.render().any())
    parent.close()
    return out


if __name__ == "__main__":
    print(json.dumps(run(sys.argv[1])), flush=True)
