"""``affsim import`` and ``affsim objects --library`` by their handlers (issue 15 items 3-5).

The bad inputs of issue 15's bar each get an error naming the problem and the
fix, and the library folder is left exactly as it was.  The same commands
through ``affsim.cli.main`` are in test_library_cli_wired.py.
"""

from __future__ import annotations

import argparse
import json
import shutil

import pytest

from affsim.importers.example_mesh import write_kettle
from affsim.library import LIBRARY_FILE, library_entries, read_library
from affsim.library_cli import (
    ImportConfig,
    add_import_parser,
    describe_object,
    format_library,
    run_import,
)


@pytest.fixture(autouse=True)
def _cache(shared_cache):
    """The session's cache folder: the kettle's CoACD pieces are computed once."""


@pytest.fixture
def kettle_files(tmp_path):
    return write_kettle(tmp_path / "src")


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="affsim")
    add_import_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def _snapshot(folder) -> dict[str, bytes]:
    if not folder.exists():
        return {}
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else b"/"
        for p in folder.rglob("*")
    }


def test_import_writes_the_object_and_prints_its_mass(tmp_path, kettle_files) -> None:
    mesh, labels = kettle_files
    lib = tmp_path / "lib"
    args = _parse(
        ["import", str(mesh), "--labels", str(labels), "--category", "Kettle", "--out", str(lib),
         "--mass", "0.8", "--part-mass", "handle=0.1", "--friction", "1.0", "--units", "m"]
    )  # fmt: skip
    printed = args.handler(args)
    assert printed.startswith(f"wrote {lib / 'kettle'}  mass 0.800 kg: ")
    assert "handle 0.1 kg (1 mm steel shell)" in printed
    (obj,) = read_library(lib)
    assert obj.part("handle").physics.mass == pytest.approx(0.1)
    assert obj.part("body").physics.friction == 1.0
    listing = format_library(lib)
    assert "kettle  Kettle" in listing and "0.800 kg" in listing
    assert "affordances: grasp, contain, wrap_grasp, pour" in listing
    assert "mass 0.800 kg" in describe_object(obj)


def test_a_folder_of_meshes_imports_each_with_its_sidecar(tmp_path, kettle_files) -> None:
    mesh, labels = kettle_files
    folder = tmp_path / "many"
    folder.mkdir()
    for name in ("a", "b"):
        shutil.copy(mesh, folder / f"{name}.obj")
        shutil.copy(labels, folder / f"{name}.labels.json")
    done = run_import(ImportConfig(mesh=folder, category="Kettle", out=tmp_path / "lib", units="m"))
    assert [d.object_id for d in done] == ["a", "b"]
    assert [e.object_id for e in library_entries(tmp_path / "lib")] == ["a", "b"]
    (folder / "b.labels.json").unlink()
    with pytest.raises(FileNotFoundError, match=r"b.obj has no label sidecar.*b.labels.json"):
        run_import(ImportConfig(mesh=folder, category="Kettle", out=tmp_path / "lib2"))
    assert not (tmp_path / "lib2").exists()  # a bad one: none is written


