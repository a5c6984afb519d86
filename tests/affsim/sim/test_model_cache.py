"""The compiled-model cache keys on everything that reaches the MjModel."""

from __future__ import annotations

import enum
from dataclasses import dataclass, fields, replace
from functools import cached_property
from typing import Any

import numpy as np
import pytest
import trimesh

from affsim.objects import LabeledObject, MassProperties, Part, make_object
from affsim.sim.digest import digest
from affsim.sim.physics import PhysicsConfig
from affsim.sim.scene import (
    OBJECT,
    SceneConfig,
    build_spec,
    compile_model,
    model_key,
    object_inputs,
)
from tests.affsim.sim.helpers import two_part_box


def _with_material(obj: LabeledObject, material: str) -> LabeledObject:
    """``obj`` with the same geometry and every part made of ``material``."""
    parts = tuple(replace(p, material=material) for p in obj.parts)
    return LabeledObject(obj.category, obj.seed, parts, dict(obj.params))


@dataclass(frozen=True, eq=False)
class _Weighted(LabeledObject):
    """A LabeledObject whose mass and inertia are scaled: an explicit mass, geometry unchanged."""

    scale: float = 1.0

    @cached_property
    def mass_properties(self) -> MassProperties:
        mp = LabeledObject.mass_properties.func(self)
        return MassProperties(mp.mass * self.scale, mp.com, mp.inertia * self.scale)


def _object_mass(obj: LabeledObject, cfg: SceneConfig = SceneConfig()) -> float:
    return float(compile_model(obj, cfg).body(OBJECT).mass[0])


def test_same_geometry_other_material_gets_its_own_mass() -> None:
    # The case of issue 15: the cache gave a ceramic mug the fabric one's mass.
    fabric = _with_material(make_object("Mug", 3), "fabric")
    ceramic = make_object("Mug", 3)
    m_fabric, m_ceramic = _object_mass(fabric), _object_mass(ceramic)
    assert np.isclose(m_fabric, fabric.mass_properties.mass)
    assert np.isclose(m_ceramic, ceramic.mass_properties.mass)
    assert m_ceramic > 5 * m_fabric
    assert compile_model(fabric) is not compile_model(ceramic)


def test_same_geometry_other_mass_gets_its_own_mass_and_inertia() -> None:
    light = _Weighted("Bottle", 0, two_part_box().parts)
    heavy = _Weighted("Bottle", 0, two_part_box().parts, scale=4.0)
    m_light, m_heavy = compile_model(light), compile_model(heavy)
    assert m_light is not m_heavy
    body = m_heavy.body(OBJECT)
    assert np.isclose(m_light.body(OBJECT).mass[0], light.mass_properties.mass)
    assert np.isclose(body.mass[0], heavy.mass_properties.mass)
    assert np.isclose(body.mass[0], 4.0 * m_light.body(OBJECT).mass[0])
    assert np.allclose(body.inertia, 4.0 * m_light.body(OBJECT).inertia)


def test_other_object_friction_gets_its_own_model() -> None:
    obj = two_part_box()
    slippery = SceneConfig(physics=PhysicsConfig(object_friction=(0.2, 0.02, 0.0001)))
    base, other = compile_model(obj), compile_model(obj, slippery)
    assert base is not other
    geom = "object/base/0"
    assert np.isclose(base.geom(geom).friction[0], 0.8)
    assert np.isclose(other.geom(geom).friction[0], 0.2)


def test_equal_objects_share_one_model() -> None:
    obj = make_object("Mug", 3)
    assert compile_model(obj) is compile_model(obj)
    assert compile_model(obj) is compile_model(make_object("Mug", 3))
    assert compile_model(_with_material(obj, "fabric")) is compile_model(
        _with_material(make_object("Mug", 3), "fabric")
    )


class _Recorder:
    """Stands in for an object (and its parts, meshes, mass properties), logging every read."""

    def __init__(self, target: Any, path: str, log: set[str]) -> None:
        self._target, self._path, self._log = target, path, log

    def __getattr__(self, name: str) -> Any:
        path = f"{self._path}.{name}"
        self._log.add(path)
        return _record(getattr(self._target, name), path, self._log)


