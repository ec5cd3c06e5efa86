"""The grep-able part of docs/numbers.md: an exact pin on a number says why it holds on any CPU.

In every notebook and solution source and every test, an assert that compares with ``round(``,
``approx(`` or ``==`` / ``!=`` to a decimal literal must carry, on one of its lines, a comment

- ``# shipped: <path>`` naming an existing shipped file it checks (exact against that file), or
- ``# live: tolerance ...`` giving the measured spread behind the tolerance, or
- ``# exact: ...`` saying why the value is an identity on every CPU (a pure function of its
  inputs, a toy system, a count by construction).

Live-run numbers otherwise are asserted by direction or CI, which this rule does not need to see.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PIN = re.compile(r"round\(|approx\(|[=!]=\s*-?\d*\.\d+|\d\.\d*\s*[=!]=")
SHIPPED = re.compile(r"#.*\bshipped:\s*(\S+)")
JUSTIFIED = re.compile(r"#.*\b(live: tolerance|exact:)")


def _files() -> list[Path]:
    nbs = sorted((ROOT / "notebooks").glob("sources/*.py")) + sorted(
        (ROOT / "notebooks").glob("solutions/sources/*.py")
    )
    return nbs + sorted((ROOT / "tests").glob("test_*.py"))


def _comments(text: str) -> dict[int, str]:
    out: dict[int, str] = {}
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type == tokenize.COMMENT:
            out[tok.start[0]] = tok.string
    return out


def unjustified_pins(path: Path) -> list[str]:
    """``path:line`` of every pinning assert without a shipped / tolerance / exact comment."""
    text = path.read_text(encoding="utf-8")
    lines, comments = text.splitlines(), _comments(text)
    problems = []
    for node in ast.walk(ast.parse(text)):
        if not isinstance(node, ast.Assert):
            continue
        span = range(node.lineno, (node.end_lineno or node.lineno) + 1)
        code = " ".join(lines[i - 1].split("#", 1)[0] for i in span)
        if not PIN.search(code):
            continue
        notes = [comments[i] for i in span if i in comments]
        shipped = [m.group(1) for c in notes if (m := SHIPPED.search(c))]
        if any(JUSTIFIED.search(c) for c in notes):
            continue
        if shipped and all((ROOT / s.rstrip(",;)")).exists() for s in shipped):
            continue
        problems.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    return problems


@pytest.mark.parametrize("path", _files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_exact_pin_says_why_it_holds_on_any_cpu(path: Path):
    assert unjustified_pins(path) == [], "see docs/numbers.md: name the shipped file, the tolerance or the identity"


def test_the_rule_catches_an_unjustified_pin(tmp_path: Path):
    f = tmp_path / "x.py"
    f.write_text(
        "assert round(a, 2) == 0.34\n"
        "assert round(a, 2) == 0.34  # shipped: README.md\n"
        "assert round(a, 2) == 0.34  # shipped: data/no_such_file.json\n"
        "assert abs(a - 0.3) < 0.05  # live: tolerance ±0.05 (spread 0.02)\n"
        "assert x == pytest.approx(2.0)  # exact: a pure function\n"
        "assert a > b\n"
    )
    global ROOT
    old, ROOT = ROOT, tmp_path
    (tmp_path / "README.md").write_text("")
    try:
        assert unjustified_pins(f) == ["x.py:1", "x.py:3"]
    finally:
        ROOT = old
