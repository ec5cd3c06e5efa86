"""The committed notebooks: each .ipynb matches its jupytext source, and its stored outputs are clean.

Sources: notebooks/sources/*.py and notebooks/solutions/sources/*.py (percent format, paired with
the .ipynb of the same stem one folder up). Rebuild the .ipynb files with tools/build_notebooks.py.
"""

import re
from pathlib import Path

import jupytext
import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
FORMATS = "ipynb,sources//py:percent"
MACHINE_PATH = re.compile(r"/(root|home|tmp|work|Users)/")


def _notebooks() -> list[Path]:
    return sorted(NOTEBOOKS.glob("*.ipynb")) + sorted(NOTEBOOKS.glob("solutions/*.ipynb"))


def _sources() -> list[Path]:
    return sorted(NOTEBOOKS.glob("sources/*.py")) + sorted(NOTEBOOKS.glob("solutions/sources/*.py"))


def _source_of(notebook: Path) -> Path:
    return notebook.parent / "sources" / f"{notebook.stem}.py"


def _name(path: Path) -> str:
    return str(path.relative_to(NOTEBOOKS))


def _cells(nb) -> list[tuple[str, str]]:
    return [(cell.cell_type, cell.source) for cell in nb.cells]


def test_every_notebook_has_a_source_and_every_source_a_notebook():
    notebooks, sources = _notebooks(), _sources()
    assert notebooks and sources
    assert [_name(p) for p in notebooks if not _source_of(p).exists()] == [], "notebooks without a source"
    paired = {_source_of(p) for p in notebooks}
    assert [_name(p) for p in sources if p not in paired] == [], "sources without a notebook"


@pytest.mark.parametrize("notebook", _notebooks(), ids=_name)
def test_notebook_in_sync_with_its_source(notebook):
    source = _source_of(notebook)
    if not source.exists():
        pytest.fail(f"{_name(notebook)} has no source {_name(source)}")
    text = jupytext.read(source)
    assert text.metadata.get("jupytext", {}).get("formats") == FORMATS, (
        f"{_name(source)}: header lacks formats: {FORMATS}"
    )
    stored = nbformat.read(notebook, as_version=4)
    want, got = _cells(text), _cells(stored)
    for i, (w, g) in enumerate(zip(want, got)):
        assert w == g, f"cell {i} of {_name(notebook)} differs from {_name(source)}: run tools/build_notebooks.py"
    assert len(want) == len(got), f"{_name(notebook)} has {len(got)} cells, {_name(source)} {len(want)}"


def _output_texts(output) -> list[str]:
    texts = [output.get("text", "")] if output.get("output_type") == "stream" else []
    texts += [
        v if isinstance(v, str) else "".join(v) for k, v in output.get("data", {}).items() if k.startswith("text/")
    ]
    if output.get("output_type") == "error":
        texts += [output.get("ename", ""), output.get("evalue", ""), *output.get("traceback", [])]
    return texts


@pytest.mark.parametrize("notebook", _notebooks(), ids=_name)
def test_stored_outputs_have_no_stderr_errors_or_machine_paths(notebook):
    nb = nbformat.read(notebook, as_version=4)
    problems = []
    for i, cell in enumerate(nb.cells):
        for output in cell.get("outputs", []):
            kind = output.get("output_type")
            if kind == "error":
                problems.append(f"cell {i}: error output {output.get('ename')}: {output.get('evalue')}")
            if kind == "stream" and output.get("name") == "stderr":
                problems.append(f"cell {i}: stderr output {output.get('text', '')[:80]!r}")
            for text in _output_texts(output):
                if m := MACHINE_PATH.search(text):
                    problems.append(
                        f"cell {i}: machine path in {kind} output: {text[max(0, m.start() - 30) : m.end() + 30]!r}"
                    )
    assert problems == [], f"{_name(notebook)}:\n" + "\n".join(problems[:20])


RUN_TIME = re.compile(r"\*\*Run time:\*\* about (\d+) s on a 2-core CPU \(measured\)\.")


@pytest.mark.parametrize("notebook", _notebooks(), ids=_name)
def test_stated_run_time_is_the_measured_one_and_under_a_minute(notebook):
    import json

    record = json.loads((NOTEBOOKS / "run_times.json").read_text())
    nb = nbformat.read(notebook, as_version=4)
    stated = [int(m.group(1)) for c in nb.cells if c.cell_type == "markdown" for m in [RUN_TIME.search(c.source)] if m]
    assert stated, f"{_name(notebook)} has no run-time line '**Run time:** about N s on a 2-core CPU (measured).'"
    measured = record.get(_name(notebook))
    assert measured is not None, f"{_name(notebook)}: no measured time; run tools/execute_notebooks.sh"
    assert abs(stated[0] - max(10, round(measured, -1))) <= 10, (  # exact: both from notebooks/run_times.json
        f"{_name(notebook)} says {stated[0]} s, measured {measured} s"
    )
    assert measured <= 60, f"{_name(notebook)} takes {measured} s (over a minute)"


MAX_BYTES = 1_000_000  # issue 21: each notebook <= 1 MB with its outputs


@pytest.mark.parametrize("notebook", _notebooks(), ids=_name)
def test_notebook_is_at_most_a_megabyte_and_holds_no_frozen_widget(notebook):
    """A committed notebook stays under 1 MB, and no output is a progress widget (a saved tqdm bar reads "0%")."""
    assert notebook.stat().st_size <= MAX_BYTES, f"{_name(notebook)}: {notebook.stat().st_size:,} bytes"
    nb = nbformat.read(notebook, as_version=4)
    widgets = [
        i
        for i, cell in enumerate(nb.cells)
        for output in cell.get("outputs", [])
        if "application/vnd.jupyter.widget-view+json" in output.get("data", {})
    ]
    assert widgets == [], f"{_name(notebook)}: widget outputs in cells {widgets}"
