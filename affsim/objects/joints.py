"""Joints of articulated objects: which parts move, about or along which axis, how far.

An articulated :class:`~affsim.objects.labeled.LabeledObject` carries
``joints``: each :class:`Joint` names the parts of its moving link (a door
with its window and handle, a lid, a drawer), the axis and a point on it in
the object frame, its range, the value the object's meshes were built at,
its rest value, damping and friction.  Positive motion opens: a hinge turns
its link about ``axis`` by the right-hand rule, a slide moves it along
``axis``.  The meshes stay where the family built them (at ``value``), so
the rigid use of every object is unchanged; :func:`pose_joint` gives the
object with one joint at another value, its parts' meshes and convex pieces
moved with the link.

This module is the object side of articulation.  Scenes build the joints
only when asked (``SceneConfig(articulated=True)``: each link a child body of
the object's base on its joint, :mod:`affsim.sim.scene_model`); by default
every object is still one free body.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from affsim.objects.shape import rotation, translation

if TYPE_CHECKING:  # labeled imports this module
    from affsim.objects.labeled import LabeledObject

__all__ = ["JOINT_KINDS", "Joint", "check_joints", "pose_joint"]

JOINT_KINDS = ("hinge", "slide")
_TOL = 1e-9  # a value this far outside the range counts as at its end (rounding)


def _vector(name: str, v: object, joint: str) -> np.ndarray:
    a = np.array(v, dtype=np.float64)  # a copy: the caller's array stays theirs
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"joint {joint!r}: {name} must be 3 finite numbers, got {v!r}")
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint of an articulated object (object frame, metres and radians).

    Attributes:
        name: unique within the object (``"door"``, ``"lid"``, ``"drawer_0"``).
        kind: ``"hinge"`` (turns about ``axis`` through ``anchor``) or ``"slide"``.
        parts: the names of the parts that move with the link.
        axis: (3,) unit vector; positive values open (right-hand rule for a hinge).
        anchor: (3,) a point on a hinge's axis (a slide's link moves along
            ``axis`` and ``anchor`` only marks where its motion is drawn).
        range: (lo, hi) of the joint value, lo < hi; radians or metres.
        value: the value the object's meshes are in.
        rest: where the joint sits when nothing holds it (closed), in range.
        damping: N m s/rad or N s/m.
        friction: N m or N (dry friction loss).
        counterbalanced: springs carry the link's weight, as a drop-down
            dishwasher door's do, so it stays where it is left (a scene
            gravity-compensates the link); a lid without them falls shut.
    """

    name: str
    kind: str
    parts: tuple[str, ...]
    axis: np.ndarray
    anchor: np.ndarray
    range: tuple[float, float]
    value: float = 0.0
    rest: float = 0.0
    damping: float = 0.5
    friction: float = 0.05
    counterbalanced: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a joint needs a non-empty name, got {self.name!r}")
        if self.kind not in JOINT_KINDS:
            raise ValueError(f"joint {self.name!r}: kind must be one of {JOINT_KINDS}, got {self.kind!r}")
        parts = tuple(self.parts)
        if not parts or not all(isinstance(p, str) for p in parts):
            raise ValueError(f"joint {self.name!r}: parts must name at least one part, got {self.parts!r}")
        object.__setattr__(self, "parts", parts)
        axis = _vector("axis", self.axis, self.name)
        n = float(np.linalg.norm(axis))
        if n < 1e-9:
            raise ValueError(f"joint {self.name!r}: axis must not be zero, got {self.axis!r}")
        axis = axis / n
        axis.flags.writeable = False
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "anchor", _vector("anchor", self.anchor, self.name))
        lo, hi = (float(x) for x in self.range)
        if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
            raise ValueError(
                f"joint {self.name!r}: range must be (lo, hi) with lo < hi, got {self.range!r} "
                "(a joint that cannot move is not a joint: leave the part on the base)"
            )
        object.__setattr__(self, "range", (lo, hi))
        for field_name in ("value", "rest"):
            object.__setattr__(self, field_name, self.clip_checked(field_name, getattr(self, field_name)))
        for field_name in ("damping", "friction"):
            v = float(getattr(self, field_name))
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"joint {self.name!r}: {field_name} must be >= 0, got {v!r}")
            object.__setattr__(self, field_name, v)
        if not isinstance(self.counterbalanced, bool):
            raise TypeError(f"joint {self.name!r}: counterbalanced must be a bool, got {self.counterbalanced!r}")

    def clip_checked(self, what: str, q: float) -> float:
        """``q`` as a float inside the range (rounding at the ends forgiven), else a ValueError."""
        q = float(q)
        lo, hi = self.range
        if not math.isfinite(q) or q < lo - _TOL or q > hi + _TOL:
            unit = "rad" if self.kind == "hinge" else "m"
            raise ValueError(f"joint {self.name!r}: {what} {q!r} is outside its range [{lo}, {hi}] {unit}")
        return min(max(q, lo), hi)

    def transform(self, q: float) -> np.ndarray:
        """(4, 4) rigid motion of the link from ``value`` to ``q`` (object frame)."""
        d = self.clip_checked("q", q) - self.value
        if self.kind == "slide":
            return translation(d * self.axis)
        return translation(self.anchor) @ rotation(self.axis, d) @ translation(-self.anchor)

    def translated(self, offset: np.ndarray) -> Joint:
        """The same joint on an object shifted by ``offset`` (3,)."""
        return replace(self, anchor=self.anchor + np.asarray(offset, dtype=np.float64))


def check_joints(joints: tuple[Joint, ...], part_names: tuple[str, ...]) -> tuple[Joint, ...]:
    """``joints`` as a tuple, after checking them against an object's parts.

    Raises:
        ValueError: a repeated joint name, a part the object does not have, or a
            part on two joints.
    """
    joints = tuple(joints)
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        raise ValueError(f"joint names must be unique, got {names}")
    owner: dict[str, str] = {}
    for j in joints:
        if not isinstance(j, Joint):
            raise TypeError(f"joints must be Joint instances, got {type(j).__name__}")
        for p in j.parts:
            if p not in part_names:
                raise ValueError(f"joint {j.name!r} moves part {p!r}, which the object lacks; parts: {list(part_names)}")
            if p in owner:
                raise ValueError(f"part {p!r} is on two joints: {owner[p]!r} and {j.name!r}")
            owner[p] = j.name
    if joints and len(owner) == len(part_names):
        raise ValueError("every part moves: an articulated object needs a base (a part on no joint)")
    return joints


def pose_joint(obj: LabeledObject, name: str, q: float) -> LabeledObject:
    """``obj`` with joint ``name`` at ``q``: its link's meshes and pieces moved, labels as they were.

    Raises:
        ValueError: the object has no joints (a static object), or no joint
            called ``name`` (lists those it has), or ``q`` outside the range.
    """
    if not obj.joints:
        raise ValueError(
            f"{obj.category} (seed {obj.seed}) has no joints: it is a static object, nothing on it opens"
        )
    by_name = {j.name: j for j in obj.joints}
    if name not in by_name:
        raise ValueError(f"{obj.category} has no joint {name!r}; its joints: {sorted(by_name)}")
    joint = by_name[name]
    m = joint.transform(q)
    moved = set(joint.parts)
    parts = tuple(
        replace(p, mesh=p.mesh.copy().apply_transform(m), pieces=tuple(c.copy().apply_transform(m) for c in p.pieces))
        if p.name in moved
        else p
        for p in obj.parts
    )
    joints = tuple(replace(j, value=joint.clip_checked("q", q)) if j is joint else j for j in obj.joints)
    return replace(obj, parts=parts, joints=joints)
