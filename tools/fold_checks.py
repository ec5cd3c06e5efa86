"""Move a lesson's checks out of the reader's way: each code cell's top-level ``assert`` statements go into a check
cell right after it, collapsed in JupyterLab and left off the website.

    python tools/fold_checks.py notebooks/sources/03_single_step_attack.py [...]   # rewrites the sources
    python tools/fold_checks.py --check notebooks/sources/*.py                     # exit 1 if any would move

A check cell is a code cell tagged ``check`` (and ``remove-cell``, which the site's myst-nb honours) with
``jupyter.source_hidden`` set, which JupyterLab shows as a collapsed input; CI executes it like every other cell,
so every check still runs under every kernel pass. An assert keeps its own comment lines (the ones right above
it) and its ``# shipped:`` / ``# live:`` comment. Where a statement after the assert rebinds a name the assert
reads, the cell is split there, so that each check still sees the values it was written against. An assert
nested in a loop or a function stays where it is (it belongs to that code). Checker calls an exercise asks the
student to run (``check_...(...)``) stay visible: they are the exercise's feedback.
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

import jupytext
from nbformat import NotebookNode
from nbformat.v4 import new_code_cell

CHECK_TAGS = ["check", "remove-cell"]


def is_check_cell(cell: NotebookNode) -> bool:
    """Whether a cell is a folded check cell (tagged ``check``)."""
    return cell.cell_type == "code" and "check" in cell.get("metadata", {}).get("tags", [])


def _check_cell(lines: list[str]) -> NotebookNode:
    return new_code_cell(
        "\n".join(lines).strip("\n"), metadata={"tags": list(CHECK_TAGS), "jupyter": {"source_hidden": True}}
    )


def _stored_names(node: ast.AST) -> set[str]:
    """The names a statement binds or rebinds (assignments, loop targets, imports, definitions, ``del``)."""
    names = {n.id for n in ast.walk(node) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store | ast.Del)}
    for n in ast.walk(node):
        if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(n.name)
        elif isinstance(n, ast.Import | ast.ImportFrom):
            names.update((a.asname or a.name).split(".")[0] for a in n.names)
    return names


def _mutates(node: ast.AST, names: set[str]) -> bool:
    """Whether a statement rebinds one of ``names`` or calls a method on one (which may change it in place)."""
    if _stored_names(node) & names:
        return True
    for n in ast.walk(node):
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute):
            base = n.func.value
            while isinstance(base, ast.Attribute | ast.Subscript):
                base = base.value
            if isinstance(base, ast.Name) and base.id in names:
                return True
        if isinstance(n, ast.Subscript | ast.Attribute) and isinstance(n.ctx, ast.Store):
            base = n.value
            while isinstance(base, ast.Attribute | ast.Subscript):
                base = base.value
            if isinstance(base, ast.Name) and base.id in names:
                return True
    return False


def fold_cell(cell: NotebookNode) -> list[NotebookNode]:
    """A code cell, as the cells it becomes: code, then a check cell for the asserts before each split point.

    :param cell: a code cell (returned as it is when it has no top-level assert, does not parse, or holds
        IPython syntax).
    """
    source = cell.source
    if cell.get("metadata", {}).get("tags"):
        return [cell]  # a tagged cell (e.g. nbval-check-output) keeps its shape
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return [cell]
    asserts = [s for s in tree.body if isinstance(s, ast.Assert)]
    if not asserts:
        return [cell]
    lines = source.split("\n")
    owner = [None] * len(lines)  # the statement index each line belongs to
    for i, stmt in enumerate(tree.body):
        for k in range(stmt.lineno - 1, stmt.end_lineno):
            owner[k] = i
    for k in range(len(lines) - 1, -1, -1):  # comments and blank lines go with the statement below them
        if owner[k] is None and k + 1 < len(lines) and owner[k + 1] is not None:
            owner[k] = owner[k + 1]
    out: list[NotebookNode] = []
    code: list[str] = []
    checks: list[str] = []
    pending: set[str] = set()  # the names the pending checks read

    def flush() -> None:
        nonlocal code, checks, pending
        if any(line.strip() for line in code):
            out.append(new_code_cell("\n".join(code).strip("\n"), metadata=dict(cell.metadata)))
        if checks:
            out.append(_check_cell(checks))
        code, checks, pending = [], [], set()

    for i, stmt in enumerate(tree.body):
        mine = [lines[k] for k in range(len(lines)) if owner[k] == i]
        if isinstance(stmt, ast.Assert):
            checks.extend(mine)
            pending |= {n.id for n in ast.walk(stmt) if isinstance(n, ast.Name)}
            continue
        if checks and _mutates(stmt, pending):
            flush()
        code.extend(mine)
    code.extend(lines[tree.body[-1].end_lineno :])  # comments and blank lines after the last statement
    flush()
    if out and out[0].cell_type == "code" and not is_check_cell(out[0]):
        out[0].outputs, out[0].execution_count = cell.get("outputs", []), cell.get("execution_count")
    return out


def visible_lines(path: Path) -> tuple[int, int]:
    """What a reader sees of a lesson's code: (code lines, check lines) over its visible code cells.

    Code lines are the non-blank, non-comment lines of the code cells that are not check cells; check lines
    are those of them that belong to an ``assert`` statement (nested ones too) or call a ``check_...``
    function.

    :param path: a lesson's jupytext percent source.
    """
    code = checks = 0
    for cell in jupytext.read(path).cells:
        if cell.cell_type != "code" or is_check_cell(cell):
            continue
        lines = cell.source.split("\n")
        kept = {k for k, line in enumerate(lines) if line.strip() and not line.lstrip().startswith(("#", "%", "!"))}
        try:
            tree = ast.parse(cell.source)
        except SyntaxError:
            tree = ast.Module(body=[], type_ignores=[])
        flagged: set[int] = set()
        for node in ast.walk(tree):
            called = isinstance(node, ast.Call) and getattr(node.func, "id", "").startswith("check_")
            if isinstance(node, ast.Assert) or called:
                flagged.update(range(node.lineno - 1, node.end_lineno))
        code += len(kept)
        checks += len(kept & flagged)
    return code, checks


def fold(path: Path, write: bool = True) -> bool:
    """Fold the checks of one lesson source (in place unless ``write`` is false); whether anything moved.

    :param path: a jupytext percent source of ``notebooks/sources`` or ``notebooks/solutions/sources``.
    :param write: write the folded source back.
    """
    nb = jupytext.read(path)
    cells: list[NotebookNode] = []
    for cell in nb.cells:
        cells.extend(fold_cell(cell) if cell.cell_type == "code" and not is_check_cell(cell) else [cell])
    if [c.source for c in cells] == [c.source for c in nb.cells]:
        return False
    if write:
        nb.cells = cells
        jupytext.write(nb, path, fmt="py:percent")
    return True


def main(argv: list[str] | None = None) -> int:
    """The command line: sources to fold, or ``--check`` to report the ones with checks left in the way."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sources", nargs="+", type=Path)
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a source would change")
    args = parser.parse_args(argv)
    for p in args.sources:
        if p.suffix != ".py" or not p.is_file():
            parser.error(f"argument sources: {str(p)!r} is not a lesson source (a .py file of notebooks/sources)")
    moved = []
    for p in args.sources:
        if fold(p, write=not args.check):
            moved.append(p)
            if not args.check:
                print("folded", p)
    if args.check and moved:
        print("checks in the reader's way:", *map(str, moved), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
