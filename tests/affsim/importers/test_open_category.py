"""Issue 15 items 2-3: any category name, and the physics an import may set."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import trimesh

from affsim import instructions
from affsim.importers import load_labeled_mesh
from affsim.importers.example_mesh import kettle_mesh, write_kettle
from affsim.objects.labeled import LabeledObject, Part
from affsim.objects.mass import PartPhysics, shell_moments, to_inertia
from affsim.sim.scene_model import OBJECT, compile_model

KETTLE_MASS = 0.8  # kg, as given to the import


@pytest.fixture
def kettle_files(tmp_path):
    return write_kettle(tmp_path / "src")


def _kettle(kettle_files, **kwargs) -> LabeledObject:
    mesh, labels = kettle_files
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a new category's import warns of nothing
        return load_labeled_mesh(mesh, labels, category="Kettle", units="m", **kwargs)


def test_a_new_category_keeps_its_name_and_the_labels_affordances(kettle_files) -> None:
    obj = _kettle(kettle_files, mass=KETTLE_MASS)
    assert obj.category == "Kettle"
    assert obj.part_names == ("body", "spout", "handle")
    assert obj.part("handle").affordances == {"grasp"}
    assert set(obj.affordances) == {"grasp", "contain", "wrap_grasp", "pour"}
    qs = instructions.instructions("Kettle", "grasp", "train", "both")
    assert qs and all("kettle" in q for q in qs)
    assert any("grab" in q for q in qs)  # the synonyms of the split
    open_qs = instructions.instructions("Kettle", "grasp", "open", "both")
    assert not set(open_qs) & set(qs)
    with pytest.raises(ValueError, match="template questions only"):
        instructions.instructions("Kettle", "grasp", "train", "reasoning")
    assert instructions.category_word("CoffeeMaker") == "coffee maker"


def test_kettle_labels_are_carried_by_area(kettle_files) -> None:
    # Bar: each region's sampled share within 2 points of its share of the mesh's area.
    mesh, doc = kettle_mesh()
    areas = mesh.area_faces
    obj = _kettle(kettle_files, mass=KETTLE_MASS)
    sample = obj.sample_points(20_000, np.random.default_rng(0))
    for aff in ("grasp", "contain", "pour"):
        faces = [f for p in doc["parts"] if aff in p["affordances"] for f in p["faces"]]
        area_share = areas[faces].sum() / areas.sum()
        sampled = sample.mask(aff).mean()
        assert abs(sampled - area_share) < 0.02, (aff, sampled, area_share)


def test_mass_as_given_and_in_the_compiled_model(kettle_files) -> None:
    obj = _kettle(kettle_files, mass=KETTLE_MASS)
    assert obj.mass_properties.mass == pytest.approx(KETTLE_MASS, rel=1e-12)
    assert obj.params["mass_kg"] == pytest.approx(KETTLE_MASS)
    model = compile_model(obj)
    assert model.body(OBJECT).mass[0] == pytest.approx(KETTLE_MASS, rel=1e-9)


def test_equal_geometry_different_mass_compiles_to_different_masses(kettle_files) -> None:
    light, heavy = _kettle(kettle_files, mass=0.5), _kettle(kettle_files, mass=2.0)
    m_light = compile_model(light).body(OBJECT).mass[0]
    m_heavy = compile_model(heavy).body(OBJECT).mass[0]
    assert m_light == pytest.approx(0.5) and m_heavy == pytest.approx(2.0)


def test_a_new_category_defaults_to_a_thin_shell_not_a_solid_block(kettle_files) -> None:
    shell = _kettle(kettle_files)
    assert {p.material for p in shell.parts} == {"steel"}  # "kettle" -> steel
    assert {p.physics.wall_thickness for p in shell.parts} == {0.001}
    mesh, labels = kettle_files
    solid = load_labeled_mesh(mesh, labels, category="Kettle", units="m", hollow=False)
    # The closed 15 cm body as 1 mm steel sheet: about a kilogram; solid steel, ~22 kg.
    assert 0.5 < shell.mass_properties.mass < 2.0
    assert solid.mass_properties.mass > 10 * shell.mass_properties.mass
    # The 23 categories import as before: solid, their own material.
    mug = load_labeled_mesh(mesh, labels, category="Mug", units="m")
    assert {p.material for p in mug.parts} == {"ceramic"}
    assert all(p.physics.is_default for p in mug.parts)


def test_sidecar_physics_per_part_and_precedence(kettle_files, tmp_path) -> None:
    mesh, labels = kettle_files
    doc = json.loads(labels.read_text())
    doc["mass"] = 1.0
    doc["friction"] = 0.5
    doc["material"] = "plastic"
    by_name = {p["name"]: p for p in doc["parts"]}
    by_name["handle"].update(mass=0.1, material="wood", friction=1.3)
    by_name["spout"].update(hollow=False, density=500.0)
    side = tmp_path / "physics.labels.json"
    side.write_text(json.dumps(doc))
    obj = load_labeled_mesh(mesh, side, category="Kettle", units="m")
    assert obj.mass_properties.mass == pytest.approx(1.0)
    handle, spout, body = obj.part("handle"), obj.part("spout"), obj.part("body")
    assert handle.physics.mass == pytest.approx(0.1) and handle.material == "wood"
    assert spout.physics.wall_thickness is None and spout.physics.density == 500.0
    assert body.material == "plastic" and body.physics.wall_thickness == 0.002
    assert body.physics.mass + spout.physics.mass == pytest.approx(0.9)
    # arguments beat the sidecar's top level, a part's own entry beats the arguments
    over = load_labeled_mesh(
        mesh, side, category="Kettle", units="m", mass=2.0, friction=0.9, part_masses={"spout": 0.2}
    )
    assert over.mass_properties.mass == pytest.approx(2.0)
    assert over.part("spout").physics.mass == pytest.approx(0.2)
    assert over.part("body").physics.friction == 0.9
    assert over.part("handle").physics.friction == 1.3
    model = compile_model(over)
    assert model.geom(f"{OBJECT}/handle/0").friction[0] == pytest.approx(1.3)
    assert model.geom(f"{OBJECT}/body/0").friction[0] == pytest.approx(0.9)
    default_friction = compile_model(_kettle(kettle_files)).geom(f"{OBJECT}/body/0").friction
    assert default_friction[0] == pytest.approx(0.8)


def test_labels_a_known_category_lacks_warn(kettle_files, tmp_path) -> None:
    mesh, labels = kettle_files
    doc = json.loads(labels.read_text())
    doc["parts"][2]["affordances"] = ["grasp", "lift"]  # the handle
    side = tmp_path / "lift.labels.json"
    side.write_text(json.dumps(doc))
    with pytest.warns(UserWarning, match=r"Mug affordances \['lift'\].*new category name"):
        obj = load_labeled_mesh(mesh, side, category="Mug", units="m")
    assert "lift" in obj.part("handle").affordances  # kept, as the warning says


def test_shell_inertia_of_a_thin_cube_matches_the_closed_form() -> None:
    a, wall, rho = 0.2, 1e-4, 1000.0
    cube = trimesh.creation.box(extents=[a, a, a])
    mass, com, inertia = to_inertia(shell_moments(cube, rho, wall))
    assert mass == pytest.approx(6 * a * a * wall * rho)
    assert np.allclose(com, 0.0, atol=1e-12)
    # a thin hollow cube: I = 5/18 m a^2 about every axis through its centre
    assert np.allclose(inertia, np.eye(3) * 5 / 18 * mass * a * a, rtol=1e-9)


def test_part_physics_refuses_bad_values_naming_the_fix() -> None:
    with pytest.raises(ValueError, match=r"mass must be in \(0, 1000\] kg, got -1.*kilograms"):
        PartPhysics(mass=-1)
    with pytest.raises(ValueError, match="friction must be a finite number"):
        PartPhysics(friction=float("nan"))
    with pytest.raises(TypeError, match="physics must be a PartPhysics"):
        box = trimesh.creation.box()
        Part("p", box, frozenset(), (box,), "wood", {"mass": 1.0})