def _record(value: Any, path: str, log: set[str]) -> Any:
    if isinstance(value, (LabeledObject, Part, MassProperties, trimesh.Trimesh)):
        return _Recorder(value, path, log)
    if isinstance(value, tuple):
        return tuple(_record(v, f"{path}[]", log) for v in value)
    return value


def _reads(fn: Any, obj: LabeledObject) -> set[str]:
    log: set[str] = set()
    fn(_Recorder(obj, "obj", log))
    return log


def test_the_builder_reads_nothing_of_the_object_that_the_key_does_not() -> None:
    obj = make_object("Mug", 3)
    built, keyed = _reads(build_spec, obj), _reads(object_inputs, obj)
    assert built <= keyed, f"build_spec reads {sorted(built - keyed)} outside the cache key"
    # the reads the key is meant to cover, so the recorder is known to see them
    assert {
        "obj.category",
        "obj.seed",
        "obj.mass_properties.mass",
        "obj.mass_properties.com",
        "obj.mass_properties.inertia",
        "obj.parts[].name",
        "obj.parts[].pieces[].vertices",
        "obj.parts[].pieces[].faces",
        "obj.parts[].mesh.vertices",
        "obj.parts[].mesh.faces",
    } <= keyed


def test_every_object_input_and_config_field_changes_the_key() -> None:
    inputs = object_inputs(two_part_box())
    cfg = SceneConfig()
    base = model_key(inputs, cfg)
    assert model_key(object_inputs(two_part_box()), SceneConfig()) == base
    piece = inputs.pieces[0]
    moved = replace(piece, vertices=piece.vertices + np.array([0.0, 0.0, 1e-9]))
    changed = {
        "model_name": replace(inputs, model_name="other"),
        "mass": replace(inputs, mass=inputs.mass * (1 + 1e-12)),
        "com": replace(inputs, com=inputs.com + 1e-9),
        "inertia": replace(inputs, inertia=inputs.inertia * 2),
        "pieces": replace(inputs, pieces=(moved, *inputs.pieces[1:])),
        "visuals": replace(inputs, visuals=inputs.visuals[::-1]),
        "links": replace(inputs, links=object_inputs(make_object("Microwave", 0), articulated=True).links),
        "fixed": replace(inputs, fixed=True),
    }
    assert set(changed) == {f.name for f in fields(inputs)}, "a new field needs a case here"
    for name, other in changed.items():
        assert model_key(other, cfg) != base, name
    configs = [
        replace(cfg, table_size=2.0),
        replace(cfg, physics=replace(cfg.physics, condim=6)),
        replace(cfg, gripper=replace(cfg.gripper, max_opening=0.07)),
        replace(cfg, dynamics=replace(cfg.dynamics, finger_force=30.0)),
        replace(cfg, articulated=True),
        replace(cfg, fixed_base=("Door",)),
    ]
    for other in configs:
        assert model_key(inputs, other) != base


class _Colour(enum.Enum):
    RED = 1
    BLUE = 2


def test_digest_tells_types_shapes_and_values_apart() -> None:
    a = np.arange(6, dtype=np.float64)
    values = [
        None,
        True,
        1,
        1.0,
        "1",
        b"1",
        _Colour.RED,
        _Colour.BLUE,
        (1, 2),
        ((1,), 2),
        {"a": 1},
        {"a": 2},
        a,
        a.reshape(2, 3),
        a.astype(np.float32),
        np.zeros((0, 3)),
        np.zeros((3, 0)),
        np.zeros(()),
        np.zeros(1),
        PhysicsConfig(),
        replace(PhysicsConfig(), condim=3),
    ]
    digests = [digest(v) for v in values]
    assert len(set(digests)) == len(values)
    assert digest({"a": 1, "b": 2}) == digest({"b": 2, "a": 1})
    assert digest([1, 2]) == digest((1, 2))  # the same sequence reaches the spec
    assert digest(a) == digest(a.copy()) and digest(PhysicsConfig()) == digest(PhysicsConfig())


def test_digest_refuses_what_it_cannot_hash() -> None:
    with pytest.raises(TypeError, match="cannot digest a object"):
        digest(object())
    with pytest.raises(TypeError, match="object array"):
        digest(np.array([object()]))
