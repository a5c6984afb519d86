"""The floating parallel-jaw gripper and the touch probe, added to an MjSpec.

The hand is a free body welded to a mocap body: moving the mocap body drags
the hand along with a stiff but finite weld, so the hand still feels contact
forces (it cannot tunnel through the table the way a kinematic mocap would).
The two fingers slide along the hand's y axis, each driven by a position
actuator whose force is clamped to ``finger_force``: squeezing harder than a
real Franka hand (70 N) is impossible.  Closing targets a position past
closed (``squeeze_target``), so a grasp squeezes at the force limit.

The probe is a mocap body with a small sphere tip: it is moved kinematically
along a ray and reports the first contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.physics import PhysicsConfig

PARK_HAND = (0.0, 0.0, 5.0)  # where the hand waits, far above the scene
PARK_PROBE = (0.5, 0.0, 5.0)

HAND = "gripper/hand"
MOCAP = "gripper/mocap"
FINGERS = ("gripper/finger_left", "gripper/finger_right")
FINGER_JOINTS = ("gripper/slide_left", "gripper/slide_right")
ACTUATORS = ("gripper/act_left", "gripper/act_right")
PADS = ("gripper/pad_left", "gripper/pad_right")
PROBE = "probe"
PROBE_TIP = "probe/tip"
WELD = "gripper/weld"


@dataclass(frozen=True)
class GripperDynamics:
    """Actuation of the gripper."""

    finger_force: float = 40.0  # N, per finger, force limit
    finger_kp: float = 400.0  # N/m position gain
    # Closing commands each finger this far past closed, so that it squeezes
    # at finger_force whatever the object's width (a Franka hand's force-
    # controlled grasp).  A target of 0 would give only kp * half-width:
    # 1 N on a 5 mm headphone band, too little to carry it.  The grasp
    # primitive ramps the target there over its closing time.
    squeeze_target: float = -0.1  # m
    finger_damping: float = 20.0  # N s/m
    hand_mass: float = 0.7  # kg
    finger_mass: float = 0.05  # kg
    weld_solref: tuple[float, float] = (0.01, 1.0)


def add_gripper(
    spec: mujoco.MjSpec,
    gspec: GripperSpec = GripperSpec(),
    dyn: GripperDynamics = GripperDynamics(),
    physics: PhysicsConfig = PhysicsConfig(),
) -> None:
    """Add the hand (mocap + welded free body, two fingers) to ``spec``."""
    wb = spec.worldbody
    wb.add_body(name=MOCAP, mocap=True, pos=list(PARK_HAND))
    hand = wb.add_body(name=HAND, pos=list(PARK_HAND), gravcomp=1.0)
    hand.add_freejoint(name="gripper/free")
    sx, sy, sz = gspec.palm_size
    palm_z = gspec.palm_face_z - sz / 2
    hand.add_geom(
        name="gripper/palm",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[sx / 2, sy / 2, sz / 2],
        pos=[0, 0, palm_z],
        mass=dyn.hand_mass,
        rgba=[0.85, 0.85, 0.88, 1],
    )
    half_len = gspec.finger_length / 2
    finger_z = gspec.fingertip_z - half_len
    for side, (body, joint, act, pad) in enumerate(
        zip(FINGERS, FINGER_JOINTS, ACTUATORS, PADS, strict=True)
    ):
        sign = 1.0 if side == 0 else -1.0
        # Finger body origin sits on the closing axis; the joint slides it outward.
        f = hand.add_body(name=body, pos=[0, 0, 0], gravcomp=1.0)
        f.add_joint(
            name=joint,
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0, sign, 0],
            range=[0.0, gspec.max_opening / 2],
            damping=dyn.finger_damping,
            armature=0.01,
        )
        # The link is the finger behind the pad, set back by pad_thickness from
        # the pad's face over its whole length.
        link_t = gspec.finger_thickness - gspec.pad_thickness
        f.add_geom(
            name=f"{body}/link",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[gspec.finger_width / 2, link_t / 2, half_len],
            pos=[0, sign * (gspec.pad_thickness + link_t / 2), finger_z],
            mass=dyn.finger_mass,
            rgba=[0.3, 0.3, 0.32, 1],
            friction=list(physics.pad_friction),
            condim=physics.condim,
            solref=list(physics.contact_solref),
            solimp=list(physics.contact_solimp),
        )
        # The pad: the proud inner face at the fingertip, high friction.
        f.add_geom(
            name=pad,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[gspec.finger_width / 2, gspec.pad_thickness / 2, gspec.pad_length / 2],
            pos=[0, sign * gspec.pad_thickness / 2, gspec.pad_center_z],
            mass=0.001,
            rgba=[0.1, 0.1, 0.1, 1],
            friction=list(physics.pad_friction),
            condim=physics.condim,
            solref=list(physics.contact_solref),
            solimp=list(physics.contact_solimp),
        )
        spec.add_actuator(
            name=act,
            target=joint,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[dyn.finger_kp] + [0] * 9,
            biasprm=[0, -dyn.finger_kp, 0] + [0] * 7,
            ctrlrange=[dyn.squeeze_target, gspec.max_opening / 2],
            forcerange=[-dyn.finger_force, dyn.finger_force],
            ctrllimited=True,
            forcelimited=True,
        )
    eq = spec.add_equality(name=WELD, type=mujoco.mjtEq.mjEQ_WELD, name1=MOCAP, name2=HAND)
    eq.objtype = mujoco.mjtObj.mjOBJ_BODY
    # anchor at the hand origin, relative pose identity (the two frames coincide), torquescale 1
    eq.data = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1] + [0] * (len(eq.data) - 11)
    eq.solref = list(dyn.weld_solref)


def add_probe(spec: mujoco.MjSpec, gspec: GripperSpec = GripperSpec()) -> None:
    """Add the touch probe: a mocap body with a sphere tip and a thin shaft."""
    probe = spec.worldbody.add_body(name=PROBE, mocap=True, pos=list(PARK_PROBE))
    probe.add_geom(
        name=PROBE_TIP,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[gspec.probe_radius, 0, 0],
        rgba=[0.9, 0.6, 0.1, 1],
    )
    # The shaft extends behind the tip (-z of the probe frame); it never
    # collides, so the first contact is always the tip's.
    probe.add_geom(
        name="probe/shaft",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, -0.01, 0, 0, -0.12],
        size=[gspec.probe_radius * 0.6, 0, 0],
        contype=0,
        conaffinity=0,
        rgba=[0.6, 0.6, 0.6, 1],
    )


def mat_to_quat(rotation: np.ndarray) -> np.ndarray:
    """(4,) MuJoCo quaternion (w, x, y, z) of a 3x3 rotation."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(rotation, dtype=np.float64).reshape(9))
    return q
