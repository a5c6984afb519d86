"""Simulation-core speed and grasp stability, measured as ratios in one run.

Run: ``python -m affsim.benchmarks.sim [--repeats N]``.

* physics steps per second inside a grasp versus raw ``mj_step`` on the same
  model and state (the ratio is the primitives' overhead);
* milliseconds per point-cloud view (render depth + segmentation,
  back-project, label, resample), and per fused 3-view observation;
* milliseconds per grasp and per touch;
* slip of a mug held by its handle for 3 s: how far the mug moves relative
  to the hand during the hold (bound: ``affsim.sim.physics.HOLD_SLIP_BOUND``).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from affsim.benchmarks.results import update_section
from affsim.objects import make_object
from affsim.sim.grasp_pose import GraspPose, hand_rotation
from affsim.sim.physics import HOLD_SLIP_BOUND
from affsim.sim.primitives import GraspConfig, grasp, touch
from affsim.sim.scene import Scene, SceneConfig
from affsim.sim.sensors import CameraConfig, PointCloudSensor


def handle_pose(scene: Scene) -> GraspPose:
    """Side grasp across the outer bar of a mug's handle, from its geometry."""
    obj = scene.obj
    _, rot = scene.object_pose()
    h = obj.part("handle").mesh.vertices
    r = np.linalg.norm(h[:, :2], axis=1)
    centre = h[r > r.max() - 0.012].mean(axis=0)
    out = np.array([centre[0], centre[1], 0.0]) / np.linalg.norm(centre[:2])
    tcp = centre - out * float(obj.params["handle_thickness"]) * 0.2
    return GraspPose(
        scene.to_world(tcp[None])[0],
        hand_rotation(-(rot @ out), rot @ np.cross([0, 0, 1.0], out)),
        0.05,
    )


def _rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, v, quat)
    return out


def hold_slip(seeds: range, scene_cfg: SceneConfig = SceneConfig()) -> list[tuple[float, float]]:
    """Per seed: (slip at the grasped point (m), pivot angle (deg)) over a 3 s hold.

    Slip follows the object's material point that sat at the TCP when the
    hold began: how far it has moved away from the TCP by the end.  Turning
    about the grasp (a hung mug pivots a little) is reported as an angle.
    A grasp that fails gives (nan, nan).  ``scene_cfg`` sets the physics
    (``python -m affsim.benchmarks.noslip`` varies its noslip iterations).
    """
    out = []
    for seed in seeds:
        scene = Scene(make_object("Mug", seed), scene_cfg)
        scene.place_object(np.zeros(3), 0.0)
        cfg = GraspConfig(hold_time=3.0, record_every=5)
        res = grasp(scene, handle_pose(scene), cfg)
        if not res.success:
            out.append((float("nan"), float("nan")))
            continue
        tr = res.trajectory
        hold_start = cfg.approach_time + cfg.close_time + cfg.lift_time
        i0 = int(np.searchsorted(tr["time"] - tr["time"][0], hold_start))
        q0, q1 = tr["object_quat"][i0], tr["object_quat"][-1]
        inv0 = np.array([q0[0], -q0[1], -q0[2], -q0[3]])
        local = _rotate(inv0, tr["tcp"][i0] - tr["object_pos"][i0])  # grasped point, body frame
        now = tr["object_pos"][-1] + _rotate(q1, local)
        dq = np.zeros(4)
        mujoco.mju_mulQuat(dq, q1, inv0)
        angle = float(np.degrees(2 * np.arccos(np.clip(abs(dq[0]), 0, 1))))
        out.append((float(np.linalg.norm(now - tr["tcp"][-1])), angle))
    return out


def step_rates(scene: Scene, n: int = 2000) -> tuple[float, float]:
    """(raw mj_step steps/s, steps/s inside grasp()) on the same model."""
    start = scene.state()
    pose = handle_pose(scene)
    cfg = GraspConfig(hold_time=1.0)
    t = time.perf_counter()
    res = grasp(scene, pose, cfg)
    grasp_rate = (len(res.trajectory["time"]) * cfg.record_every) / (time.perf_counter() - t)
    # raw stepping in the same contact configuration: the mug held at the end
    t = time.perf_counter()
    mujoco.mj_step(scene.model, scene.data, nstep=n)
    raw_rate = n / (time.perf_counter() - t)
    scene.set_state(start)
    return raw_rate, grasp_rate


