"""The package's shape, read from its source: small modules, short functions, imports without circles.

The import graph has an edge from a module to every ``rts_tutorial`` module it imports, at module level
or inside a function (a lazy import is still a dependency); imports under ``if TYPE_CHECKING:`` are
types only and do not count.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "rts_tutorial"
MAX_MODULE_LINES = 300
MAX_FUNCTION_LINES = 60


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = _modules()


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(sub) for sub in ast.walk(node))
    return skip


def imports_of(name: str) -> set[str]:
    """The package modules ``name`` imports (see the module docstring).

    :param name: a dotted module name of the package.
    """
    path = MODULES[name]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _type_checking_nodes(tree)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            for alias in node.names:
                target = f"{base}.{alias.name}"
                out.add(target if target in MODULES else base)
        elif isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
    return {m for m in out if m in MODULES and m != name}


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), i.e. the import circles.

    :param graph: module -> the modules it imports.

    >>> import_cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}})
    [['a', 'b']]
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_no_import_circle():
    graph = {name: imports_of(name) for name in MODULES}
    assert import_cycles(graph) == []


def test_the_circle_check_finds_a_circle():
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert import_cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("name", sorted(MODULES))
def test_modules_are_small(name):
    lines = len(MODULES[name].read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_MODULE_LINES, f"{name} has {lines} lines (at most {MAX_MODULE_LINES})"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_functions_are_short(name):
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    long = [
        (node.name, node.end_lineno - node.lineno + 1)
        for node in ast.walk(tree)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert not long, f"{name}: functions over {MAX_FUNCTION_LINES} lines (docstring included): {long}"


NOTEBOOK_SOURCES = sorted((PACKAGE.parent / "notebooks").glob("**/sources/*.py"))
COURSE = "rts_tutorial.course"


def _package_imports(path: Path) -> list[tuple[str, list[str]]]:
    """``(module, names)`` of each import of the package in a file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "rts_tutorial":
            out.append((node.module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names if a.name.split(".")[0] == "rts_tutorial"]
    return out


@pytest.mark.parametrize("path", NOTEBOOK_SOURCES, ids=lambda p: p.name)
def test_notebooks_import_the_package_from_the_course(path):
    """A lesson imports the package's concepts from the facade and its helpers from its topic's course module."""
    stray = [m for m, _ in _package_imports(path) if m != COURSE and not m.startswith(COURSE + ".")]
    assert NOTEBOOK_SOURCES and not stray, f"{path.name} imports {stray}: import them from {COURSE}"


def _assigned_at_top(module: str, name: str) -> bool:
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    assigned = [n for n in tree.body if isinstance(n, (ast.Assign, ast.AnnAssign))]
    targets = [t for n in assigned for t in getattr(n, "targets", [getattr(n, "target", None)])]
    return any(isinstance(t, ast.Name) and t.id == name for t in targets)


def test_the_facade_only_re_exports():
    """Every name of the facade is defined in the home module it names (nothing redefined, no re-export of a
    re-export), it resolves, and a lesson uses it."""
    import importlib
    import types

    import rts_tutorial.course as facade

    homes = facade._HOMES
    assert facade.__all__ == ["setup", "FULL_LENGTH", *homes]
    for name, module in homes.items():
        value = getattr(facade, name)
        if isinstance(value, types.ModuleType):
            assert value.__name__ == f"{module}.{name}"
        elif hasattr(value, "__module__") and callable(value):
            assert value.__module__ == module, f"{name} is defined in {value.__module__}, not {module}"
        else:
            assert _assigned_at_top(module, name), f"{name} is not assigned in {module}"
        assert value is getattr(importlib.import_module(module), name)
    with pytest.raises(AttributeError, match="no_such_name"):
        facade.no_such_name  # noqa: B018
    used = {name for p in NOTEBOOK_SOURCES for m, names in _package_imports(p) if m == COURSE for name in names}
    assert set(facade.__all__) - used == set(), "names no lesson imports"


def test_the_facade_is_lazy():
    """Importing the facade (or a course module) imports none of the studies: a lesson pays for what it uses."""
    import subprocess
    import sys

    code = (
        "import sys, rts_tutorial.course, rts_tutorial.course.notation; "
        "heavy = [m for m in ('torch', 'rts_tutorial.experiments', 'rts_tutorial.defence') if m in sys.modules]; "
        "assert not heavy, heavy; assert 'make_env' in dir(rts_tutorial.course)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
