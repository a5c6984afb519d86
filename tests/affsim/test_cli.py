import subprocess
import sys
from pathlib import Path

import pytest

from affsim import vocab
from affsim.cli import ShowConfig, main, run_objects, run_show
from tests.helpers import sweep


def test_objects_lists_every_category_and_part(capsys) -> None:
    assert main(["objects"]) == 0
    out = capsys.readouterr().out
    for cat in vocab.CATEGORIES:
        assert cat in out
    assert "handle" in out and "wrap_grasp" in out


def test_objects_markdown_table_has_a_row_per_part() -> None:
    table = run_objects(type("C", (), {"categories": ("Mug",), "markdown": True})())
    rows = [line for line in table.splitlines() if line.startswith("| ")]
    assert len(rows) == 1 + 3  # header + body, rim, handle


@pytest.mark.parametrize("category", sweep(vocab.CATEGORIES, fast=2))
def test_show_renders_every_category(category: str, tmp_path: Path) -> None:
    aff = vocab.category_affordances(category)[0]
    out = run_show(ShowConfig(category, 1, aff, tmp_path / "x.png", 600, False))
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_show_by_part_and_soft(tmp_path: Path) -> None:
    assert run_show(ShowConfig("Knife", 0, None, tmp_path / "a.png", 500, False)).exists()
    assert run_show(ShowConfig("Knife", 0, "cut", tmp_path / "b.png", 500, True)).exists()


def test_bad_cli_input_is_a_clear_error(capsys, tmp_path: Path) -> None:
    assert main(["show", "Spaceship", "-o", str(tmp_path / "x.png")]) == 2
    assert "valid category names" in capsys.readouterr().err
    assert main(["show", "Mug", "--affordance", "cut", "-o", str(tmp_path / "x.png")]) == 2
    assert "has no 'cut' region" in capsys.readouterr().err
    assert main(["show", "Mug", "--points", "0", "-o", str(tmp_path / "x.png")]) == 2
    assert not (tmp_path / "x.png").exists()


@pytest.mark.subprocess
def test_console_script_is_installed() -> None:
    exe = Path(sys.executable).parent / "affsim"
    assert exe.exists(), "pip install -e . registers the affsim console script"
    res = subprocess.run([str(exe), "objects", "Knife"], capture_output=True, text=True, check=True)
    assert "blade" in res.stdout
