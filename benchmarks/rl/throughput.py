"""The control env's steps per second: one process vs a vector env."""

from __future__ import annotations

import os
import time
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from affsim import envs
from affsim.benchmarks.rl.config import CONTROL_ID


def throughput(
    env_kwargs: dict[str, Any], steps: int, seed: int, workers: int = 2, progress: bool = True
) -> dict[str, float]:
    """GraspControl-v0 (scores="gt") steps/s with random actions: one process vs AsyncVectorEnv.

    Every object is visited once before timing, so both modes time cached
    scenes; resets (one per 50 steps or at success) are part of the cost.
    A vector autoreset step (NEXT_STEP: it resets, the action is ignored) is
    not counted as an env step.
    """
    kwargs = {**env_kwargs, "scores": "gt"}
    n_obj = kwargs["objects_per_split"]
    rng = np.random.default_rng(seed)
    env = gym.make(CONTROL_ID, **kwargs)
    for k in range(n_obj):
        for cat in kwargs["categories"]:
            env.reset(seed=seed + k, options={"object_index": k, "category": cat})
    env.reset(seed=seed)
    load_one = os.getloadavg()[0]
    t = time.perf_counter()
    for _ in tqdm(range(steps), desc="1 process", disable=not progress):
        _o, _r, term, trunc, _i = env.step(rng.uniform(-1, 1, 5).astype(np.float32))
        if term or trunc:
            env.reset()
    one = steps / (time.perf_counter() - t)
    env.close()

    venv = envs.make_vec(CONTROL_ID, workers, "async", **kwargs)
    for k in range(n_obj):
        for cat in kwargs["categories"]:
            venv.reset(
                seed=[seed + k + 100 * w for w in range(workers)],
                options={"object_index": k, "category": cat},
            )
    venv.reset(seed=[seed + w for w in range(workers)])
    resetting = np.zeros(workers, dtype=bool)
    counted = 0
    load_async = os.getloadavg()[0]
    bar = tqdm(total=steps, desc=f"AsyncVectorEnv({workers})", disable=not progress)
    t = time.perf_counter()
    while counted < steps:
        _o, _r, term, trunc, _i = venv.step(rng.uniform(-1, 1, (workers, 5)).astype(np.float32))
        n = int((~resetting).sum())
        counted += n
        bar.update(n)
        resetting = term | trunc
    vec = counted / (time.perf_counter() - t)
    bar.close()
    venv.close()
    return {
        "one_process": one,
        "async": vec,
        "ratio": vec / one,
        "workers": workers,
        "load_one": load_one,
        "load_async": load_async,
    }
