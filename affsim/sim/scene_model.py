"""The compiled MuJoCo model of a scene: built from an MjSpec, cached by digest.

The one job of this module: turn a LabeledObject and a :class:`SceneConfig`
into the scene's ``mujoco.MjModel`` (a table, the object as a free body, a
gripper, a probe, the sensor cameras) and cache it.  :class:`affsim.sim.scene.Scene`
runs the simulation on that model, and :mod:`affsim.sim.scene` re-exports
everything public here.

The object is one body whose collision geoms are its convex pieces, each
named ``object/{part}/{k}`` so that a contact maps to a part and its
affordances; its visual meshes are separate geoms (``object/visual/{part}``,
no collisions) used for rendering and segmentation.  Mass, centre of mass and
inertia are set explicitly from the object's materials.  The table top is the
plane z = 0 of the world, which is also the object frame's resting plane.

With ``SceneConfig(articulated=True)`` an object's joints
(:mod:`affsim.objects.joints`) become child bodies of the object's body, one
per link (``object/link/{joint}``), each on its hinge or slide
(``object/joint/{joint}``) starting at the value its meshes were built at;
the part names of their geoms are as above, so contacts and labels work alike.

Compiled models are cached by a digest of everything they are built from (the
object's meshes, pieces, mass properties and name, and the SceneConfig), so a
new episode with the same object only resets the state.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import mujoco
import numpy as np
import trimesh

from affsim import vocab
from affsim.objects.labeled import LabeledObject
from affsim.sim import gripper as grip
from affsim.sim.digest import digest
from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.physics import PhysicsConfig

__all__ = [
    "HAND_JOINT",
    "MAX_CAMERAS",
    "MAX_IMAGE_HEIGHT",
    "MAX_IMAGE_WIDTH",
    "MODEL_CACHE_SIZE",
    "OBJECT",
    "OBJECT_ANCHOR",
    "OBJECT_JOINT",
    "TABLE",
    "LinkInput",
    "MeshInput",
    "ObjectInputs",
    "SceneConfig",
    "build_spec",
    "compile_model",
    "model_key",
    "object_inputs",
]

OBJECT = "object"
OBJECT_JOINT = f"{OBJECT}/free"
OBJECT_ANCHOR = f"{OBJECT}/anchor"  # the mocap body of a fixed base
HAND_JOINT = "gripper/free"  # the hand's free joint (the weld to its mocap body drags it)
TABLE = "table"
MAX_CAMERAS = 8  # sensor cameras baked into every model; poses are set at run time
MAX_IMAGE_WIDTH = 1280  # pixels: the offscreen framebuffer; no image may be larger
MAX_IMAGE_HEIGHT = 960


@dataclass(frozen=True)
class SceneConfig:
    """What goes into a scene besides the object."""

    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    gripper: GripperSpec = field(default_factory=GripperSpec)
    dynamics: grip.GripperDynamics = field(default_factory=grip.GripperDynamics)
    table_size: float = 3.0  # m, side of the square table/floor slab
    settle_time: float = 0.3  # s simulated after placing the object
    # Categories set down upside down (turned half a turn about the object's x
    # axis): a hat rests on its crown, as hats are stored so the brim keeps its
    # shape.  A brim lying flat on the table has no underside a parallel-jaw
    # hand can reach, so crown up no grasp of the brim exists.  () sets every
    # object down as built.
    upside_down: tuple[str, ...] = ("Hat",)
    # Build an object's joints (``obj.joints``) into the model: each link a child
    # body of the object's base on its hinge or slide, starting at the value its
    # meshes were built at.  False (the default): every object is one rigid body.
    articulated: bool = False
    # With ``articulated``, the categories whose base stands fixed where it is
    # placed (a mocap body holds it: appliances and doors do not slide when
    # their doors are pulled); the others' bases stay free bodies.
    fixed_base: tuple[str, ...] = ("Dishwasher", "Door", "Microwave", "Refrigerator", "StorageFurniture")

    def __post_init__(self) -> None:
        if isinstance(self.upside_down, str):
            raise TypeError(
                f"upside_down takes a tuple of category names, got the string {self.upside_down!r}; "
                f"write ({self.upside_down!r},)"
            )
        if isinstance(self.fixed_base, str):
            raise TypeError(
                f"fixed_base takes a tuple of category names, got the string {self.fixed_base!r}; "
                f"write ({self.fixed_base!r},)"
            )
        for category in (*self.upside_down, *self.fixed_base):
            vocab.canonical_category(category)


@dataclass(frozen=True, eq=False)
class MeshInput:
    """One mesh as it goes into the spec.

    Attributes:
        name: mesh and geom name.
        vertices: (v, 3) float64, object frame, metres.
        faces: (f, 3) int64 vertex indices.
        friction: sliding friction of a collision piece whose part sets its
            own (:class:`affsim.objects.mass.PartPhysics`); None: the scene's.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    friction: float | None = None


