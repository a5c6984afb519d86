"""The speed of the sensor and of whole episodes, as ratios measured in one run.

Run: ``python -m affsim.benchmarks.perf [--base COMMIT] [--episodes 12] [--views 20]``.

* **One view** (320x240, one camera, 4096 points: render, labels,
  back-projection, resampling) against its floor, a depth-only
  ``mujoco.Renderer`` render of the same camera; beside it the sensor's render
  as it was (``mujoco.Renderer``: a depth pass and a segmentation pass).
* **Model changes**: the same two render paths cycling through 4 cached
  objects (the old path rebuilt its GL state at every change).
* **Fresh episodes** of ``affsim/Touch-v0`` (random action) and
  ``affsim/Grasp-v0`` (oracle), default kwargs, at this checkout and at
  ``--base`` (a git worktree of that commit, run in a subprocess without the
  editable install's import hooks), the same seeds, interleaved base/head.
"""

from __future__ import annotations

import argparse
import json
import os
import site
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from affsim.benchmarks.results import update_section
from affsim.objects import make_object
from affsim.sim.scene import Scene
from affsim.sim.sensors import CameraConfig, PointCloudSensor

ROOT = Path(__file__).resolve().parents[1]

# Times fresh episodes in whichever checkout is the current directory: it
# imports the ids through that checkout's own package names.
EPISODE_SCRIPT = """
import json, sys, time
import numpy as np
import gymnasium as gym
try:
    import affsim.envs as envs
    from affsim.envs.policies import OraclePolicy
except ImportError:
    import envs
    from envs.policies import OraclePolicy
env_id, first, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
env = gym.make(env_id)
times = []
for seed in range(first, first + n):
    t = time.perf_counter()
    obs, info = env.reset(seed=seed)
    if "Grasp" in env_id:
        action = OraclePolicy(env, seed=seed)(obs, info)
    else:
        action = env.action_space.sample()
    env.step(action)
    times.append(time.perf_counter() - t)
print(json.dumps(times))
"""


@dataclass(frozen=True)
class PerfConfig:
    base: str  # commit to compare whole episodes against
    episodes: int  # fresh episodes per env and checkout
    views: int  # timed renders per path


def _median_ms(fn, repeats: int) -> float:
    fn()  # warm: GL state is built on first use
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * float(np.median(times))


def _two_pass_renderer():
    """The sensor's render as it was: a mujoco.Renderer rebuilt when the model changes."""
    state: dict = {}

    def render(scene: Scene, cid: int, h: int, w: int):
        r = state.get("r")
        if r is None or state.get("model") is not scene.model:
            if r is not None:
                r.close()
            r = state["r"] = mujoco.Renderer(scene.model, h, w)
            state["model"] = scene.model
        r.enable_depth_rendering()
        r.update_scene(scene.data, camera=cid)
        depth = r.render().copy()
        r.disable_depth_rendering()
        r.enable_segmentation_rendering()
        r.update_scene(scene.data, camera=cid)
        seg = r.render()
        r.disable_segmentation_rendering()
        return depth, seg

    return render, state


def sensor_rows(cfg: PerfConfig) -> list[tuple[str, float, str]]:
    """(what, ms, compared with) for one view and for model changes."""
    cam = CameraConfig(n_cameras=1, n_points=4096)
    scenes = [Scene(make_object("Mug", s)) for s in range(4)]
    sensor = PointCloudSensor(cam)
    for s in scenes:  # pose camera 0 at the object
        positions, centre = sensor.viewpoints(s, np.random.default_rng(0))
        sensor.render_view(s, 0, positions[0], centre)
    scene, cid = scenes[0], int(scenes[0].cameras[0])
    floor = mujoco.Renderer(scene.model, cam.height, cam.width)
    floor.enable_depth_rendering()

    def raw_depth():
        floor.update_scene(scene.data, camera=cid)
        floor.render()

    rng = np.random.default_rng(0)
    old, old_state = _two_pass_renderer()
    floor_ms = _median_ms(raw_depth, cfg.views)
    view_ms = _median_ms(lambda: sensor.observe(scene, rng), cfg.views)
    fused_ms = _median_ms(lambda: sensor._renderer.render(scene.model, scene.data, cid), cfg.views)
    old_ms = _median_ms(lambda: old(scene, cid, cam.height, cam.width), cfg.views)
    cycle = iter(range(10**9))

    def next_scene():
        return scenes[next(cycle) % len(scenes)]

    def fused_cycle():
        s = next_scene()
        sensor._renderer.render(s.model, s.data, int(s.cameras[0]))

    def old_cycle():
        s = next_scene()
        old(s, int(s.cameras[0]), cam.height, cam.width)

    fused_cycle_ms = _median_ms(fused_cycle, cfg.views)
    old_cycle_ms = _median_ms(old_cycle, cfg.views)
    floor.close()
    old_state["r"].close()
    sensor.close()
    return [
        ("raw depth render (floor)", floor_ms, "1.00x the floor"),
        (
            "one view: render + labels + resample to 4096",
            view_ms,
            f"{view_ms / floor_ms:.2f}x the floor",
        ),
        ("depth + geom ids, one fused pass", fused_ms, f"{fused_ms / floor_ms:.2f}x the floor"),
        (
            "depth + geom ids, two Renderer passes (before)",
            old_ms,
            f"{old_ms / fused_ms:.2f}x the fused pass",
        ),
        ("fused pass, cycling 4 cached objects", fused_cycle_ms, "GPU state kept per model"),
        (
            "two passes, cycling 4 cached objects (before)",
            old_cycle_ms,
            f"{old_cycle_ms / fused_cycle_ms:.1f}x the fused pass",
        ),
    ]


