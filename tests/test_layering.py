"""The import rules of ARCHITECTURE.md, checked on the source itself."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# folder -> modules it must never import.  The folders envs/, model/ and
# benchmarks/ are installed as affsim.envs, affsim.model and affsim.benchmarks;
# the core (affsim/) still imports none of them.
FORBIDDEN = {
    "affsim": {
        "torch", "gymnasium", "transformers", "peft",
        "affsim.envs", "affsim.model", "affsim.benchmarks",
    },
    "envs": {"torch", "transformers", "peft", "affsim.model", "affsim.benchmarks"},
    "model": {"mujoco", "gymnasium", "affsim.envs", "affsim.benchmarks"},
}
# the old top-level names must not come back (a user's model.py would shadow them)
OLD_NAMES = {"envs", "model", "benchmarks"}
# affsim modules that model/ must not import (simulation side)
MODEL_FORBIDDEN_AFFSIM = ("affsim.sim", "affsim.scene", "affsim.sensors", "affsim.primitives")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _sources(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_respect_layers(package: str) -> None:
    sources = _sources(package)
    assert sources, f"{package}/ has no Python files"
    bad = []
    for path in sources:
        for name in _imports(path):
            parts = name.split(".")
            prefixes = {".".join(parts[:i]) for i in range(1, len(parts) + 1)}
            if prefixes & FORBIDDEN[package] or parts[0] in OLD_NAMES:
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
            if package == "model" and name.startswith(MODEL_FORBIDDEN_AFFSIM):
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not bad, "layering violations:\n" + "\n".join(bad)


@pytest.mark.parametrize("folder", ["tests", "examples", "scripts"])
def test_no_old_top_level_import_names(folder: str) -> None:
    bad = [
        f"{path.relative_to(ROOT)} imports {name}"
        for path in _sources(folder)
        for name in _imports(path)
        if name.split(".")[0] in OLD_NAMES
    ]
    assert not bad, "import affsim.envs / affsim.model / affsim.benchmarks instead:\n" + "\n".join(bad)


def test_layering_check_detects_a_violation(tmp_path: Path) -> None:
    src = tmp_path / "x.py"
    src.write_text("import torch\nfrom gymnasium import spaces\n")
    assert {"torch", "gymnasium"} <= _imports(src)
