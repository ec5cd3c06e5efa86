"""Build the instructor kit's graded assignments: one per implement-it exercise, a student version without the
solution and an autograder that grades it with the lesson's own checker (otter-grader).

    python tools/build_assignments.py --out assignments/          # -> assignments/<name>/{student,autograder}/
    otter run -a assignments/<name>/autograder/<name>-autograder_*.zip SUBMISSION.ipynb -o OUT/   # grade one

Each assignment is generated from the course's sources, never typed twice: the prompt is the lesson's exercise
text, the student's starting code is the lesson's skeleton (the class or function the exercise names, as the
lesson has it), the reference solution is the solutions notebook's, and the test is the checker the lesson
already calls (``check_dual_loss``, ``check_rts_wrapper``, ``check_recovery_rule``), which names the mistake.
``otter assign`` writes the student notebook (the skeleton, and a ``grader.check`` cell) and the autograder zip;
``otter run`` grades a submission locally, in this environment (no container). ``tests/test_assignments.py``
grades a correct and a wrong submission of each.
"""

from __future__ import annotations

import argparse
import ast
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import jupytext
import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook, new_raw_cell

ROOT = Path(__file__).resolve().parent.parent
SOURCES, SOLUTIONS = ROOT / "notebooks" / "sources", ROOT / "notebooks" / "solutions" / "sources"


@dataclass(frozen=True)
class Exercise:
    """One implement-it exercise of the course.

    :param name: the assignment's name (its folder and notebook stem).
    :param lesson: the lesson's stem (its skeleton and prompt come from there).
    :param defines: the class or function the student writes.
    :param prompt_heading: words of the lesson's markdown that open the exercise (its prompt starts on that line).
    :param setup: the code the assignment runs before the student's (imports, the victim).
    :param test: the test: the lesson's checker, asserting that it passed, with its message.
    """

    name: str
    lesson: str
    defines: str
    prompt_heading: str
    setup: str
    test: str


#: The implement-it exercises, in the course's order.
EXERCISES: tuple[Exercise, ...] = (
    Exercise(
        "dual_loss",
        "02_dynamics_models",
        "my_dual_loss",
        "Implement it yourself",
        'import torch\n\nfrom rts_tutorial.course import load_victim\n\nlate, _ = load_victim("late")',
        "from rts_tutorial.course.dual_loss_check import check_dual_loss\n\n"
        "result = check_dual_loss(my_dual_loss, late)\nassert result.passed, result.message",
    ),
    Exercise(
        "rts_wrapper",
        "03_single_step_attack",
        "MyRTS",
        "Exercise 1 (implement it yourself)",
        "import gymnasium as gym\nimport numpy as np",
        "from rts_tutorial.course.rts_exercise import check_rts_wrapper\n\n"
        "result = check_rts_wrapper(MyRTS)\nassert result.passed, result.message",
    ),
    Exercise(
        "recovery_rule",
        "10_breaking_rts",
        "BoundedOpenLoop",
        "**Exercise 1 (implement and measure).**",
        "import numpy as np\n\nfrom rts_tutorial.course import Screen",
        "from rts_tutorial.course.recovery_exercise import check_recovery_rule\n\n"
        "result = check_recovery_rule(BoundedOpenLoop)\nassert result.passed, result.message",
    ),
)


def definition(source: Path, name: str) -> str:
    """The source of the top-level class or function ``name`` in a lesson or solutions notebook source.

    :param source: a jupytext percent source.
    :param name: the class or function.
    :raises LookupError: naming the source and the definition when it is not there.
    """
    for cell in jupytext.read(source).cells:
        if cell.cell_type != "code":
            continue
        try:
            tree = ast.parse(cell.source)
        except SyntaxError:
            continue
        for node in tree.body:
            if isinstance(node, ast.ClassDef | ast.FunctionDef) and node.name == name:
                return ast.get_source_segment(cell.source, node) or ""
    raise LookupError(f"{source.name} defines no top-level {name!r}")


