"""Helpers of the source-structure tests: where affsim's packages live and their module files."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def package_dirs(root: Path) -> dict[str, Path]:
    """Package name -> its folder: affsim/ and the package-dir entries of pyproject.toml."""
    config = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    dirs = config["tool"]["setuptools"].get("package-dir", {})
    return {"affsim": root / "affsim", **{k: root / v for k, v in dirs.items()}}


def module_files(package_dirs: dict[str, Path]) -> dict[str, Path]:
    """Every module's dotted name -> its file."""
    modules: dict[str, Path] = {}
    for package, folder in package_dirs.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join([package, *parts])] = path
    return modules


def sweep(values, fast=1) -> list:
    """pytest params over ``values``: the first ``fast`` run in the fast tier,
    the rest are marked slow (``make test`` runs them all)."""
    return [pytest.param(v, marks=() if i < fast else pytest.mark.slow) for i, v in enumerate(values)]