@dataclass(frozen=True, eq=False)
class ObjectInputs:
    """Everything of an object that reaches its compiled model, and nothing else.

    The builder reads the object only through this snapshot, and the model
    cache keys on its digest, so a value cannot reach the model without
    reaching the key (a field added here is in the key automatically).

    Attributes:
        model_name: the MjSpec's model name.
        mass: kg.
        com: (3,) centre of mass in the object frame, metres.
        inertia: (3, 3) inertia about the centre of mass, kg m^2.
        pieces: convex collision meshes, named ``object/{part}/{k}``.
        visuals: visual meshes, named ``object/visual/{part}``.
    """

    model_name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    pieces: tuple[MeshInput, ...]
    visuals: tuple[MeshInput, ...]
    links: tuple[LinkInput, ...] = ()
    # held where it is placed by the mocap body object/anchor, instead of a free joint
    fixed: bool = False


@dataclass(frozen=True, eq=False)
class LinkInput:
    """One moving link of an articulated object, as it goes into the spec.

    Attributes:
        name: the joint's name; the body is ``object/link/{name}``, its joint
            ``object/joint/{name}``.
        kind, axis, anchor, range, damping, friction: the joint's
            (:class:`affsim.objects.joints.Joint`), object frame.
        ref: the joint value the link's meshes are at (MuJoCo's ``ref``, and
            the value a reset starts from).
        counterbalanced: the link is gravity-compensated (its springs carry it).
        mass, com, inertia, pieces, visuals: as :class:`ObjectInputs`, the link's alone.
    """

    name: str
    kind: str
    axis: np.ndarray
    anchor: np.ndarray
    range: tuple[float, float]
    ref: float
    damping: float
    friction: float
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    pieces: tuple[MeshInput, ...]
    visuals: tuple[MeshInput, ...]
    counterbalanced: bool = False


def _mesh_input(name: str, mesh: trimesh.Trimesh, friction: float | None = None) -> MeshInput:
    vertices = np.array(mesh.vertices, dtype=np.float64)
    faces = np.array(mesh.faces, dtype=np.int64)
    # Read-only copies: the key and the build see the same values even if the
    # caller edits the object's meshes in place afterwards.
    vertices.flags.writeable = faces.flags.writeable = False
    return MeshInput(name, vertices, faces, friction)


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.flags.writeable = False
    return a


def _body_inputs(obj: LabeledObject, parts) -> tuple[float, np.ndarray, np.ndarray, tuple, tuple]:
    """(mass, com, inertia, pieces, visuals) of ``parts`` of ``obj`` as one body."""
    mp = obj.mass_properties if len(parts) == len(obj.parts) else LabeledObject(
        obj.category, obj.seed, tuple(parts)
    ).mass_properties
    pieces = tuple(
        _mesh_input(f"{OBJECT}/{part.name}/{k}", piece, part.physics.friction)
        for part in parts
        for k, piece in enumerate(part.pieces)
    )
    visuals = tuple(_mesh_input(f"{OBJECT}/visual/{part.name}", part.mesh) for part in parts)
    return float(mp.mass), _frozen(mp.com), _frozen(mp.inertia), pieces, visuals


