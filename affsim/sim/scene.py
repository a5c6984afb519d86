"""A live MuJoCo scene: a table, one LabeledObject as a free body, a gripper, a probe.

The model is built from a ``mujoco.MjSpec`` and cached by
:mod:`affsim.sim.scene_model` (:func:`compile_model`, :class:`SceneConfig` and
the model's names, all re-exported here); this module runs the simulation on
it.  A Scene pickles: the MuJoCo model is rebuilt on unpickling and renderers
are created lazily by the sensors.

:class:`Scene` reads and writes the state by name, through MuJoCo's named views
(``data.joint(name)``, ``data.body(name)``, ``data.actuator(name)``) bound once
when it is built: the hand's pose and fingers, the object's pose, whether the
object touches the table, the finger contacts, a grasp's outcome and whether
the physics blew up.  The primitives and the envs go through these.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from affsim.objects.labeled import LabeledObject
from affsim.sim import gripper as grip
from affsim.sim.scene_model import (
    HAND_JOINT,
    MAX_CAMERAS,
    MAX_IMAGE_HEIGHT,
    MAX_IMAGE_WIDTH,
    MODEL_CACHE_SIZE,
    OBJECT,
    OBJECT_ANCHOR,
    OBJECT_JOINT,
    TABLE,
    MeshInput,
    ObjectInputs,
    SceneConfig,
    build_spec,
    compile_model,
    model_key,
    object_inputs,
)

# What moved to affsim.sim.scene_model stays importable from here.
__all__ = [
    "BLOWUPS",
    "HAND_JOINT",
    "INSTABILITY_WARNINGS",
    "MAX_CAMERAS",
    "MAX_IMAGE_HEIGHT",
    "MAX_IMAGE_WIDTH",
    "MAX_PENETRATION",
    "MAX_SPEED",
    "MODEL_CACHE_SIZE",
    "OBJECT",
    "OBJECT_JOINT",
    "TABLE",
    "Contact",
    "GraspOutcome",
    "MeshInput",
    "ObjectInputs",
    "Scene",
    "SceneConfig",
    "build_spec",
    "compile_model",
    "model_key",
    "object_inputs",
]

MAX_SPEED = 50.0  # m/s or rad/s: any dof faster than this is a blow-up
MAX_PENETRATION = 0.015  # m: a contact deeper than this is a blow-up
# MuJoCo's own instability warnings and the blow-up each is reported as.  On a
# NaN, Inf or huge (> mjMAXVAL) value in qpos, qvel or qacc, mj_step resets the
# data to the model's initial state (auto-reset), so the state looks sane
# afterwards: only the warning's counter (``data.warning[i].number``, cleared by
# mj_resetData) remembers it.
INSTABILITY_WARNINGS = (
    (mujoco.mjtWarning.mjWARN_BADQPOS, "bad_qpos"),
    (mujoco.mjtWarning.mjWARN_BADQVEL, "bad_qvel"),
    (mujoco.mjtWarning.mjWARN_BADQACC, "bad_qacc"),
)
# Every value :meth:`Scene.blowup` may return besides "" (checked in this order).
BLOWUPS = ("nan", "velocity", "penetration", *(name for _, name in INSTABILITY_WARNINGS))
_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])  # quaternion w x y z


@dataclass(frozen=True, eq=False)
class Contact:
    """One finger-object (or palm- or probe-object) contact.

    Attributes:
        position: (3,) world frame.
        part: part id in the object, ``part_name`` its name.
        affordances: the part's affordances (vocab order).
        finger: 0 or 1 for the two fingers (-1 for the palm or the probe).
    """

    position: np.ndarray
    part: int
    part_name: str
    affordances: tuple[str, ...]
    finger: int


@dataclass(frozen=True, eq=False)
class GraspOutcome:
    """Whether the object is lifted and held, read off the state (:meth:`Scene.grasp_outcome`).

    Attributes:
        lifted: the object's centre of mass is at least ``min_lift`` above its
            height at rest and the object does not touch the table.
        held: both fingers touch the object.
        lift_height: how far the centre of mass is above its height at rest (m).
        contacts: the finger-object contacts.
    """

    lifted: bool
    held: bool
    lift_height: float
    contacts: tuple[Contact, ...]

    @property
    def success(self) -> bool:
        """Lifted and held."""
        return self.lifted and self.held


class Scene:
    """A live simulation of one object on the table with the gripper and probe.

    Names are resolved to ids and named views once, here; everything else
    reads and writes the state by them (the methods below), never by
    positional slices of ``qpos``.

    Attributes:
        obj: the LabeledObject.
        cfg: the SceneConfig.
        model, data: MuJoCo model (shared, cached) and this scene's data.
        geom_part: (ngeom,) part id of each object geom (collision or visual), -1 elsewhere.
        seen_part: (ngeom + 1,) the part a sensor sees at a pixel of geom id
            ``g``, at index ``g + 1``: the part of a visual geom, -1 for every
            other geom and (index 0) for no geom.
        object_joint, hand_joint: ``data.joint`` views of the object's and the
            hand's free joints (``qpos`` (7,): position, then quaternion w x y z;
            ``qvel`` (6,)); ``object_joint`` is None for a fixed base
            (``SceneConfig.fixed_base``), held by the mocap body ``object_mocap``
            (its index in ``data.mocap_pos``; -1 for a free object), whose
            collision geoms are ``fixed_geoms`` (empty for a free object).
        object_frame, hand_frame: ``data.body`` views of the object and the hand
            (``xpos``, ``xquat``, ``xmat``, ``xipos``: the centre of mass).
        finger_joints: ``data.joint`` views of the two finger slides
            (``qpos`` (1,): each finger's travel from closed, m).
        finger_actuators: ``data.actuator`` views of their position actuators
            (``ctrl`` (1,): the target travel, m; ``force``).
    """

    def __init__(self, obj: LabeledObject, cfg: SceneConfig = SceneConfig()) -> None:
        self.obj = obj
        self.cfg = cfg
        self._build()

    def _build(self) -> None:
        m = self.model = compile_model(self.obj, self.cfg)
        self.data = mujoco.MjData(m)
        self.object_body = m.body(OBJECT).id
        self.hand_body = m.body(grip.HAND).id
        self.hand_mocap = m.body_mocapid[m.body(grip.MOCAP).id]
        self.probe_mocap = m.body_mocapid[m.body(grip.PROBE).id]
        self.actuators = np.array([m.actuator(a).id for a in grip.ACTUATORS])
        self.pad_geoms = np.array([m.geom(p).id for p in grip.PADS])
        self.finger_bodies = np.array([m.body(b).id for b in grip.FINGERS])
        self.probe_tip = m.geom(grip.PROBE_TIP).id
        self.table_geom = m.geom(TABLE).id
        # The table is a static box: nothing static (the probe) collides with it in MuJoCo.
        self.table_top = float(m.geom_pos[self.table_geom][2] + m.geom_size[self.table_geom][2])
        self.cameras = np.array([m.camera(f"sensor/{i}").id for i in range(MAX_CAMERAS)])
        part_index = {p.name: i for i, p in enumerate(self.obj.parts)}
        self.geom_part = np.full(m.ngeom, -1, dtype=np.int64)
        self.visual_geom = np.zeros(m.ngeom, dtype=bool)
        for g in range(m.ngeom):
            name = m.geom(g).name
            if name.startswith(f"{OBJECT}/visual/"):
                self.geom_part[g] = part_index[name.split("/", 2)[2]]
                self.visual_geom[g] = True
            elif name.startswith(f"{OBJECT}/"):
                self.geom_part[g] = part_index[name.split("/")[1]]
        self.seen_part = np.concatenate([[-1], np.where(self.visual_geom, self.geom_part, -1)])
        self.gripper_geoms = np.array(
            [g for g in range(m.ngeom) if m.geom(g).name.startswith("gripper/")], dtype=np.int64
        )
        d = self.data
        anchor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, OBJECT_ANCHOR)  # -1: a free object
        self.object_joint = None if anchor >= 0 else d.joint(OBJECT_JOINT)
        self.object_mocap = int(m.body_mocapid[anchor]) if anchor >= 0 else -1
        # A fixed base's collision geoms: static, like the probe, so MuJoCo never
        # reports their contacts with it (the touch sweep tests them by distance).
        self.fixed_geoms = (
            np.flatnonzero((self.geom_part >= 0) & ~self.visual_geom & (m.geom_bodyid == self.object_body))
            if anchor >= 0
            else np.zeros(0, dtype=np.int64)
        )
        self.hand_joint = d.joint(HAND_JOINT)
        self.weld = m.equality(grip.WELD).id  # the hand's weld to its mocap body (d.eq_active)
        self.object_frame = d.body(OBJECT)
        self.hand_frame = d.body(grip.HAND)
        self.finger_joints = tuple(d.joint(j) for j in grip.FINGER_JOINTS)
        self.finger_actuators = tuple(d.actuator(a) for a in grip.ACTUATORS)
        mujoco.mj_resetData(m, d)
        self.park_tools()

    # ------------------------------------------------------------------ state

    def set_hand_pose(
        self, position: np.ndarray, quat: np.ndarray | None = None, *, teleport: bool = False
    ) -> None:
        """Command the hand to a pose: move its mocap body, which the weld drags the hand to.

        Args:
            position: (3,) world frame, of the hand frame's origin (the TCP).
            quat: (4,) w x y z orientation; None keeps the commanded one.
            teleport: also put the hand itself there, at rest (its free joint's
                position, orientation and velocity), as at the start of a motion.
        """
        d = self.data
        d.mocap_pos[self.hand_mocap] = position
        if quat is not None:
            d.mocap_quat[self.hand_mocap] = quat
        if teleport:
            hand = self.hand_joint
            hand.qpos[:3] = position
            if quat is not None:
                hand.qpos[3:] = quat
            hand.qvel[:] = 0

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), quaternion (4,) w x y z) of the hand frame, as last computed."""
        return self.hand_frame.xpos.copy(), self.hand_frame.xquat.copy()

    def set_fingers(self, travel: float, *, teleport: bool = False) -> None:
        """Set both finger actuators' target to ``travel`` (m from closed, each finger).

        The pad gap the target commands is ``2 * travel``; a negative travel
        (``GripperDynamics.squeeze_target``) squeezes past closed, at the force
        limit.  ``teleport``: also put the finger slides at ``travel``.
        """
        for actuator in self.finger_actuators:
            actuator.ctrl[0] = travel
        if teleport:
            for joint in self.finger_joints:
                joint.qpos[0] = travel

    def finger_gap(self) -> float:
        """The pad gap now (m): the two fingers' travel from closed, summed."""
        return float(sum(joint.qpos[0] for joint in self.finger_joints))

    def reset_hand(self, position: np.ndarray, quat: np.ndarray, opening: float) -> None:
        """Put the hand at rest at a pose with its fingers ``opening`` apart, and hold it there.

        The start of a motion: hand and mocap at (``position``, ``quat``),
        fingers and their targets at ``opening / 2``.  Positions and contacts
        are stale until the next ``mj_forward`` (or step).
        """
        self.set_fingers(opening / 2, teleport=True)
        self.set_hand_pose(position, quat, teleport=True)

    def set_probe_pose(
        self, position: np.ndarray | None = None, quat: np.ndarray | None = None
    ) -> None:
        """Move the probe (a mocap body) to ``position`` (3,) and turn it to ``quat`` (4,).

        None leaves that part of its pose as it is.
        """
        if position is not None:
            self.data.mocap_pos[self.probe_mocap] = position
        if quat is not None:
            self.data.mocap_quat[self.probe_mocap] = quat

    def park_tools(self) -> None:
        """Move hand and probe far above the scene, fingers open."""
        self.reset_hand(np.array(grip.PARK_HAND), _IDENTITY, self.cfg.gripper.max_opening)
        self.set_probe_pose(grip.PARK_PROBE)
        mujoco.mj_forward(self.model, self.data)

    @property
    def upside_down(self) -> bool:
        """Whether :meth:`place_object` sets the object down on its top (``cfg.upside_down``)."""
        return self.obj.category in self.cfg.upside_down

    def place_object(self, position: np.ndarray, yaw: float, *, settle: bool = True) -> None:
        """Put the object's frame at ``position`` turned by ``yaw`` about z, at rest.

        An object of a category in ``cfg.upside_down`` (hats) is first turned
        half a turn about its x axis and set down on its top.

        Resets all simulation state first (including the solver's warm start
        and MuJoCo's warning counters), so the same placement always gives the
        same episode, bit for bit.
        """
        d = self.data
        mujoco.mj_resetData(self.model, d)
        q = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        pos = np.asarray(position, dtype=float).copy()
        pos[2] = max(pos[2], 0.0) + 1e-4  # never start inside the table
        if self.upside_down:
            # Half a turn about the object's x axis, then the yaw; the object's
            # top (z_max) becomes its lowest point, so lift the frame by it.
            mujoco.mju_mulQuat(q, q.copy(), np.array([0.0, 1.0, 0.0, 0.0]))
            pos[2] += self.obj.bounds[1][2]
        obj = self.object_joint
        if obj is None:  # a fixed base: its mocap body holds it there
            d.mocap_pos[self.object_mocap] = pos
            d.mocap_quat[self.object_mocap] = q
        else:
            obj.qpos[:3] = pos
            obj.qpos[3:] = q
            obj.qvel[:] = 0
        self.park_tools()
        if settle:
            self.step(round(self.cfg.settle_time / self.model.opt.timestep))
            if obj is not None:
                obj.qvel[:] = 0
            mujoco.mj_forward(self.model, d)

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=int(n))

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3)) of the object frame in the world."""
        frame = self.object_frame
        return frame.xpos.copy(), frame.xmat.reshape(3, 3).copy()

    def object_com(self) -> np.ndarray:
        """(3,) the object's centre of mass in the world, as last computed."""
        return self.object_frame.xipos.copy()

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """Object-frame points (n, 3) -> world frame."""
        p, r = self.object_pose()
        return np.asarray(points, dtype=np.float64) @ r.T + p

    def to_object(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 3) -> object frame."""
        p, r = self.object_pose()
        return (np.asarray(points, dtype=np.float64) - p) @ r

    # ------------------------------------------------------------- predicates

    def touches_table(self) -> bool:
        """Whether any of the object's geoms is in contact with the table now."""
        d, table = self.data, self.table_geom
        for i in range(d.ncon):
            c = d.contact[i]
            pair = (int(c.geom1), int(c.geom2))
            if table in pair and max(self.geom_part[g] for g in pair) >= 0:
                return True
        return False

    def hand_contacts(self) -> tuple[Contact, ...]:
        """Contacts between the hand (palm: ``finger`` -1, or either finger) and the object, now."""
        m, d = self.model, self.data
        out = []
        names = self.obj.part_names
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            for obj_g, other in ((g1, g2), (g2, g1)):
                part = self.geom_part[obj_g]
                if part < 0:
                    continue
                body = m.geom_bodyid[other]
                if body in self.finger_bodies:
                    finger = int(np.flatnonzero(self.finger_bodies == body)[0])
                elif body == self.hand_body:
                    finger = -1
                else:
                    continue
                p = self.obj.parts[part]
                affs = tuple(sorted(p.affordances))
                out.append(Contact(c.pos.copy(), int(part), names[part], affs, finger))
        return tuple(out)

    def finger_contacts(self) -> tuple[Contact, ...]:
        """Contacts between either finger and the object, now."""
        return tuple(c for c in self.hand_contacts() if c.finger >= 0)

    def grasp_outcome(self, rest_com_z: float, min_lift: float) -> GraspOutcome:
        """Whether the object is lifted and held now (a grasp's success predicate).

        Args:
            rest_com_z: the height of the object's centre of mass at rest (m).
            min_lift: the rise above it that counts as lifted (m).
        """
        contacts = self.finger_contacts()
        rise = float(self.object_frame.xipos[2] - rest_com_z)
        lifted = rise >= min_lift and not self.touches_table()
        held = {c.finger for c in contacts} == {0, 1}
        return GraspOutcome(bool(lifted), bool(held), rise, contacts)

    def blowup(self) -> str:
        """What blew up, the first of :data:`BLOWUPS` that holds; "" if the physics looks sane.

        "nan": a NaN or Inf in qpos or qvel; "velocity": a dof faster than
        :data:`MAX_SPEED`; "penetration": a contact deeper than
        :data:`MAX_PENETRATION`; "bad_qpos", "bad_qvel", "bad_qacc": MuJoCo
        warned of a bad value there since the last reset (and reset the data
        itself, see :data:`INSTABILITY_WARNINGS`).
        """
        d = self.data
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return "nan"
        if np.abs(d.qvel).max(initial=0.0) > MAX_SPEED:
            return "velocity"
        if d.ncon and d.contact.dist[: d.ncon].min() < -MAX_PENETRATION:
            return "penetration"
        for warning, name in INSTABILITY_WARNINGS:
            if d.warning[warning].number:
                return name
        return ""

    def state(self) -> dict[str, np.ndarray]:
        d = self.data
        return {
            "qpos": d.qpos.copy(),
            "qvel": d.qvel.copy(),
            "mocap_pos": d.mocap_pos.copy(),
            "mocap_quat": d.mocap_quat.copy(),
            "ctrl": d.ctrl.copy(),
            "time": np.array(d.time),
            "warmstart": d.qacc_warmstart.copy(),
        }

    def set_state(self, s: dict[str, np.ndarray]) -> None:
        """Restore a :meth:`state`, solver warm start included, for determinism."""
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.qpos[:], d.qvel[:], d.mocap_pos[:], d.mocap_quat[:], d.ctrl[:] = (
            s["qpos"],
            s["qvel"],
            s["mocap_pos"],
            s["mocap_quat"],
            s["ctrl"],
        )
        d.time = float(s["time"])
        d.qacc_warmstart[:] = s["warmstart"]
        mujoco.mj_forward(self.model, d)

    def __getstate__(self) -> dict:
        return {"obj": self.obj, "cfg": self.cfg, "state": self.state()}

    def __setstate__(self, st: dict) -> None:
        self.obj, self.cfg = st["obj"], st["cfg"]
        self._build()
        self.set_state(st["state"])