def _obj_text(vertices, faces) -> str:
    lines = [f"v {x} {y} {z}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


TETRA_V = [(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.1)]
TETRA_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def _bad_cases(tmp_path, kettle_files):
    """(name, ImportConfig kwargs, error type, message pattern: the problem ... the fix)."""
    mesh, labels = kettle_files
    doc = json.loads(labels.read_text())
    src = tmp_path / "bad"
    src.mkdir()
    (src / "points.obj").write_text(_obj_text(TETRA_V, []))
    (src / "nan.obj").write_text(_obj_text([*TETRA_V[:3], ("nan", 0, 0.1)], TETRA_F))
    tetra_doc = {"parts": [{"name": "all", "affordances": ["grasp"], "faces": [0, 1, 2, 3]}]}
    (src / "tetra.labels.json").write_text(json.dumps(tetra_doc))
    short = {**doc, "count": len(json.loads(labels.read_text())["parts"][0]["faces"])}
    (src / "short.labels.json").write_text(json.dumps(short))
    unknown = json.loads(labels.read_text())
    unknown["parts"][2]["affordances"] = ["grab"]
    (src / "unknown.labels.json").write_text(json.dumps(unknown))
    heavy = {**doc, "mass": -2.0}
    (src / "negative.labels.json").write_text(json.dumps(heavy))
    tetra = src / "tetra.labels.json"
    return [
        ("no faces", dict(mesh=src / "points.obj", labels=tetra), ValueError,
         r"holds no triangles.*give a surface mesh"),
        ("NaN vertices", dict(mesh=src / "nan.obj", labels=tetra), ValueError,
         r"1 vertices with NaN or infinite coordinates.*re-export it"),
        ("face count", dict(mesh=mesh, labels=src / "short.labels.json"), ValueError,
         r"labels give \d+ values at level 'face' but the mesh has 212 faces.*label the mesh file"),
        ("unknown affordance", dict(mesh=mesh, labels=src / "unknown.labels.json"), ValueError,
         r"unknown affordance 'grab'.*write one of those in the label file"),
        ("negative mass (sidecar)", dict(mesh=mesh, labels=src / "negative.labels.json"),
         ValueError, r"mass must be in \(0, 1000\] kg, got -2.0: give the mass in kilograms"),
    ]  # fmt: skip


def test_bad_inputs_name_the_problem_and_the_fix_and_write_nothing(tmp_path, kettle_files) -> None:
    lib = tmp_path / "lib"
    mesh, labels = kettle_files
    run_import(ImportConfig(mesh=mesh, labels=labels, category="Kettle", out=lib, object_id="ok"))
    for name, kwargs, err, pattern in _bad_cases(tmp_path, kettle_files):
        before = _snapshot(lib)
        with pytest.raises(err, match=pattern):
            run_import(ImportConfig(category="Kettle", out=lib, object_id="new", **kwargs))
        assert _snapshot(lib) == before, name
        fresh = tmp_path / f"fresh-{name.replace(' ', '_')}"
        with pytest.raises(err, match=pattern):
            run_import(ImportConfig(category="Kettle", out=fresh, **kwargs))
        assert not fresh.exists(), name  # a failed first import makes no library


def test_a_negative_mass_argument_is_refused_before_any_file_is_read(tmp_path) -> None:
    with pytest.raises(SystemExit):
        _parse(["import", "m.obj", "--category", "Kettle", "--out", "lib", "--part-mass", "h"])
    args = _parse(
        ["import", "m.obj", "--labels", "m.json", "--category", "Kettle", "--out", str(tmp_path / "lib"),
         "--mass", "-1"]
    )  # fmt: skip
    with pytest.raises(ValueError, match=r"mass must be in \(0, 1000\] kg, got -1.0"):
        args.handler(args)
    assert not (tmp_path / "lib").exists()


def test_a_library_of_another_version_is_refused_and_left_alone(tmp_path, kettle_files) -> None:
    mesh, labels = kettle_files
    lib = tmp_path / "lib"
    run_import(ImportConfig(mesh=mesh, labels=labels, category="Kettle", out=lib))
    (lib / LIBRARY_FILE).write_text(json.dumps({"format": "affsim-object-library", "version": 2}))
    before = _snapshot(lib)
    with pytest.raises(
        ValueError, match=r"format version 2; this affsim reads version 1.*re-import"
    ):
        run_import(
            ImportConfig(mesh=mesh, labels=labels, category="Kettle", out=lib, object_id="k2")
        )
    with pytest.raises(ValueError, match="format version 2"):
        format_library(lib)
    assert _snapshot(lib) == before


def test_import_config_refuses_mismatched_arguments(tmp_path, kettle_files) -> None:
    mesh, _ = kettle_files
    with pytest.raises(ValueError, match="give its label sidecar with --labels"):
        ImportConfig(mesh=mesh, category="Kettle", out=tmp_path / "lib")
    with pytest.raises(ValueError, match="or a new name of"):
        ImportConfig(mesh=mesh, labels=mesh, category="Ket/tle", out=tmp_path / "lib")


@pytest.mark.slow
def test_import_check_runs_the_oracle_on_the_object(tmp_path, kettle_files) -> None:
    # About 5 s: 3 Grasp-v0 episodes for each of grasp and wrap_grasp.
    mesh, labels = kettle_files
    args = _parse(
        ["import", str(mesh), "--labels", str(labels), "--category", "Kettle", "--out",
         str(tmp_path / "lib"), "--mass", "0.8", "--check", "--check-episodes", "3"]
    )  # fmt: skip
    printed = args.handler(args)
    assert "check kettle grasp: oracle grasped it 3/3 in Grasp-v1" in printed
    # the 15 cm body is wider than the 8 cm gripper: the check says so
    assert "check kettle wrap_grasp: oracle grasped it 0/3" in printed


def test_the_parser_choices_match_the_importers() -> None:
    from affsim import library_cli
    from affsim.importers.build import COLLISIONS
    from affsim.importers.placement import UNITS, UP_AXES

    assert library_cli.UNITS == UNITS
    assert library_cli.UP_AXES == UP_AXES
    assert library_cli.COLLISIONS == COLLISIONS