def object_inputs(obj: LabeledObject, articulated: bool = False, fixed: bool = False) -> ObjectInputs:
    """The snapshot of ``obj`` that :func:`build_spec` turns into the scene's object.

    With ``articulated`` and joints on ``obj``, the parts on a joint go to its
    link and the rest stay on the base (held fixed where placed with
    ``fixed``); otherwise the object is one free body.
    """
    moving = {p: j for j in obj.joints for p in j.parts} if articulated else {}
    base = [p for p in obj.parts if p.name not in moving]
    mass, com, inertia, pieces, visuals = _body_inputs(obj, base)
    links = []
    for j in obj.joints if articulated else ():
        m, c, i, lp, lv = _body_inputs(obj, [p for p in obj.parts if moving.get(p.name) is j])
        axis, anchor = _frozen(j.axis), _frozen(j.anchor)
        links.append(
            LinkInput(
                j.name, j.kind, axis, anchor, j.range, j.value, j.damping, j.friction, m, c, i, lp, lv, j.counterbalanced
            )
        )
    return ObjectInputs(
        model_name=f"affsim_{obj.category}_{obj.seed}",
        mass=mass,
        com=com,
        inertia=inertia,
        pieces=pieces,
        visuals=visuals,
        links=tuple(links),
        fixed=bool(fixed and links),
    )


def scene_object_inputs(obj: LabeledObject, cfg: SceneConfig) -> ObjectInputs:
    """:func:`object_inputs` as ``cfg`` asks for it (articulated, a fixed base)."""
    return object_inputs(obj, cfg.articulated, obj.category in cfg.fixed_base)


def model_key(inputs: ObjectInputs, cfg: SceneConfig) -> str:
    """Stable digest of everything a compiled scene model is built from."""
    return digest((inputs, cfg))


def _add_object(spec: mujoco.MjSpec, obj: ObjectInputs, cfg: SceneConfig) -> None:
    if obj.fixed:  # a mocap body holds the base where it is placed
        body = spec.worldbody.add_body(name=OBJECT_ANCHOR, mocap=True).add_body(name=OBJECT)
    else:
        body = spec.worldbody.add_body(name=OBJECT, pos=[0, 0, 0])
        body.add_freejoint(name=f"{OBJECT}/free")
    _add_body_contents(spec, body, obj, cfg)
    for link in obj.links:
        child = body.add_body(
            name=f"{OBJECT}/link/{link.name}", pos=[0, 0, 0], gravcomp=1.0 if link.counterbalanced else 0.0
        )
        # MjSpec reads joint ranges and refs in the compiler's angle unit (degrees by default)
        unit = 180.0 / np.pi if link.kind == "hinge" and spec.compiler.degree else 1.0
        child.add_joint(
            name=f"{OBJECT}/joint/{link.name}",
            type=mujoco.mjtJoint.mjJNT_HINGE if link.kind == "hinge" else mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[float(x) for x in link.axis],
            pos=[float(x) for x in link.anchor],
            range=[unit * link.range[0], unit * link.range[1]],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            ref=unit * link.ref,
            damping=link.damping,
            frictionloss=link.friction,
            armature=0.01,
        )
        _add_body_contents(spec, child, link, cfg)
        # The link touches its base along the hinge and where it closes: those
        # contacts are built in, not collisions.
        spec.add_exclude(bodyname1=OBJECT, bodyname2=child.name)


