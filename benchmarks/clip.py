"""A short video of an executed grasp: the oracle planner on affsim/Grasp-v0, frame by frame.

Grasp-v0 is a one-step env (its whole grasp runs inside ``step``), so
Gymnasium's ``RecordVideo`` gets two frames of it, before and after.  This
clip shows the physics in between: the episode's grasp is run once with a
frame rendered every few physics steps (``affsim.sim.primitives.grasp``'s
``on_sample``), the scene is put back to the state it had, and the env's own
``step`` then executes and scores the same grasp (MuJoCo is deterministic, so
it is the grasp that was filmed; ``replayed_as_scored`` says whether the two
runs lifted the object equally high).

Needs the ``video`` extra (MoviePy, which writes the MP4 with imageio-ffmpeg's
ffmpeg, as ``RecordVideo`` does).

Run: ``python -m affsim.benchmarks.clip --out reports/clip`` (``make demo`` writes one).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from affsim.io import make_temp_file


@dataclass(frozen=True)
class ClipConfig:
    """One clip of the oracle grasping a held-out object."""

    out: str = "reports/clip"  # folder of the MP4
    seed: int = 1000  # the episode: reset(seed=seed)
    category: str = "Mug"  # the object's category (its first grasp affordance is asked)
    width: int = 320  # pixels (even: the H.264 encoder needs it)
    height: int = 240
    fps: int = 20  # frames per second of simulated time (the clip plays in real time)

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 16 or v % 2:
                raise ValueError(f"{name} must be an even integer >= 16, got {v!r}")
        if not isinstance(self.fps, int) or not 1 <= self.fps <= 60:
            raise ValueError(f"fps must be an integer in [1, 60], got {self.fps!r}")
        if self.seed < 0:
            raise ValueError(f"seed must be non-negative, got {self.seed}")


@dataclass(frozen=True)
class Clip:
    """A written clip and what it shows."""

    path: Path
    frames: int
    seconds: float  # wall time to make it (episode, frames, encoding)
    info: dict[str, Any]  # the episode: question, category, success, part, lift height


def video_available() -> bool:
    """Whether the ``video`` extra (MoviePy) is installed."""
    import importlib.util

    return importlib.util.find_spec("moviepy") is not None


def write_mp4(frames: list[np.ndarray], path: str | Path, fps: int) -> Path:
    """Write (H, W, 3) uint8 frames as an H.264 MP4, atomically (MoviePy, as RecordVideo)."""
    from moviepy.video.io.ImageSequenceClip import ImageSequenceClip

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # the temporary name ends in .mp4: ffmpeg picks the container by the extension
    tmp = make_temp_file(path.parent, prefix=f".{path.stem}.", suffix=".mp4")
    try:
        clip = ImageSequenceClip(list(frames), fps=fps)
        clip.write_videofile(str(tmp), codec="libx264", audio=False, logger=None)
        clip.close()
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def record_grasp(cfg: ClipConfig) -> Clip:
    """Run one oracle grasp episode on Grasp-v0, film its physics, write the MP4."""
    import gymnasium as gym

    from affsim import envs  # noqa: F401  (registers the ids)
    from affsim.envs.policies import OraclePolicy
    from affsim.sim.primitives import grasp

    t0 = time.perf_counter()
    env = gym.make(
        "affsim/Grasp-v1",
        render_mode="rgb_array",
        split="test",
        categories=[cfg.category],
        render_width=cfg.width,
        render_height=cfg.height,
    )
    try:
        obs, info = env.reset(seed=cfg.seed)
        action = OraclePolicy(env, seed=cfg.seed)(obs, info)
        base = env.unwrapped
        scene = base.scene
        pose = base.decode_action(action)
        state_kind = mujoco.mjtState.mjSTATE_INTEGRATION
        saved = np.empty(mujoco.mj_stateSize(scene.model, state_kind))
        mujoco.mj_getState(scene.model, scene.data, saved, state_kind)

        sample_dt = base.grasp_config.record_every * scene.model.opt.timestep
        every = max(1, round(1.0 / (cfg.fps * sample_dt)))
        frames = [env.render()]
        samples = [0]

        def film(_scene) -> None:
            samples[0] += 1
            if samples[0] % every == 0:
                frames.append(env.render())

        filmed = grasp(scene, pose, base.grasp_config, on_sample=film)
        # back to the reset state: the env's step executes (and scores) the same grasp
        mujoco.mj_setState(scene.model, scene.data, saved, state_kind)
        mujoco.mj_forward(scene.model, scene.data)
        _, _, _, _, step = env.step(action)
        frames += [env.render()] * cfg.fps  # a second on the result, the contacts drawn
    finally:
        env.close()
    path = write_mp4(frames, Path(cfg.out) / f"grasp_oracle_{cfg.category}_{cfg.seed}.mp4", cfg.fps)
    meta = {
        "question": str(obs["instruction"]),
        "category": step["category"],
        "affordance": step["affordance"],
        "success": bool(step["success"]),
        "part": step.get("part", ""),
        "lift_height": float(step["lift_height"]),
        "replayed_as_scored": bool(abs(filmed.lift_height - step["lift_height"]) < 1e-9),
    }
    return Clip(path, len(frames), time.perf_counter() - t0, meta)


def main(argv: list[str] | None = None) -> Clip:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--out", default=ClipConfig.out, help="folder of the MP4")
    p.add_argument("--seed", type=int, default=ClipConfig.seed, help="episode seed")
    p.add_argument("--category", default=ClipConfig.category, help="object category")
    p.add_argument("--width", type=int, default=ClipConfig.width, help="pixels")
    p.add_argument("--height", type=int, default=ClipConfig.height, help="pixels")
    p.add_argument("--fps", type=int, default=ClipConfig.fps, help="frames per simulated second")
    a = p.parse_args(argv)
    clip = record_grasp(ClipConfig(a.out, a.seed, a.category, a.width, a.height, a.fps))
    print(f"wrote {clip.path} ({clip.frames} frames, {clip.seconds:.1f} s): {clip.info}")
    return clip


if __name__ == "__main__":
    main()