def _episode_times(checkout: Path, env_id: str, first: int, n: int, hooks: bool) -> list[float]:
    env = {**os.environ, "MUJOCO_GL": "egl", "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    env.pop("PYTHONPATH", None)
    if hooks:
        cmd = [sys.executable, "-c", EPISODE_SCRIPT]
    else:
        # -S: no .pth runs (the editable install would map affsim.* to this checkout)
        prelude = f"import sys; sys.path.insert(0, {str(checkout)!r}); sys.path.append({site.getsitepackages()[0]!r})\n"
        cmd = [sys.executable, "-S", "-c", prelude + EPISODE_SCRIPT]
    done = subprocess.run(
        [*cmd, env_id, str(first), str(n)],
        cwd=checkout,
        env=env,
        capture_output=True,
        text=True,
        timeout=3600,
    )
    if done.returncode != 0:
        raise RuntimeError(f"episode timing in {checkout} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def episode_rows(cfg: PerfConfig, base_dir: Path) -> list[tuple[str, float, float]]:
    """(env, base s/episode, head s/episode), base and head interleaved in halves."""
    rows = []
    half = max(1, cfg.episodes // 2)
    for env_id in ("affsim/Touch-v0", "affsim/Grasp-v0"):
        base, head = [], []
        for first in (1000, 1000 + half):  # fresh objects: seeds no test caches
            base += _episode_times(base_dir, env_id, first, half, hooks=False)
            head += _episode_times(ROOT, env_id, first, half, hooks=True)
        # the first episode of each process pays imports and GL start-up
        rows.append((env_id, float(np.median(base[1:])), float(np.median(head[1:]))))
    return rows


def run(cfg: PerfConfig) -> str:
    load = os.getloadavg()[0]
    lines = [
        f"Load average at start: {load:.2f} (2 cores). Medians; each ratio is measured in this run.",
        "",
        "| sensor path (320x240, one camera) | ms | ratio |",
        "|---|---:|---|",
    ]
    lines += [f"| {what} | {ms:.1f} | {ratio} |" for what, ms, ratio in sensor_rows(cfg)]
    with tempfile.TemporaryDirectory() as tmp:
        base_dir = Path(tmp) / "base"
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base_dir), cfg.base],
            check=True,
            capture_output=True,
        )
        try:
            rows = episode_rows(cfg, base_dir)
        finally:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base_dir)],
                capture_output=True,
            )
    short = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", cfg.base], capture_output=True, text=True
    ).stdout.strip()
    lines += [
        "",
        f"Fresh episodes, default kwargs (4096 points, 3 cameras), seeds 1000+, {cfg.episodes} per env and checkout, base `{short}` and this checkout interleaved:",
        "",
        "| env | base (s/episode) | this checkout (s/episode) | speed-up |",
        "|---|---:|---:|---:|",
    ]
    lines += [f"| {env} | {b:.3f} | {h:.3f} | {b / h:.2f}x |" for env, b, h in rows]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n")[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    ap.add_argument("--base", default="0f055c6", help="commit to compare whole episodes against")
    ap.add_argument("--episodes", type=int, default=12, help="fresh episodes per env and checkout")
    ap.add_argument("--views", type=int, default=20, help="timed renders per sensor path")
    a = ap.parse_args(argv)
    cfg = PerfConfig(a.base, a.episodes, a.views)
    body = run(cfg)
    print(body)
    cmd = f"python -m affsim.benchmarks.perf --base {a.base} --episodes {a.episodes} --views {a.views}"
    update_section("perf", "Speed: the sensor's render path and fresh episodes", cmd, body)


if __name__ == "__main__":
    main()