def _add_body_contents(spec: mujoco.MjSpec, body, obj: ObjectInputs | LinkInput, cfg: SceneConfig) -> None:
    """Inertial, collision pieces and visual meshes of one body of the object."""
    body.explicitinertial = True
    body.mass = obj.mass
    body.ipos = [float(x) for x in obj.com]
    inertia = obj.inertia
    body.fullinertia = [
        inertia[0, 0],
        inertia[1, 1],
        inertia[2, 2],
        inertia[0, 1],
        inertia[0, 2],
        inertia[1, 2],
    ]
    phys = cfg.physics
    for piece in obj.pieces:
        spec.add_mesh(
            name=piece.name,
            uservert=piece.vertices.reshape(-1).tolist(),
            userface=piece.faces.reshape(-1).tolist(),
        )
        body.add_geom(
            name=piece.name,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=piece.name,
            group=3,
            friction=list(phys.object_friction)
            if piece.friction is None
            else [piece.friction, *phys.object_friction[1:]],
            condim=phys.condim,
            solref=list(phys.contact_solref),
            solimp=list(phys.contact_solimp),
            rgba=[0.5, 0.5, 0.8, 0.5],
        )
    for vis in obj.visuals:
        spec.add_mesh(
            name=vis.name,
            uservert=vis.vertices.reshape(-1).tolist(),
            userface=vis.faces.reshape(-1).tolist(),
            inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL,
        )
        body.add_geom(
            name=vis.name,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=vis.name,
            contype=0,
            conaffinity=0,
            group=1,
            rgba=[0.75, 0.72, 0.65, 1],
        )


def build_spec(obj: LabeledObject, cfg: SceneConfig = SceneConfig()) -> mujoco.MjSpec:
    """The MjSpec of a scene around ``obj`` (uncompiled, for inspection or editing)."""
    return _build_spec(scene_object_inputs(obj, cfg), cfg)


def _build_spec(obj: ObjectInputs, cfg: SceneConfig) -> mujoco.MjSpec:
    # Reads nothing but ``obj`` and ``cfg`` (and module constants): both are
    # in the model cache's key.
    spec = mujoco.MjSpec()
    spec.modelname = obj.model_name
    # "auto": bodies with an explicit inertial (the object: mass from its
    # materials) keep it; the gripper's come from its geoms' masses.
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO
    cfg.physics.apply(spec)
    spec.visual.global_.offwidth = MAX_IMAGE_WIDTH
    spec.visual.global_.offheight = MAX_IMAGE_HEIGHT
    spec.visual.quality.shadowsize = 0
    half = cfg.table_size / 2
    spec.worldbody.add_geom(
        name=TABLE,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half, half, 0.02],
        pos=[0, 0, -0.02],
        friction=list(cfg.physics.table_friction),
        rgba=[0.55, 0.45, 0.35, 1],
    )
    spec.worldbody.add_light(
        name="key", pos=[0.5, -0.5, 2.0], dir=[-0.25, 0.25, -1], castshadow=False
    )
    for i in range(MAX_CAMERAS):
        spec.worldbody.add_camera(name=f"sensor/{i}", pos=[0, -1, 0.5], fovy=45.0)
    _add_object(spec, obj, cfg)
    grip.add_gripper(spec, cfg.gripper, cfg.dynamics, cfg.physics)
    grip.add_probe(spec, cfg.gripper)
    return spec


_MODEL_CACHE: OrderedDict[str, mujoco.MjModel] = OrderedDict()
MODEL_CACHE_SIZE = 32


def compile_model(obj: LabeledObject, cfg: SceneConfig = SceneConfig()) -> mujoco.MjModel:
    """The compiled model for ``obj``, cached by everything it is built from.

    The key is :func:`model_key`: the object's geometry, convex pieces, mass,
    centre of mass, inertia (so its materials) and model name, and every field
    of ``cfg``.  Two LabeledObjects equal in all of these share one model;
    scenes never write to it except camera poses.
    """
    inputs = scene_object_inputs(obj, cfg)
    key = model_key(inputs, cfg)
    model = _MODEL_CACHE.get(key)
    if model is None:
        model = _MODEL_CACHE[key] = _build_spec(inputs, cfg).compile()
        if len(_MODEL_CACHE) > MODEL_CACHE_SIZE:
            _MODEL_CACHE.popitem(last=False)
    else:
        _MODEL_CACHE.move_to_end(key)
    return model
