"""A MuJoCo scene: a table, one LabeledObject as a free body, a gripper, a probe.

Built with ``mujoco.MjSpec``.  The object is one body whose collision geoms are
its convex pieces, each named ``object/{part}/{k}`` so that a contact maps to
a part and its affordances; its visual meshes are separate geoms
(``object/visual/{part}``, no collisions) used for rendering and segmentation.
Mass, centre of mass and inertia are set explicitly from the object's
materials.  The table top is the plane z = 0 of the world, which is also the
object frame's resting plane.

Compiled models are cached by a digest of everything they are built from (the
object's meshes, pieces, mass properties and name, and the SceneConfig), so a
new episode with the same object only resets the state.  A Scene pickles: the
MuJoCo model is rebuilt on unpickling and renderers are created lazily by the
sensors.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import mujoco
import numpy as np
import trimesh

from affsim.objects.labeled import LabeledObject
from affsim.sim import gripper as grip
from affsim.sim.digest import digest
from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.physics import PhysicsConfig

OBJECT = "object"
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


def _mesh_input(name: str, mesh: trimesh.Trimesh, friction: float | None = None) -> MeshInput:
    vertices = np.array(mesh.vertices, dtype=np.float64)
    faces = np.array(mesh.faces, dtype=np.int64)
    # Read-only copies: the key and the build see the same values even if the
    # caller edits the object's meshes in place afterwards.
    vertices.flags.writeable = faces.flags.writeable = False
    return MeshInput(name, vertices, faces, friction)


def object_inputs(obj: LabeledObject) -> ObjectInputs:
    """The snapshot of ``obj`` that :func:`build_spec` turns into the scene's object."""
    mp = obj.mass_properties
    com = np.array(mp.com, dtype=np.float64)
    inertia = np.array(mp.inertia, dtype=np.float64)
    com.flags.writeable = inertia.flags.writeable = False
    return ObjectInputs(
        model_name=f"affsim_{obj.category}_{obj.seed}",
        mass=float(mp.mass),
        com=com,
        inertia=inertia,
        pieces=tuple(
            _mesh_input(f"{OBJECT}/{part.name}/{k}", piece, part.physics.friction)
            for part in obj.parts
            for k, piece in enumerate(part.pieces)
        ),
        visuals=tuple(_mesh_input(f"{OBJECT}/visual/{part.name}", part.mesh) for part in obj.parts),
    )


def model_key(inputs: ObjectInputs, cfg: SceneConfig) -> str:
    """Stable digest of everything a compiled scene model is built from."""
    return digest((inputs, cfg))


def _add_object(spec: mujoco.MjSpec, obj: ObjectInputs, cfg: SceneConfig) -> None:
    body = spec.worldbody.add_body(name=OBJECT, pos=[0, 0, 0])
    body.add_freejoint(name=f"{OBJECT}/free")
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
    return _build_spec(object_inputs(obj), cfg)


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
    inputs = object_inputs(obj)
    key = model_key(inputs, cfg)
    model = _MODEL_CACHE.get(key)
    if model is None:
        model = _MODEL_CACHE[key] = _build_spec(inputs, cfg).compile()
        if len(_MODEL_CACHE) > MODEL_CACHE_SIZE:
            _MODEL_CACHE.popitem(last=False)
    else:
        _MODEL_CACHE.move_to_end(key)
    return model


class Scene:
    """A live simulation of one object on the table with the gripper and probe.

    Names are resolved to ids once, here; everything else reads state by them.

    Attributes:
        obj: the LabeledObject.
        cfg: the SceneConfig.
        model, data: MuJoCo model (shared, cached) and this scene's data.
        geom_part: (ngeom,) part id of each object geom (collision or visual), -1 elsewhere.
    """

    def __init__(self, obj: LabeledObject, cfg: SceneConfig = SceneConfig()) -> None:
        self.obj = obj
        self.cfg = cfg
        self._build()

    def _build(self) -> None:
        m = self.model = compile_model(self.obj, self.cfg)
        self.data = mujoco.MjData(m)
        self.object_body = m.body(OBJECT).id
        self.object_qpos = m.jnt_qposadr[m.joint(f"{OBJECT}/free").id]
        self.object_dof = m.jnt_dofadr[m.joint(f"{OBJECT}/free").id]
        self.hand_body = m.body(grip.HAND).id
        self.hand_qpos = m.jnt_qposadr[m.joint("gripper/free").id]
        self.hand_dof = m.jnt_dofadr[m.joint("gripper/free").id]
        self.hand_mocap = m.body_mocapid[m.body(grip.MOCAP).id]
        self.probe_mocap = m.body_mocapid[m.body(grip.PROBE).id]
        self.finger_qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in grip.FINGER_JOINTS])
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
        self.gripper_geoms = np.array(
            [g for g in range(m.ngeom) if m.geom(g).name.startswith("gripper/")], dtype=np.int64
        )
        mujoco.mj_resetData(m, self.data)
        self.park_tools()

    # ------------------------------------------------------------------ state

    def park_tools(self) -> None:
        """Move hand and probe far above the scene, fingers open."""
        d = self.data
        d.mocap_pos[self.hand_mocap] = grip.PARK_HAND
        d.mocap_quat[self.hand_mocap] = [1, 0, 0, 0]
        d.qpos[self.hand_qpos : self.hand_qpos + 3] = grip.PARK_HAND
        d.qpos[self.hand_qpos + 3 : self.hand_qpos + 7] = [1, 0, 0, 0]
        d.qvel[self.hand_dof : self.hand_dof + 6] = 0
        d.qpos[self.finger_qpos] = self.cfg.gripper.max_opening / 2
        d.ctrl[self.actuators] = self.cfg.gripper.max_opening / 2
        d.mocap_pos[self.probe_mocap] = grip.PARK_PROBE
        mujoco.mj_forward(self.model, d)

    def place_object(self, position: np.ndarray, yaw: float, *, settle: bool = True) -> None:
        """Put the object's frame at ``position`` turned by ``yaw`` about z, at rest.

        Resets all simulation state first (including the solver's warm start),
        so the same placement always gives the same episode, bit for bit.
        """
        d = self.data
        mujoco.mj_resetData(self.model, d)
        q = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        pos = np.asarray(position, dtype=float).copy()
        pos[2] = max(pos[2], 0.0) + 1e-4  # never start inside the table
        d.qpos[self.object_qpos : self.object_qpos + 3] = pos
        d.qpos[self.object_qpos + 3 : self.object_qpos + 7] = q
        d.qvel[self.object_dof : self.object_dof + 6] = 0
        self.park_tools()
        if settle:
            self.step(round(self.cfg.settle_time / self.model.opt.timestep))
            d.qvel[self.object_dof : self.object_dof + 6] = 0
            mujoco.mj_forward(self.model, d)

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=int(n))

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3)) of the object frame in the world."""
        return self.data.xpos[self.object_body].copy(), self.data.xmat[self.object_body].reshape(
            3, 3
        ).copy()

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """Object-frame points (n, 3) -> world frame."""
        p, r = self.object_pose()
        return np.asarray(points, dtype=np.float64) @ r.T + p

    def to_object(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 3) -> object frame."""
        p, r = self.object_pose()
        return (np.asarray(points, dtype=np.float64) - p) @ r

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
