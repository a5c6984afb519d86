"""``affsim import``, ``affsim objects --library`` and ``affsim show --library`` via affsim.cli.main.

Skipped until affsim.cli wires the commands of affsim.library_cli in (the
handlers themselves are tested in test_library_cli.py).
"""

from __future__ import annotations

import json

import pytest

from affsim import cli
from affsim.importers.example_mesh import write_kettle
from affsim.library import read_library


def _has_import() -> bool:
    try:
        cli._parser().parse_args(["import", "m.obj", "--category", "K", "--out", "lib"])
    except SystemExit:
        return False
    return True


pytestmark = pytest.mark.skipif(
    not _has_import(), reason="affsim.cli does not wire `affsim import` in yet"
)


@pytest.fixture(autouse=True)
def _cache(shared_cache):
    """The session's cache folder: the kettle's CoACD pieces are computed once."""


def _run(argv, capsys) -> tuple[int, str, str]:
    rc = cli.main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_import_list_and_show_a_kettle(tmp_path, capsys) -> None:
    mesh, labels = write_kettle(tmp_path / "src")
    lib = tmp_path / "lib"
    argv = ["import", str(mesh), "--labels", str(labels), "--category", "Kettle"]
    rc, out, err = _run([*argv, "--out", str(lib), "--mass", "0.8"], capsys)
    assert rc == 0, err
    assert f"wrote {lib / 'kettle'}  mass 0.800 kg" in out
    rc, out, _ = _run(["objects", "--library", str(lib)], capsys)
    assert rc == 0 and "kettle  Kettle" in out and "0.800 kg" in out
    png = tmp_path / "kettle.png"
    rc, out, err = _run(
        ["show", "kettle", "--library", str(lib), "--affordance", "grasp", "-o", str(png)], capsys
    )
    assert rc == 0, err
    assert png.is_file() and "mass 0.800 kg" in out
    rc, out, _ = _run(["show", "Mug", "-o", str(tmp_path / "mug.png")], capsys)
    assert rc == 0 and "Mug: parts" in out and "kg" in out  # procedural objects too
    (obj,) = read_library(lib)
    assert obj.mass_properties.mass == pytest.approx(0.8)


def test_bad_inputs_are_one_line_errors_and_leave_the_library(tmp_path, capsys) -> None:
    mesh, labels = write_kettle(tmp_path / "src")
    lib = tmp_path / "lib"
    base = ["import", str(mesh), "--labels", str(labels), "--category", "Kettle", "--out", str(lib)]
    rc, _, err = _run([*base, "--mass", "-1"], capsys)
    assert rc == 2 and "mass must be in (0, 1000] kg, got -1.0" in err
    assert not lib.exists()
    assert _run(base, capsys)[0] == 0
    rc, _, err = _run(base, capsys)
    assert rc == 2 and "already holds an object 'kettle'" in err and "--replace" in err
    (lib / "library.json").write_text(json.dumps({"format": "affsim-object-library", "version": 9}))
    rc, _, err = _run([*base, "--id", "other"], capsys)
    assert rc == 2 and "format version 9" in err and "re-import" in err
    assert sorted(p.name for p in lib.iterdir()) == ["kettle", "library.json"]
    rc, _, err = _run(["show", "teapot", "--library", str(lib)], capsys)
    assert rc == 2 and "format version 9" in err
