"""The joint state of an articulated scene: read, set and check an object's link joints by name.

A scene built with ``SceneConfig(articulated=True)`` has one MuJoCo joint per
:class:`~affsim.objects.joints.Joint` of its object, named
``object/joint/{name}`` (:mod:`affsim.sim.scene_model`).  These functions are
the one place that maps the object's joint names to the simulator's, so that
envs, primitives and benchmarks never build those names themselves; each
raises a ``ValueError`` that names the problem (a static object, a joint the
object lacks, a value outside the range).
"""

from __future__ import annotations

import mujoco

from affsim.objects.joints import Joint
from affsim.sim.scene import Scene
from affsim.sim.scene_model import OBJECT

__all__ = ["joint_values", "object_joint", "range_excess", "set_joint_values", "sim_joint_name"]


def sim_joint_name(name: str) -> str:
    """The MuJoCo name of the object's joint ``name``."""
    return f"{OBJECT}/joint/{name}"


def object_joint(scene: Scene, name: str) -> Joint:
    """The object's :class:`Joint` called ``name``, checked to be simulated in ``scene``.

    Raises:
        ValueError: the object has no joints, has none called ``name`` (the
            message lists those it has), or the scene was built rigid
            (``SceneConfig(articulated=False)``), so nothing can move.
    """
    obj = scene.obj
    if not obj.joints:
        raise ValueError(
            f"{obj.category} (seed {obj.seed}) has no joints: it is a static object, nothing on it "
            "opens, pulls or pushes; ask a category with moving parts"
        )
    by_name = {j.name: j for j in obj.joints}
    if name not in by_name:
        raise ValueError(f"{obj.category} (seed {obj.seed}) has no joint {name!r}; its joints: {sorted(by_name)}")
    if mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_JOINT, sim_joint_name(name)) < 0:
        raise ValueError(
            f"the scene of {obj.category} was built rigid: build it with SceneConfig(articulated=True) "
            "to simulate its joints"
        )
    return by_name[name]


def joint_values(scene: Scene) -> dict[str, float]:
    """{joint name: its value now} (rad or m) for every simulated joint of the object."""
    d = scene.data
    return {
        j.name: float(d.joint(sim_joint_name(j.name)).qpos[0])
        for j in scene.obj.joints
        if mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_JOINT, sim_joint_name(j.name)) >= 0
    }


def set_joint_values(scene: Scene, values: dict[str, float]) -> None:
    """Put the named joints at ``values`` (each inside its range), at rest, and recompute positions."""
    d = scene.data
    for name, q in values.items():
        joint = object_joint(scene, name)
        view = d.joint(sim_joint_name(name))
        view.qpos[0] = joint.clip_checked("value", q)
        view.qvel[0] = 0.0
    mujoco.mj_forward(scene.model, d)


def range_excess(scene: Scene) -> dict[str, float]:
    """{joint name: how far its value is outside its range now} (0 inside; rad or m).

    MuJoCo's joint limits are soft, so a link pressed against its stop sits a
    little past it; a blow-up throws it far past.
    """
    out = {}
    for name, q in joint_values(scene).items():
        lo, hi = next(j.range for j in scene.obj.joints if j.name == name)
        out[name] = float(max(lo - q, q - hi, 0.0))
    return out