def prompt(exercise: Exercise) -> str:
    """The lesson's markdown that states the exercise (the first cell holding ``prompt_heading``, from there)."""
    for cell in jupytext.read(SOURCES / f"{exercise.lesson}.py").cells:
        if cell.cell_type == "markdown" and exercise.prompt_heading in cell.source:
            at = cell.source.index(exercise.prompt_heading)
            return cell.source[cell.source.rfind("\n", 0, at) + 1 :].split("\n**Exercise 2", 1)[0].strip()
    raise LookupError(f"{exercise.lesson} has no markdown cell with {exercise.prompt_heading!r}")


def master_notebook(exercise: Exercise) -> nbformat.NotebookNode:
    """The otter master notebook of one exercise: config, setup, the question (prompt, skeleton as the student's
    prompt code, the reference solution), and its test.

    :param exercise: the exercise.
    """
    skeleton = definition(SOURCES / f"{exercise.lesson}.py", exercise.defines)
    solution = definition(SOLUTIONS / f"{exercise.lesson[:2]}_solutions.py", exercise.defines)
    config = (
        f"# ASSIGNMENT CONFIG\nname: {exercise.name}\nrequirements: null\nexport_cell: false\n"
        "init_cell: true\ncheck_all_cell: false\nrun_tests: false\ngenerate: true"
    )
    code = f"# BEGIN PROMPT\n{skeleton}\n# END PROMPT\n# BEGIN SOLUTION NO PROMPT\n{solution}\n# END SOLUTION"
    cells = [
        new_raw_cell(config),
        new_markdown_cell(f"# {exercise.name}: from lesson {exercise.lesson}\n\nFill in the code; run the check."),
        new_code_cell(exercise.setup),
        new_raw_cell("# BEGIN QUESTION\nname: q1\npoints: 1"),
        new_markdown_cell(prompt(exercise)),
        new_raw_cell("# BEGIN SOLUTION"),
        new_code_cell(code),
        new_raw_cell("# END SOLUTION"),
        new_raw_cell("# BEGIN TESTS"),
        new_code_cell(exercise.test),
        new_raw_cell("# END TESTS"),
        new_raw_cell("# END QUESTION"),
    ]
    kernel = {"name": "python3", "display_name": "Python 3", "language": "python"}
    return new_notebook(cells=cells, metadata={"kernelspec": kernel})


def build(out: Path, exercises: tuple[Exercise, ...] = EXERCISES) -> dict[str, Path]:
    """Write each exercise's master notebook and run ``otter assign`` on it; return ``{name: its folder}``.

    :param out: the kit's folder (``out/<name>/`` each, with ``student/`` and ``autograder/``).
    :param exercises: which exercises.
    """
    made = {}
    for exercise in exercises:
        folder = Path(out) / exercise.name
        folder.mkdir(parents=True, exist_ok=True)
        master = folder / f"{exercise.name}.ipynb"
        nbformat.write(master_notebook(exercise), master)
        otter = [sys.executable, "-m", "otter", "assign", master.name, "dist"]
        subprocess.run(otter, cwd=folder, check=True, capture_output=True, text=True)
        made[exercise.name] = folder / "dist"
    return made


def main(argv: list[str] | None = None) -> int:
    """The command line: ``--out DIR`` (a new or empty folder), ``--only NAME,...``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="a new or empty folder for the kit")
    names = [e.name for e in EXERCISES]
    parser.add_argument("--only", default="", help=f"comma-separated exercises (default: all of {names})")
    args = parser.parse_args(argv)
    if args.out.exists() and (not args.out.is_dir() or any(args.out.iterdir())):
        parser.error(f"argument --out: {str(args.out)!r} exists and is not an empty folder; expected a new one")
    only = [n for n in args.only.split(",") if n]
    unknown = sorted(set(only) - set(names))
    if unknown:
        parser.error(f"argument --only: {unknown}; expected some of {names}")
    for name, dist in build(args.out, tuple(e for e in EXERCISES if not only or e.name in only)).items():
        print(name, dist)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
