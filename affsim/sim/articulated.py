"""Primitives that move an articulated object's parts: pull (grasp, then follow the part) and push.

``pull`` grasps with the planner's grasp (the approach and close of
:func:`affsim.sim.primitives.grasp`), then pulls compliantly: the hand is let
go of its mocap weld and driven by a bounded force along the direction it has
actually moved (at first straight back out along the approach), its sideways
and turning motion damped, so it follows whatever arc or slide the part
allows instead of fighting the hinge: the motion is measured, never read from
the joint.  A part that does not come at all (a door pulled on the side it
opens away from) is pushed instead.  The pull ends after ``pull_distance`` of
hand travel, when the hand stalls (the part at its stop) or when the fingers
lose the part.

``push`` sweeps the probe to its first contact as :func:`affsim.sim.primitives.touch`
does (the same start checks), then drives it on along the stroke at
``push_speed`` for ``push_distance``, stopping early when the contact force
exceeds ``max_force`` (the part at its stop: a real pusher is force-limited).

Neither reads the joints to act; both report every joint's value before and
after (:func:`affsim.sim.links.joint_values`) for scoring, and watch for a
blow-up like the other primitives.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from affsim.checks import check_float
from affsim.sim.grasp_pose import GraspPose
from affsim.sim.gripper import mat_to_quat
from affsim.sim.links import joint_values
from affsim.sim.primitives import GraspConfig, StepRunner, TouchResult, frame_z, touch
from affsim.sim.scene import Contact, Scene

__all__ = ["PullConfig", "PullResult", "PushConfig", "PushResult", "pull", "push"]


@dataclass(frozen=True)
class PullConfig:
    """Timing and limits of :func:`pull` (grasping as :class:`GraspConfig`)."""

    grasp: GraspConfig = GraspConfig()  # pre-grasp distance, approach and close times
    max_lag: float = 0.01  # m the hand may trail its target on the approach before it stops
    max_start_overlap: float = 0.002  # m the hand may overlap the object at the pre-grasp
    pull_distance: float = 0.5  # m of hand travel at most (a door's 30 degrees at 0.8 m is 0.42 m)
    pull_speed: float = 0.2  # m/s along the measured path
    ramp_time: float = 0.3  # s over which the target speed rises from 0
    max_force: float = 40.0  # N the hand pulls with at most (the fingers hold 2 x 40 N squeezed)
    gain: float = 300.0  # N per m/s of speed deficit
    side_damping: float = 60.0  # N per m/s of the hand's motion across the pull
    turn_stiffness: float = 3.0  # N m per rad the approach is off the motion's line
    turn_damping: float = 0.5  # N m per rad/s of the hand's turning
    period: float = 0.02  # s between updates of the pull direction
    # The direction is re-estimated from the hand's motion once it has moved this far
    # since the last estimate; slower, the last direction is kept.
    min_motion: float = 0.002  # m
    stall_time: float = 0.3  # s with less than min_motion of travel: the part is at its stop
    lost_time: float = 0.1  # s without a finger on the part: it slipped out of the hand
    max_time: float = 5.0  # s of pulling at most
    # A part that stalls before the hand has travelled this far is pushed
    # instead (once): the hand holds the handle either way.  0: never.
    reverse_within: float = 0.02  # m

    def __post_init__(self) -> None:
        for name in ("max_lag", "max_start_overlap", "pull_distance", "pull_speed", "ramp_time", "max_force", "gain", "period", "min_motion", "stall_time", "lost_time", "max_time"):
            check_float(name, getattr(self, name), 0.0, low_open=True)
        for name in ("reverse_within", "side_damping", "turn_stiffness", "turn_damping"):
            check_float(name, getattr(self, name), 0.0)


@dataclass(frozen=True, eq=False)
class PullResult:
    """Outcome of a pull.

    Attributes:
        first_contact: the first hand-object contact of the approach and close
            (None if the hand touched nothing).
        contacts: finger-object contacts right after closing.
        held: both fingers touched the part after closing.
        joints_before, joints_after: {joint name: value} at the start and end.
        travel: the hand's path length while pulling (m).
        stop: why the pull ended: "distance", "stalled", "lost", "time",
            "not_held" (never pulled), "start_blocked" (the pre-grasp
            overlaps the object: nothing was simulated), or "blowup".
        trajectory: as :class:`affsim.sim.primitives.GraspResult`'s.
        blowup: "" or what went wrong (:data:`affsim.sim.scene.BLOWUPS`).
        approach_blocked: the hand was held back before reaching the grasp
            (it closed where it stopped).
        pushed: the part did not come, and the hand pushed it instead.
    """

    first_contact: Contact | None
    contacts: tuple[Contact, ...]
    held: bool
    joints_before: dict[str, float]
    joints_after: dict[str, float]
    travel: float
    stop: str
    trajectory: dict[str, np.ndarray] = field(repr=False)
    blowup: str = ""
    approach_blocked: bool = False
    pushed: bool = False


def _hand_overlap(scene: Scene) -> float:
    """How deep the hand overlaps the object or the table now (m, 0 if it does not)."""
    m, d = scene.model, scene.data
    hand_bodies = (scene.hand_body, *scene.finger_bodies)
    deepest = 0.0
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        on_object = scene.geom_part[g1] >= 0 or scene.geom_part[g2] >= 0 or scene.table_geom in (g1, g2)
        if on_object and (m.geom_bodyid[g1] in hand_bodies or m.geom_bodyid[g2] in hand_bodies):
            deepest = max(deepest, -float(c.dist))
    return deepest


def pull(scene: Scene, pose: GraspPose, cfg: PullConfig = PullConfig()) -> PullResult:
    """Grasp at ``pose``, then pull along the motion the part allows (module docstring).

    Returns a PullResult; never raises on a physics failure.
    """
    m, d = scene.model, scene.data
    dt = m.opt.timestep
    steps = lambda seconds: max(1, round(seconds / dt))  # noqa: E731
    g = cfg.grasp
    quat = mat_to_quat(pose.rotation)
    target = np.asarray(pose.position, dtype=float)
    pre = target - g.pregrasp_distance * pose.approach
    half = float(np.clip(pose.width, 0.0, scene.cfg.gripper.max_opening)) / 2
    before = joint_values(scene)
    scene.reset_hand(pre, quat, 2 * half)
    mujoco.mj_forward(m, d)
    first: list[Contact] = []
    if _hand_overlap(scene) > cfg.max_start_overlap:
        # The pre-grasp is inside the object or the table (a grasp aimed from within
        # a cabinet): no hand could be there, and stepping from it would blow the
        # contact up.  The hand goes back out of the way.
        scene.park_tools()
        return PullResult(None, (), False, before, before, 0.0, "start_blocked", {}, "", False)

    def watch(s: Scene) -> None:
        if not first:
            first.extend(s.hand_contacts()[:1])

    run = StepRunner(scene, 1, watch)  # every step: the first touch must not be missed
    blocked: list[np.ndarray] = []

    def approach(u: float) -> np.ndarray:
        # A guarded move: a hand held back by a fixed base (a grasp aimed into a
        # cabinet) stops where it is instead of being dragged into it.
        if not blocked and np.linalg.norm(d.mocap_pos[scene.hand_mocap] - scene.hand_frame.xpos) > cfg.max_lag:
            blocked.append(scene.hand_frame.xpos.copy())
        return blocked[0] if blocked else pre + u * (target - pre)

    ok = run.run(steps(g.approach_time), approach)
    contacts: tuple[Contact, ...] = ()
    if ok:
        squeeze = scene.cfg.dynamics.squeeze_target
        ok = run.run(steps(g.close_time), ctrl_path=lambda u: half + (squeeze - half) * u)
        contacts = scene.finger_contacts()
    run.on_sample = None
    run.every = g.record_every
    held = {c.finger for c in contacts} == {0, 1}
    travel, stop, pushed = 0.0, "not_held", False
    if ok and held:
        travel, stop, pushed = _follow(scene, run, -np.asarray(pose.approach, dtype=float), cfg, steps)
    if run.blowup:
        stop = "blowup"
    return PullResult(
        first_contact=first[0] if first else None,
        contacts=contacts,
        held=held,
        joints_before=before,
        joints_after=joint_values(scene),
        travel=travel,
        stop=stop,
        trajectory=run.trajectory(),
        blowup=run.blowup,
        approach_blocked=bool(blocked),
        pushed=pushed,
    )


def _follow(scene: Scene, run: StepRunner, direction: np.ndarray, cfg: PullConfig, steps) -> tuple[float, str, bool]:
    """The compliant pull: (hand travel, why it stopped, whether it turned to pushing).

    The weld to the mocap body is switched off and the hand is driven by a
    force along ``u``, proportional to its speed deficit and clamped to
    ``cfg.max_force`` (a velocity loop that saturates: the pull of a person,
    not of a position servo), with its sideways and turning motion damped.
    ``u`` follows the hand's measured motion.
    """
    d = scene.data
    hand, body = scene.hand_frame, scene.hand_body
    d.eq_active[scene.weld] = 0
    u = direction / np.linalg.norm(direction)
    n_period = steps(cfg.period)
    last = hand.xpos.copy()  # where the direction was last estimated
    prev = last.copy()
    travel, t, still, lost = 0.0, 0.0, 0.0, 0.0
    reverse = cfg.reverse_within > 0
    sense = 1.0  # pulling (the approach against the motion); -1 once pushing
    stop = ""
    try:
        while not stop:
            for _ in range(n_period):
                v = scene.hand_joint.qvel[:3]
                along = float(v @ u)
                ramp = min(1.0, (t + 1e-9) / cfg.ramp_time)
                force = float(np.clip(cfg.gain * (ramp * cfg.pull_speed - along), -cfg.max_force, cfg.max_force))
                frame = hand.xmat.reshape(3, 3)
                omega = frame @ scene.hand_joint.qvel[3:]  # a free joint's is local
                # A handle on a door or drawer front moves along the front's normal:
                # keep the approach along the motion, so the palm stays square to the
                # front as it swings (a round bar would let the hand roll onto it).
                align = np.cross(frame[:, 2], -sense * u)
                d.xfrc_applied[body, :3] = force * u - cfg.side_damping * (v - along * u)
                d.xfrc_applied[body, 3:] = cfg.turn_stiffness * align - cfg.turn_damping * omega
                if not run.run(1):
                    return travel, "blowup", sense < 0
            t += cfg.period
            now = hand.xpos.copy()
            dist = float(np.linalg.norm(now - prev))
            travel += dist
            prev = now
            moved = now - last
            if np.linalg.norm(moved) >= cfg.min_motion:
                # Follow the measured motion; the old direction damps the estimate's noise.
                u = 0.5 * u + 0.5 * moved / np.linalg.norm(moved)
                u /= np.linalg.norm(u)
                last = now
            slow = dist < 0.1 * cfg.pull_speed * cfg.period and t > cfg.ramp_time
            still = still + cfg.period if slow else 0.0
            lost = lost + cfg.period if not scene.finger_contacts() else 0.0
            if travel >= cfg.pull_distance:
                stop = "distance"
            elif t >= cfg.max_time:
                stop = "time"
            elif lost >= cfg.lost_time:
                stop = "lost"
            elif still >= cfg.stall_time:
                if reverse and travel < cfg.reverse_within:
                    # It does not come this way (a door pulled on the side it opens
                    # away from): push instead, once; the hand holds the handle either way.
                    u, reverse, still, last, t, sense = -u, False, 0.0, now.copy(), 0.0, -1.0
                else:
                    stop = "stalled"
    finally:
        d.xfrc_applied[body] = 0.0
    return travel, stop, sense < 0


@dataclass(frozen=True)
class PushConfig:
    """The stroke and limits of :func:`push`."""

    push_distance: float = 0.2  # m the probe is driven past its first contact at most
    push_speed: float = 0.2  # m/s
    # s over which the probe's speed rises from 0: a step to full speed would hit a
    # 40 kg door leaf with an impulse, not a push
    ramp_time: float = 0.5
    max_force: float = 80.0  # N on the probe (mean over force_window): more, and the part is at its stop
    force_window: float = 0.02  # s
    sweep_step: float = 0.002  # m between contact tests of the approach sweep
    settle_time: float = 0.3  # s after the probe is withdrawn, before the joints are read

    def __post_init__(self) -> None:
        for name in ("push_distance", "push_speed", "ramp_time", "max_force", "force_window", "sweep_step", "settle_time"):
            check_float(name, getattr(self, name), 0.0, low_open=True)


@dataclass(frozen=True, eq=False)
class PushResult:
    """Outcome of a push.

    Attributes:
        touch: the approach sweep's :class:`TouchResult` (its ``contact`` is
            the first contact; ``start_blocked`` as for a touch).
        joints_before, joints_after: {joint name: value} at the start and end.
        travel: how far the probe was driven past the first contact (m).
        stop: "distance", "force" (the contact force passed ``max_force``),
            "no_contact" (the sweep touched nothing or started blocked), or "blowup".
        blowup: "" or what went wrong.
    """

    touch: TouchResult
    joints_before: dict[str, float]
    joints_after: dict[str, float]
    travel: float
    stop: str
    blowup: str = ""


def _probe_force(scene: Scene) -> float:
    """Total normal force on the probe tip now (N)."""
    m, d = scene.model, scene.data
    f6, total = np.zeros(6), 0.0
    for i in range(d.ncon):
        c = d.contact[i]
        if scene.probe_tip in (int(c.geom1), int(c.geom2)):
            mujoco.mj_contactForce(m, d, i, f6)
            total += abs(f6[0])
    return total


def push(
    scene: Scene,
    start: np.ndarray,
    direction: np.ndarray,
    *,
    max_distance: float = 0.3,
    cfg: PushConfig = PushConfig(),
) -> PushResult:
    """Sweep the probe from ``start`` along ``direction`` to its first contact, then push on.

    Returns a PushResult; never raises on a physics failure.
    """
    max_distance = check_float("max_distance", max_distance, 0.0, low_open=True, unit="m")
    before = joint_values(scene)
    u = np.asarray(direction, dtype=float)
    u = u / np.linalg.norm(u)
    p0 = np.asarray(start, dtype=float)
    res = touch(scene, p0, u, max_distance=max_distance, step=cfg.sweep_step)
    if not res.hit:
        return PushResult(res, before, joint_values(scene), 0.0, "no_contact", res.blowup)
    m, d = scene.model, scene.data
    dt = m.opt.timestep
    quat = mat_to_quat(frame_z(u))
    tip0 = p0 + max(res.distance - 1e-4, 0.0) * u
    scene.set_probe_pose(tip0, quat)
    mujoco.mj_forward(m, d)
    travel, stop, blowup = 0.0, "distance", ""
    window = max(1, round(cfg.force_window / dt))
    forces: list[float] = []
    t = 0.0
    while travel < cfg.push_distance:
        t += dt
        travel = min(cfg.push_distance, travel + cfg.push_speed * min(1.0, t / cfg.ramp_time) * dt)
        scene.set_probe_pose(tip0 + travel * u)
        mujoco.mj_step(m, d)
        blowup = scene.blowup()
        if blowup:
            stop = "blowup"
            break
        forces.append(_probe_force(scene))
        if len(forces) >= window and float(np.mean(forces[-window:])) > cfg.max_force:
            stop = "force"
            break
    scene.park_tools()
    if not blowup:  # the part coasts on its damping: score where it comes to rest
        scene.step(round(cfg.settle_time / dt))
        blowup = scene.blowup()
    return PushResult(res, before, joint_values(scene), travel, stop, blowup)
