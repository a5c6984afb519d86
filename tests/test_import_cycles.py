"""No import cycle among affsim's modules, checked on the source itself.

The graph holds every module of affsim, affsim.envs, affsim.model and
affsim.benchmarks (the last three live in envs/, model/ and benchmarks/:
``[tool.setuptools.package-dir]`` in pyproject.toml) and an edge for each
import a module runs when it is imported: statements at module level (also
inside a module-level ``if`` or ``try``), not those inside functions or
classes, nor those under ``if TYPE_CHECKING:``.  Importing ``a.b.c`` runs the
packages ``a`` and ``a.b`` first, so those are edges too, except a package
the importer is inside (it is already being imported); ``from pkg import
sub`` of a submodule is an edge to the submodule.
"""

from __future__ import annotations

import ast
from pathlib import Path

from tests.helpers import ROOT, module_files, package_dirs


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _module_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    found, todo = [], list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            continue
        elif isinstance(node, ast.If) and _is_type_checking(node):
            todo.extend(node.orelse)
        else:
            for name in ("body", "orelse", "finalbody", "handlers"):
                todo.extend(getattr(node, name, None) or [])
    return found


def _inside(module: str, package: str) -> bool:
    return module.startswith(package + ".")


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the affsim modules its import runs (see the module docstring)."""
    graph = {}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        targets: set[str] = set()
        for node in _module_level_imports(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names)
                continue
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            subs = {f"{source}.{a.name}" for a in node.names} & modules.keys()
            targets |= subs
            if len(subs) < len(node.names) or not _inside(name, source):
                targets.add(source)
        edges = set()
        for target in targets:
            parts = target.split(".")
            for i in range(1, len(parts) + 1):
                prefix = ".".join(parts[:i])
                if i < len(parts) and _inside(name, prefix):
                    continue  # a package the importer is inside: already being imported
                edges.add(prefix)
        graph[name] = (edges & modules.keys()) - {name}
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles: each strongly connected group of two or more modules, as a path."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan; the graph is a few hundred modules deep at most
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(group)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return [_cycle_path(graph, set(g)) for g in groups]


def _cycle_path(graph: dict[str, set[str]], group: set[str]) -> list[str]:
    """One cycle through the group, from its first module back to it."""
    start = min(group)
    paths = {start: [start]}
    todo = [start]
    while todo:  # breadth first: the shortest way back
        v = todo.pop(0)
        for w in sorted(graph[v] & group):
            if w == start:
                return [*paths[v], start]
            if w not in paths:
                paths[w] = [*paths[v], w]
                todo.append(w)
    raise AssertionError(f"{sorted(group)} is not a cycle")


def test_there_is_no_import_cycle_among_affsim_modules() -> None:
    modules = module_files(package_dirs(ROOT))
    assert {"affsim.io", "affsim.envs.policies", "affsim.model.metrics"} <= modules.keys()
    assert "affsim.benchmarks.tasks" in modules
    cycles = find_cycles(import_graph(modules))
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_the_cycle_check_finds_a_cycle_and_ignores_function_imports(tmp_path: Path) -> None:
    pkg = tmp_path / "affsim"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from affsim.sub import b\n")  # own submodule: fine
    (pkg / "a.py").write_text("from affsim.sub.b import x\n\ndef f():\n    import affsim.c\n")
    (pkg / "sub" / "b.py").write_text(
        "try:\n    from .. import a\nexcept ImportError:\n    a = None\n"
    )
    (pkg / "c.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import affsim.a\n"
    )
    modules = module_files({"affsim": pkg})
    graph = import_graph(modules)
    assert graph["affsim.a"] == {"affsim.sub", "affsim.sub.b"}  # not affsim.c: in a function
    assert graph["affsim.c"] == set()  # TYPE_CHECKING only
    assert graph["affsim.sub"] == {"affsim.sub.b"}
    assert find_cycles(graph) == [["affsim.a", "affsim.sub.b", "affsim.a"]]
