"""The instructor kit (tools/build_assignments.py): for each implement-it exercise, otter-grader's autograder gives
the reference solution full marks and a wrong submission none, with the checker's message in what it reports; the
student version is the lesson's skeleton."""

import json
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from build_assignments import EXERCISES, build, main  # noqa: E402

#: A wrong submission of each exercise, and what the checker's message says of it.
WRONG = {
    "dual_loss": ("def my_dual_loss(model, policy, s, a, s2, lam):\n    return ((model(s, a) - s2) ** 2).mean()\n", ""),
    "rts_wrapper": (
        "class MyRTS(gym.Wrapper):\n    def __init__(self, env, model, threshold):\n        super().__init__(env)\n",
        "",
    ),
    "recovery_rule": ("class BoundedOpenLoop(Screen):\n    pass\n", "never ends the lock-out"),
}


@pytest.fixture(scope="module")
def kit(tmp_path_factory):
    return build(tmp_path_factory.mktemp("kit"))


def _grade(dist: Path, submission: Path, out: Path) -> tuple[float, str]:
    out.mkdir(parents=True, exist_ok=True)
    (zipfile,) = (dist / "autograder").glob("*-autograder_*.zip")
    cmd = [sys.executable, "-m", "otter", "run", "-a", str(zipfile), str(submission), "-o", str(out)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    results = json.loads((out / "results.json").read_text())
    q1 = next(t for t in results["tests"] if t["name"] == "q1")
    return q1["score"], json.dumps(results)


def _with_code(student: Path, defines: str, code: str, to: Path) -> Path:
    nb = nbformat.read(student, as_version=4)
    (cell,) = [
        c
        for c in nb.cells
        if c.cell_type == "code" and (f"class {defines}" in c.source or f"def {defines}" in c.source)
    ]
    cell.source = code
    nbformat.write(nb, to)
    return to


@pytest.mark.parametrize("exercise", EXERCISES, ids=lambda e: e.name)
def test_the_autograder_grades_a_correct_and_a_wrong_submission(kit, exercise, tmp_path):
    dist = kit[exercise.name]
    student = dist / "student" / f"{exercise.name}.ipynb"
    text = student.read_text()
    assert "raise NotImplementedError" in text and "# BEGIN SOLUTION" not in text, "the student version is the skeleton"
    correct, _ = _grade(dist, dist / "autograder" / f"{exercise.name}.ipynb", tmp_path / "correct")
    code, says = WRONG[exercise.name]
    wrong, report = _grade(
        dist, _with_code(student, exercise.defines, code, tmp_path / "wrong.ipynb"), tmp_path / "wrong"
    )
    assert (correct, wrong) == (1.0, 0.0)
    assert "AssertionError" in report and says in report


def test_the_kit_refuses_a_folder_that_holds_files(tmp_path, capsys):
    (tmp_path / "old.txt").write_text("kept")
    with pytest.raises(SystemExit) as exit_:
        main(["--out", str(tmp_path)])
    assert exit_.value.code == 2 and "--out" in capsys.readouterr().err and (tmp_path / "old.txt").read_text() == "kept"
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path / "new"), "--only", "nope"])
