"""Action primitives whose outcome physics decides: grasp-and-lift, and touch.

``grasp`` moves the welded hand through pre-grasp -> approach -> close -> lift
-> hold (-> shake), all simulated; the object is "lifted and held" only if it
ends up off the table, between the fingers.  Closing ramps the fingers'
target past closed, so they meet the object at a bounded speed and then
squeeze at the force limit; an object still resting on the table after the
lift (headphones hanging from the band), or swinging back onto it while held
(a hat by its brim), is lifted further, in steps.
``touch`` sweeps the probe's sphere tip along a ray until its first contact
with the object or the table, and refuses strokes that start where no probe
could be (below the table top, inside the object, or shut inside one of its
cavities).  Both watch for a physics blow-up (:meth:`Scene.blowup`: NaN,
exploding velocity, deep penetration, or MuJoCo's own instability warnings)
and report it in the result rather than raising.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from affsim.checks import check_float
from affsim.sim.grasp_pose import GraspPose
from affsim.sim.gripper import mat_to_quat
from affsim.sim.scene import Contact, GraspOutcome, Scene

# Why a touch stroke may not start where it does (TouchResult.start_blocked).
BELOW_TABLE = "below_table"  # the tip starts below the table top (or in it)
INSIDE_OBJECT = "inside_object"  # the tip starts overlapping the object's geometry
ENCLOSED = "enclosed"  # the tip starts in a cavity the object closes on every side
START_BLOCKED = (BELOW_TABLE, INSIDE_OBJECT, ENCLOSED)


@dataclass(frozen=True)
class GraspConfig:
    """Timing and thresholds of the grasp primitive."""

    pregrasp_distance: float = 0.10  # m back along the approach
    approach_time: float = 0.6  # s
    close_time: float = 0.5  # s
    lift_height: float = 0.10  # m
    lift_time: float = 1.0  # s
    # Objects that hang below the fingers (headphones held by the band, a hat
    # by its brim) can still rest on the table after lift_height, or have
    # barely risen: keep lifting in steps of lift_step while they do and the
    # fingers hold them, up to max_lift_height, as a robot would that sees the
    # object still down.
    lift_step: float = 0.05  # m
    lift_step_time: float = 0.5  # s per step
    max_lift_height: float = 0.30  # m in all
    hold_time: float = 1.0  # s
    shake: bool = False  # shake after holding
    shake_time: float = 1.0  # s
    shake_amplitude: float = 0.02  # m
    min_lift: float = 0.03  # m the object's centre of mass must rise (a mug hung by its handle tilts, so less than lift_height)
    record_every: int = 10  # physics steps between trajectory samples


@dataclass(frozen=True, eq=False)
class GraspResult:
    """Outcome of a grasp.

    Attributes:
        success: lifted and held (both fingers on the object, off the table).
        lifted: the object's centre of mass rose at least ``min_lift`` and it
            no longer touches the table.
        held: both fingers touch the object at the end.
        lift_height: how far the centre of mass rose (m).
        contacts: finger-object contacts right after closing.
        final_contacts: finger-object contacts at the end.
        trajectory: {"time", "tcp", "object_pos" (centre of mass),
            "object_quat"} arrays sampled during the run.
        blowup: "" or what went wrong (one of :data:`affsim.sim.scene.BLOWUPS`).
        phase: the last phase reached.
    """

    success: bool
    lifted: bool
    held: bool
    lift_height: float
    contacts: tuple[Contact, ...]
    final_contacts: tuple[Contact, ...]
    trajectory: dict[str, np.ndarray] = field(repr=False)
    blowup: str = ""
    phase: str = ""


@dataclass(frozen=True, eq=False)
class TouchResult:
    """Outcome of a touch.

    Attributes:
        hit: the probe touched the object before the end of the ray.
        contact: the first object contact (None if none).
        hit_table: the probe hit the table first.
        distance: distance travelled from the start to the contact (m).
        blowup: "" or what went wrong (one of :data:`affsim.sim.scene.BLOWUPS`).
        start_blocked: "" if the stroke started in free space above the
            table, else why not (one of :data:`START_BLOCKED`); such a stroke
            touches nothing that counts.
    """

    hit: bool
    contact: Contact | None
    hit_table: bool
    distance: float
    blowup: str = ""
    start_blocked: str = ""


def finger_contacts(scene: Scene) -> tuple[Contact, ...]:
    """Contacts between either finger and the object, now (:meth:`Scene.finger_contacts`)."""
    return scene.finger_contacts()


class StepRunner:
    """Steps the scene, records the trajectory, stops at a blow-up (shared by the primitives)."""

    def __init__(self, scene: Scene, every: int, on_sample=None) -> None:
        self.scene, self.every, self.blowup = scene, every, ""
        self.on_sample = on_sample
        self.log: dict[str, list] = {"time": [], "tcp": [], "object_pos": [], "object_quat": []}
        self.steps = 0

    def run(self, n: int, mocap_path=None, ctrl_path=None) -> bool:
        """Step ``n`` times; the paths map progress u in (0, 1] to mocap position / finger target."""
        s = self.scene
        for k in range(n):
            if mocap_path is not None:
                s.set_hand_pose(mocap_path((k + 1) / n))
            if ctrl_path is not None:
                s.set_fingers(ctrl_path((k + 1) / n))
            mujoco.mj_step(s.model, s.data)
            self.steps += 1
            if self.steps % self.every == 0:
                self.log["time"].append(float(s.data.time))
                self.log["tcp"].append(s.hand_frame.xpos.copy())
                self.log["object_pos"].append(s.object_frame.xipos.copy())
                self.log["object_quat"].append(s.object_frame.xquat.copy())
                self.blowup = s.blowup()
                if self.blowup:
                    return False
                if self.on_sample is not None:
                    self.on_sample(s)
        return True

    def trajectory(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.log.items()}


def _lift_while_low(scene, run, top, target, rest_z, cfg, steps) -> tuple[bool, np.ndarray]:
    """Lift in ``cfg.lift_step`` steps while both fingers hold the object and it
    still rests on the table or its centre of mass has risen less than
    ``cfg.min_lift`` above ``rest_z`` (it hangs from the fingers), up to
    ``cfg.max_lift_height``: (no blow-up, the TCP's last target)."""
    ok = True
    while ok and top[2] - target[2] + cfg.lift_step <= cfg.max_lift_height + 1e-9:
        low = scene.touches_table() or scene.object_com()[2] - rest_z < cfg.min_lift
        if not low or {c.finger for c in scene.finger_contacts()} != {0, 1}:
            break
        higher = top + np.array([0.0, 0.0, cfg.lift_step])
        ok = run.run(steps(cfg.lift_step_time), _smooth_path(top, higher))
        top = higher
    return ok, top


def grasp(
    scene: Scene,
    pose: GraspPose,
    cfg: GraspConfig = GraspConfig(),
    on_sample: Callable[[Scene], None] | None = None,
) -> GraspResult:
    """Execute a grasp at ``pose`` (TCP position, hand rotation, opening width).

    Args:
        scene: the scene to act in (its state is changed).
        pose: where and how to grasp.
        cfg: the primitive's phases and thresholds.
        on_sample: called with the scene at every trajectory sample (every
            ``cfg.record_every`` physics steps), e.g. to render a video frame;
            it must only read the state.

    Returns a GraspResult; never raises on a physics failure.
    """
    m, d = scene.model, scene.data
    dt = m.opt.timestep
    steps = lambda seconds: max(1, round(seconds / dt))  # noqa: E731
    quat = mat_to_quat(pose.rotation)
    target = np.asarray(pose.position, dtype=float)
    pre = target - cfg.pregrasp_distance * pose.approach
    opening = float(np.clip(pose.width, 0.0, scene.cfg.gripper.max_opening))
    half = opening / 2
    scene.reset_hand(pre, quat, opening)
    mujoco.mj_forward(m, d)
    com0 = scene.object_com()
    run = StepRunner(scene, cfg.record_every, on_sample)
    phase = "approach"
    ok = run.run(steps(cfg.approach_time), lambda u: pre + u * (target - pre))
    contacts: tuple[Contact, ...] = ()
    if ok:
        phase = "close"
        # Ramp the fingers' target from open to past closed: they close at a
        # bounded speed and the squeeze builds up after contact instead of
        # slamming a light object out of the grasp at the force limit.
        squeeze = scene.cfg.dynamics.squeeze_target
        ok = run.run(steps(cfg.close_time), ctrl_path=lambda u: half + (squeeze - half) * u)
        contacts = scene.finger_contacts()
    top = target + np.array([0.0, 0.0, cfg.lift_height])
    if ok:
        phase = "lift"
        ok = run.run(steps(cfg.lift_time), _smooth_path(target, top))
    if ok:
        ok, top = _lift_while_low(scene, run, top, target, com0[2], cfg, steps)
    if ok:
        phase = "hold"
        ok = run.run(steps(cfg.hold_time))
    # Something held by a far edge (a hat by its brim) still swings after the
    # lift and can come back down onto the table: lift on and hold again, as
    # long as the fingers hold it and there is height left.
    while ok and scene.touches_table():
        before = top
        ok, top = _lift_while_low(scene, run, top, target, com0[2], cfg, steps)
        if top is before:
            break
        if ok:
            ok = run.run(steps(cfg.hold_time))
    if ok and cfg.shake:
        phase = "shake"
        axis = pose.rotation[:, 0]
        ok = run.run(
            steps(cfg.shake_time),
            lambda u: top + cfg.shake_amplitude * np.sin(6 * np.pi * u) * axis,
        )
    if ok:
        out = scene.grasp_outcome(com0[2], cfg.min_lift)
    else:
        # Blown up: no contacts and no rise count (only a min_lift <= 0 still
        # calls an object off the table lifted).
        lifted = 0.0 >= cfg.min_lift and not scene.touches_table()
        out = GraspOutcome(bool(lifted), False, 0.0, ())
    return GraspResult(
        success=bool(ok and out.success),
        lifted=out.lifted,
        held=out.held,
        lift_height=out.lift_height,
        contacts=contacts,
        final_contacts=out.contacts,
        trajectory=run.trajectory(),
        blowup=run.blowup,
        phase=phase,
    )


def touch(
    scene: Scene,
    start: np.ndarray,
    direction: np.ndarray,
    *,
    max_distance: float = 0.3,
    step: float = 0.002,
) -> TouchResult:
    """Sweep the probe tip from ``start`` along ``direction`` to its first contact.

    The sweep is kinematic (the object does not move while the probe
    approaches); the first object contact is located to 0.1 mm by bisection.
    The table is static like the probe, so MuJoCo never reports their
    contact: the sweep stops where the tip sphere meets the table's box,
    found exactly by a ray test, and a table hit is ``hit_table``.

    A stroke that starts below the table top, with the tip overlapping the
    object, or in a cavity the object closes on every side (a shut
    refrigerator) is refused: ``start_blocked`` names why, and ``hit`` is
    False (``contact`` still says what the tip overlapped, if anything).

    ``max_distance`` and ``step`` must be finite and positive: an infinite
    sweep would never end.
    """
    max_distance = check_float("max_distance", max_distance, 0.0, low_open=True, unit="m")
    step = check_float("step", step, 0.0, low_open=True, unit="m")
    m, d = scene.model, scene.data
    u = np.asarray(direction, dtype=float)
    u = u / np.linalg.norm(u)
    p0 = np.asarray(start, dtype=float)
    radius = float(m.geom_size[scene.probe_tip][0])
    scene.park_tools()
    # Orient the probe so its shaft trails behind the tip.
    scene.set_probe_pose(quat=mat_to_quat(frame_z(u)))

    def contact_at(s: float):
        scene.set_probe_pose(p0 + s * u)
        mujoco.mj_forward(m, d)
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if scene.probe_tip in (g1, g2):
                other = g2 if g1 == scene.probe_tip else g1
                return other, c.pos.copy()
        # MuJoCo makes no contact between two static bodies: a fixed base's (and
        # the mocap probe's); find the tip's overlap with the base by distance.
        return _static_base_contact(scene)

    table_s = _table_entry(scene, p0, u, radius)
    blocked = BELOW_TABLE if p0[2] < scene.table_top + radius else ""
    reach = min(max_distance, table_s)
    lo, hi, found = 0.0, None, None
    s = 0.0
    while s <= reach:
        found = contact_at(s)
        if found is not None:
            hi = s
            break
        lo = s
        s += step
    if hi is None and lo < reach < max_distance:
        # The table stops the sweep between two steps: an object resting on it
        # may still come first, in that last stretch.
        found = contact_at(reach)
        hi = reach if found is not None else None
    if hi is not None and hi > 0.0:
        while hi - lo > 1e-4:
            mid = (lo + hi) / 2
            hit = contact_at(mid)
            if hit is None:
                lo = mid
            else:
                hi, found = mid, hit
    blowup = scene.blowup() if hi is not None else ""
    scene.park_tools()
    part = int(scene.geom_part[found[0]]) if found is not None else -1
    if not blocked and hi == 0.0 and part >= 0:
        blocked = INSIDE_OBJECT
    if not blocked and _enclosed(scene, p0):
        blocked = ENCLOSED
    if hi is None:
        on_table = table_s <= max_distance
        return TouchResult(
            False, None, on_table, table_s if on_table else max_distance, "", blocked
        )
    if part < 0:
        return TouchResult(False, None, found[0] == scene.table_geom, hi, blowup, blocked)
    p = scene.obj.parts[part]
    c = Contact(found[1], part, p.name, tuple(sorted(p.affordances)), -1)
    return TouchResult(not blocked, c, False, hi, blowup, blocked)


def _static_base_contact(scene: Scene) -> tuple[int, np.ndarray] | None:
    """(geom, position) of the first fixed-base collision geom the probe tip overlaps, or None.

    Only scenes with a fixed base (``Scene.fixed_geoms`` not empty) have any;
    a geom is tested only when its bounding sphere reaches the tip's.
    """
    geoms = scene.fixed_geoms
    if not len(geoms):
        return None
    m, d, tip = scene.model, scene.data, scene.probe_tip
    gap = np.linalg.norm(d.geom_xpos[geoms] - d.geom_xpos[tip], axis=1)
    near = geoms[gap <= m.geom_rbound[geoms] + m.geom_rbound[tip]]
    fromto = np.zeros(6)
    for g in near:
        if mujoco.mj_geomDistance(m, d, tip, int(g), 0.0, fromto) < 0:
            return int(g), fromto[3:].copy()
    return None


def _table_entry(scene: Scene, p0: np.ndarray, u: np.ndarray, radius: float) -> float:
    """Distance along ``u`` from ``p0`` at which a sphere of ``radius`` meets the table.

    The table's box grown by ``radius`` (exact on its faces, slightly early
    at its edges); 0 if the sphere starts in it, inf if it never meets it.
    """
    g = scene.table_geom
    centre = scene.model.geom_pos[g]
    half = scene.model.geom_size[g] + radius
    lo, hi = centre - half, centre + half
    t0, t1 = 0.0, np.inf
    for k in range(3):
        if abs(u[k]) < 1e-12:
            if not lo[k] <= p0[k] <= hi[k]:
                return np.inf
            continue
        a, b = (lo[k] - p0[k]) / u[k], (hi[k] - p0[k]) / u[k]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
        if t0 > t1:
            return np.inf
    return float(t0)


def _ray_directions(n: int = 512) -> np.ndarray:
    """(n, 3) unit vectors spread evenly over the sphere (a Fibonacci lattice).

    Dense, because a cavity the probe can reach may open only through a slit
    (a door swung a few degrees open): 26 directions missed one such opening.
    """
    i = np.arange(n) + 0.5
    polar = np.arccos(1 - 2 * i / n)
    azimuth = np.pi * (1 + np.sqrt(5.0)) * i
    return np.stack(
        [np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)], axis=1
    )


