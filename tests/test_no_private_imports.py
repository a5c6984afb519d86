"""No module imports a private name (one starting with ``_``) from another
affsim module: what one module needs from another is public API there.

Checked on the source: every ``from affsim... import name`` statement, at any
depth (functions included), in affsim, affsim.envs, affsim.model and
affsim.benchmarks.  Dunder names (``__version__``) are public.
"""

from __future__ import annotations

import ast

from tests.helpers import ROOT, module_files, package_dirs


def private_imports_in(module: str, source: str) -> list[str]:
    """Each private name ``source`` (the code of ``module``) imports from affsim."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.ImportFrom) or node.level or not node.module:
            continue
        if node.module != "affsim" and not node.module.startswith("affsim."):
            continue
        for alias in node.names:
            if alias.name.startswith("_") and not alias.name.startswith("__"):
                found.append(f"{module} imports {alias.name} from {node.module}")
    return found


def test_no_module_imports_a_private_name_of_another() -> None:
    found = [
        hit
        for name, path in module_files(package_dirs(ROOT)).items()
        for hit in private_imports_in(name, path.read_text(encoding="utf-8"))
    ]
    assert found == []


def test_the_check_finds_a_private_import() -> None:
    code = (
        "import numpy\ndef f():\n    from affsim.sim.primitives import (\n        grasp, _hidden)\n"
    )
    assert private_imports_in("m", code) == ["m imports _hidden from affsim.sim.primitives"]
    assert private_imports_in("m", "from affsim import __version__, vocab\n") == []
