"""The import rules of ARCHITECTURE.md, checked on the source itself."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# package -> top-level modules it must never import
FORBIDDEN = {
    "affsim": {"torch", "gymnasium", "envs", "model", "benchmarks", "transformers", "peft"},
    "envs": {"torch", "model", "benchmarks", "transformers", "peft"},
    "model": {"mujoco", "envs", "benchmarks", "gymnasium"},
}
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
            top = name.split(".")[0]
            if top in FORBIDDEN[package]:
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
            if package == "model" and name.startswith(MODEL_FORBIDDEN_AFFSIM):
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not bad, "layering violations:\n" + "\n".join(bad)


def test_layering_check_detects_a_violation(tmp_path: Path) -> None:
    src = tmp_path / "x.py"
    src.write_text("import torch\nfrom gymnasium import spaces\n")
    assert {"torch", "gymnasium"} <= _imports(src)