_RAYS = _ray_directions()
_OBJECT_GROUP = np.array([0, 0, 0, 1, 0, 0], dtype=np.uint8)  # the object's collision pieces


def _enclosed(scene: Scene, point: np.ndarray) -> bool:
    """Whether the object closes ``point`` in on every side (a shut cavity, or its inside).

    Rays cast from ``point`` in 512 directions against the object's collision
    pieces: if every one hits, there is no straight way out a probe could
    have come in by.  The table does not count, so a point under a chair or
    a table (open to the side or below) is not enclosed.
    """
    m, d = scene.model, scene.data
    n = len(_RAYS)
    geom = np.full(n, -1, dtype=np.int32)
    dist = np.full(n, -1.0)
    mujoco.mj_multiRay(
        m,
        d,
        np.asarray(point, dtype=float),
        _RAYS.reshape(-1),
        _OBJECT_GROUP,
        True,
        -1,
        geom,
        dist,
        None,
        n,
        mujoco.mjMAXVAL,
    )
    return bool(np.all(geom >= 0))


def _smooth_path(a: np.ndarray, b: np.ndarray):
    """u in [0, 1] -> a point from ``a`` to ``b`` with zero speed at both ends."""
    return lambda u: a + (3 * u**2 - 2 * u**3) * (b - a)


def frame_z(z: np.ndarray) -> np.ndarray:
    """(3, 3) a rotation whose z column is the unit vector ``z`` (the probe's frame along a stroke)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)
