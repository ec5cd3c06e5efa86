"""The course's shape (rts_tutorial.course.syllabus): the files are the lessons in reading order, each lesson
is as long as one lab, ends with its "Next:" line, and says whether it is core or an optional deep dive."""

import re
import sys
from pathlib import Path

import jupytext
import pytest

from rts_tutorial.course.syllabus import CORE_WORDS, DEEP_DIVE_WORDS, LESSONS, next_line, prose_words

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"


def _markdown(stem: str) -> list[str]:
    nb = jupytext.read(NOTEBOOKS / "sources" / f"{stem}.py")
    return [c.source for c in nb.cells if c.cell_type == "markdown"]


def test_the_files_are_the_lessons_in_reading_order():
    """JupyterLab lists files by name: the sorted file names are the syllabus, numbered 00, 01, ... without gaps,
    and every lesson has its solutions notebook."""
    files = sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb"))
    assert files == [lesson.stem for lesson in LESSONS]
    assert [lesson.number for lesson in LESSONS] == [f"{i:02d}" for i in range(len(LESSONS))]
    solutions = sorted(p.stem for p in (NOTEBOOKS / "solutions").glob("*.ipynb"))
    assert solutions == [f"{lesson.number}_solutions" for lesson in LESSONS]


def test_the_core_path_comes_first():
    parts = [lesson.part for lesson in LESSONS]
    assert parts == sorted(parts, key=["core", "deep dive"].index), "a deep dive sits between core lessons"


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda lesson: lesson.stem)
def test_each_lesson_is_one_lab_long(lesson):
    words = prose_words("\n".join(_markdown(lesson.stem)))
    cap = CORE_WORDS if lesson.part == "core" else DEEP_DIVE_WORDS
    assert words <= cap * 1.02, f"{lesson.stem}: {words} words of prose ({lesson.part}: at most about {cap})"


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda lesson: lesson.stem)
def test_each_lesson_ends_with_next_and_says_what_it_is(lesson):
    cells = _markdown(lesson.stem)
    assert cells[-1].strip() == next_line(lesson.stem), f"{lesson.stem}: its last cell is not its Next: line"
    title = cells[0].splitlines()[0]
    assert re.match(rf"# {lesson.number} · ", title), f"{lesson.stem}: title {title!r}"
    if lesson.part == "deep dive":
        assert "Deep dive" in title and "optional" in cells[0], f"{lesson.stem}: not marked as an optional deep dive"
    else:
        assert "Deep dive" not in title


def test_the_site_lists_the_lessons_in_reading_order():
    index = (ROOT / "site" / "index.md").read_text()
    listed = re.findall(r"^/notebooks/(\d\d_(?!solutions)\w+)$", index, flags=re.M)
    assert listed == [lesson.stem for lesson in LESSONS]


def test_next_line_links_the_following_lesson():
    assert next_line(LESSONS[0].stem) == f"**Next:** [01 · {LESSONS[1].title}]({LESSONS[1].stem}.ipynb)."
    last_core = [lesson for lesson in LESSONS if lesson.part == "core"][-1]
    assert next_line(last_core.stem).endswith("(optional).")
    assert "last lesson" in next_line(LESSONS[-1].stem)
    with pytest.raises(KeyError, match="no lesson 'nope'"):
        next_line("nope")


sys.path.insert(0, str(ROOT / "tools"))
from fold_checks import fold_cell, visible_lines  # noqa: E402

#: The largest share of a lesson's visible code lines that may be checks.
MAX_VISIBLE_CHECKS = 0.10


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda lesson: lesson.stem)
def test_checks_are_out_of_the_readers_way(lesson):
    """At most a tenth of the code a lesson shows are checks: the rest run in collapsed check cells
    (tools/fold_checks.py), which CI executes like every other cell."""
    code, checks = visible_lines(NOTEBOOKS / "sources" / f"{lesson.stem}.py")
    assert checks <= MAX_VISIBLE_CHECKS * code, f"{lesson.stem}: {checks} of {code} visible code lines are checks"


@pytest.mark.parametrize(
    "source",
    sorted((NOTEBOOKS / "sources").glob("*.py")) + sorted((NOTEBOOKS / "solutions" / "sources").glob("*.py")),
    ids=lambda p: p.name,
)
def test_no_top_level_assert_left_in_a_visible_cell(source):
    nb = jupytext.read(source)
    left = [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and len(fold_cell(c)) != 1]
    assert left == [], f"{source.name}: cells {left} hold top-level asserts: run python tools/fold_checks.py"


def test_folding_keeps_each_check_after_what_it_reads_and_before_a_rebinding():
    from nbformat.v4 import new_code_cell

    cell = new_code_cell("x = 1\nassert x == 1  # live: direction\nprint(x)\nx = 2\nassert x == 2\n")
    got = [(c.source, c.metadata.get("tags")) for c in fold_cell(cell)]
    assert got == [
        ("x = 1\nprint(x)", None),
        ("assert x == 1  # live: direction", ["check", "remove-cell"]),
        ("x = 2", None),
        ("assert x == 2", ["check", "remove-cell"]),
    ]
    commented = [c.source for c in fold_cell(new_code_cell("x = 1\nassert x\n# the end\n"))]
    assert commented == ["x = 1\n# the end", "assert x"]
    tagged = new_code_cell("assert True", metadata={"tags": ["nbval-check-output"]})
    assert fold_cell(tagged) == [tagged]
