"""Every folder with an ``__init__.py`` is in pyproject's package list.

setuptools is given the list explicitly (the package-dir mapping puts envs/,
model/ and benchmarks/ under affsim), so a new subpackage left off it imports
fine from this checkout's editable install and is missing from a wheel.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from tests.helpers import ROOT


def _listed() -> tuple[set[str], dict[str, str]]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    return set(cfg["packages"]), dict(cfg["package-dir"])


def _package_folders(dirs: dict[str, str]) -> dict[str, Path]:
    """Dotted name -> folder of every package under affsim/ and the mapped folders."""
    roots = {"affsim": ROOT / "affsim"}
    roots.update({name: ROOT / folder for name, folder in dirs.items() if "." not in folder})
    found: dict[str, Path] = {}
    for name, root in roots.items():
        for init in root.rglob("__init__.py"):
            rel = init.parent.relative_to(root).parts
            if rel and any(p.startswith((".", "_")) for p in rel):
                continue
            found[".".join((name, *rel))] = init.parent
    return found


def test_every_package_folder_is_listed() -> None:
    listed, dirs = _listed()
    missing = sorted(set(_package_folders(dirs)) - listed)
    assert not missing, f"add to [tool.setuptools] packages in pyproject.toml: {missing}"


def test_every_listed_package_exists() -> None:
    listed, dirs = _listed()
    stale = sorted(listed - set(_package_folders(dirs)))
    assert not stale, f"listed in pyproject.toml but no such package folder: {stale}"
