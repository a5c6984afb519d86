"""The object library on disk (issue 15 item 4): exact round trips, atomic writes, versions."""

from __future__ import annotations

import json

import numpy as np
import pytest

from affsim import library
from affsim.importers import load_labeled_mesh
from affsim.importers.example_mesh import write_kettle
from affsim.library import (
    library_entries,
    read_library,
    read_object,
    write_object,
)
from affsim.objects import make_object
from affsim.sim.scene_model import OBJECT, SceneConfig, compile_model, model_key, object_inputs


@pytest.fixture
def kettle(tmp_path, shared_cache):
    mesh, labels = write_kettle(tmp_path / "src")
    return load_labeled_mesh(mesh, labels, category="Kettle", units="m", mass=0.8, friction=1.1)


def _files(folder) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_an_object_reads_back_exactly_and_compiles_to_the_same_model(tmp_path, kettle) -> None:
    lib = tmp_path / "lib"
    path = write_object(lib, kettle, "kettle")
    assert _files(lib) == [
        "kettle",
        "kettle/arrays.npz",
        "kettle/object.json",
        "library.json",
    ]
    back = read_object(path)
    assert back.category == "Kettle" and back.part_names == kettle.part_names
    for a, b in zip(kettle.parts, back.parts, strict=True):
        assert np.array_equal(a.mesh.vertices, b.mesh.vertices)
        assert np.array_equal(a.mesh.faces, b.mesh.faces)
        assert len(a.pieces) == len(b.pieces)
        for pa, pb in zip(a.pieces, b.pieces, strict=True):
            assert np.array_equal(pa.vertices, pb.vertices)
            assert np.array_equal(pa.faces, pb.faces)
        assert a.physics == b.physics and a.material == b.material
        assert a.affordances == b.affordances
    assert back.params["object_id"] == "kettle"
    assert model_key(object_inputs(back), SceneConfig()) == model_key(
        object_inputs(kettle), SceneConfig()
    )
    assert compile_model(back).body(OBJECT).mass[0] == pytest.approx(0.8)
    (entry,) = library_entries(lib)
    assert (entry.object_id, entry.category) == ("kettle", "Kettle")
    assert entry.mass_kg == pytest.approx(0.8)


def test_procedural_objects_round_trip_too(tmp_path) -> None:
    mug = make_object("Mug", 3)
    back = read_object(write_object(tmp_path / "lib", mug, "mug-3"))
    assert back.mass_properties.mass == mug.mass_properties.mass
    assert read_library(tmp_path / "lib")[0].seed == 3


def test_an_id_taken_needs_replace_and_replace_swaps_whole(tmp_path, kettle) -> None:
    lib = tmp_path / "lib"
    write_object(lib, kettle, "kettle")
    with pytest.raises(FileExistsError, match=r"already holds an object 'kettle'.*--replace"):
        write_object(lib, kettle, "kettle")
    mug = make_object("Mug", 0)
    write_object(lib, mug, "kettle", replace=True)
    assert read_object(lib / "kettle").category == "Mug"
    assert not [p for p in lib.iterdir() if p.name.startswith(".")]


def test_a_failed_write_leaves_nothing_half_written(tmp_path, kettle, monkeypatch) -> None:
    lib = tmp_path / "lib"
    write_object(lib, make_object("Mug", 0), "mug")
    before = _files(lib)

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(library, "write_json", broken)
    with pytest.raises(OSError, match="disk full"):
        write_object(lib, kettle, "kettle")
    with pytest.raises(OSError, match="disk full"):
        write_object(lib, kettle, "mug", replace=True)  # the old one stays
    assert _files(lib) == before
    assert read_object(lib / "mug").category == "Mug"


def test_another_version_and_damage_are_clear_errors(tmp_path, kettle) -> None:
    lib = tmp_path / "lib"
    write_object(lib, kettle, "kettle")
    npz = lib / "kettle" / "arrays.npz"
    npz.write_bytes(npz.read_bytes()[:-10])
    with pytest.raises(ValueError, match=r"damaged.*re-import the object with --replace"):
        read_library(lib)
    (lib / "library.json").write_text(json.dumps({"format": library.FORMAT, "version": 7}))
    with pytest.raises(
        ValueError, match=r"format version 7; this affsim reads version 1.*re-import"
    ):
        read_library(lib)
    with pytest.raises(ValueError, match="format version 7"):
        write_object(lib, kettle, "other")
    assert not (lib / "other").exists()


def test_folders_that_are_not_libraries(tmp_path, kettle) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist; make one with affsim import"):
        read_library(tmp_path / "missing")
    stray = tmp_path / "stray"
    stray.mkdir()
    (stray / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="not an affsim object library"):
        write_object(stray, kettle, "kettle")
    assert _files(stray) == ["notes.txt"]
    with pytest.raises(ValueError, match="object id must be"):
        write_object(tmp_path / "lib", kettle, "../escape")
    empty = tmp_path / "empty"
    library.open_library(empty)
    with pytest.raises(ValueError, match="is empty; add an object"):
        read_library(empty)