@dataclass(frozen=True)
class SimBenchConfig:
    """``python -m affsim.benchmarks.sim``."""

    repeats: int = 5  # timed observations, grasps and touches per measure

    def __post_init__(self) -> None:
        if self.repeats < 1:
            raise ValueError(f"repeats must be >= 1, got {self.repeats}")


@dataclass(frozen=True)
class SimBenchResult:
    """What one run measured (rates in steps/s, times in ms, slip in m)."""

    raw_steps_per_s: float
    grasp_steps_per_s: float
    view_ms: float
    view_fps_ms: float
    observation_ms: float
    grasp_ms: float
    touch_ms: float
    slips: tuple[float, ...]  # per lifted mug
    pivots: tuple[float, ...]  # degrees, per lifted mug


def run(cfg: SimBenchConfig) -> SimBenchResult:
    """Measure every figure of the module docstring on a Mug (seed 3)."""
    scene = Scene(make_object("Mug", 3))
    scene.place_object(np.zeros(3), 0.4)
    raw, inside = step_rates(scene)

    rng = np.random.default_rng(0)

    def ms_per_observation(camera: CameraConfig) -> float:
        sensor = PointCloudSensor(camera)
        sensor.observe(scene, rng)  # renderer start-up is not a per-view cost
        t = time.perf_counter()
        for _ in range(cfg.repeats):
            sensor.observe(scene, rng)
        return 1e3 * (time.perf_counter() - t) / cfg.repeats

    view_ms = ms_per_observation(CameraConfig(n_cameras=1))
    view_fps_ms = ms_per_observation(CameraConfig(n_cameras=1, sampler="fps"))
    obs_ms = ms_per_observation(CameraConfig(n_cameras=3))

    start = scene.state()
    grasp_ms, touch_ms = [], []
    for _ in range(cfg.repeats):
        scene.set_state(start)
        t = time.perf_counter()
        grasp(scene, handle_pose(scene))
        grasp_ms.append(1e3 * (time.perf_counter() - t))
        scene.set_state(start)
        t = time.perf_counter()
        touch(scene, np.array([0.0, 0.0, 0.3]), np.array([0.0, 0.0, -1.0]))
        touch_ms.append(1e3 * (time.perf_counter() - t))
    held = [s for s in hold_slip(range(10)) if np.isfinite(s[0])]
    return SimBenchResult(
        raw,
        inside,
        view_ms,
        view_fps_ms,
        obs_ms,
        float(np.mean(grasp_ms)),
        float(np.mean(touch_ms)),
        tuple(s for s, _ in held),
        tuple(a for _, a in held),
    )


def report(r: SimBenchResult) -> str:
    """The RESULTS.md body."""
    ok, angles = r.slips, r.pivots
    return "\n".join(
        [
            "Mug (seed 3) on the table; one process.",
            "",
            "| measure | value |",
            "|---|---:|",
            f"| raw `mj_step` steps/s | {r.raw_steps_per_s:,.0f} |",
            f"| steps/s inside `grasp()` | {r.grasp_steps_per_s:,.0f} |",
            f"| ratio inside / raw | {r.grasp_steps_per_s / r.raw_steps_per_s:.2f} |",
            f"| ms per point-cloud view (320x240, 1 camera, 2048 points, voxel resampling) | {r.view_ms:.1f} |",
            f"| ms per point-cloud view, farthest-point resampling | {r.view_fps_ms:.1f} |",
            f"| ms per fused observation (3 cameras, 2048 points, voxel) | {r.observation_ms:.1f} |",
            f"| ms per grasp (approach, close, lift 10 cm, hold 1 s) | {r.grasp_ms:.0f} |",
            f"| ms per touch | {r.touch_ms:.1f} |",
            f"| handle grasps that lifted (of 10 mugs) | {len(ok)} |",
            f"| slip at the grasped point over a 3 s hold, max over mugs (m) | {max(ok):.5f} |",
            f"| slip at the grasped point, mean (m) | {np.mean(ok):.5f} |",
            f"| stated slip bound (m) | {HOLD_SLIP_BOUND} |",
            f"| pivot about the grasp during the hold, max / mean (deg) | {max(angles):.1f} / {np.mean(angles):.1f} |",
        ]
    )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=SimBenchConfig.repeats, help="timed repeats")
    a = p.parse_args(argv)
    cfg = SimBenchConfig(repeats=a.repeats)
    md = report(run(cfg))
    print(md)
    update_section(
        "sim",
        "Simulation core: speed and hold stability",
        f"python -m affsim.benchmarks.sim --repeats {cfg.repeats}",
        md,
    )


if __name__ == "__main__":
    main()
