"""One vocabulary (docs/glossary.md): every notebook and solution links to the glossary, the glossary defines
the words the course's labels use, and no retired word comes back in the course, the README, the docs, the
package's text or the shipped reports."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GLOSSARY = ROOT / "docs" / "glossary.md"

#: Retired words (the glossary's last table says what replaces each), as case-insensitive patterns.
RETIRED = {
    r"\block[- ]in\b": "lock-out",
    r"\blocked in\b": "locked out",
    r"\bfaithfully reproduc": "reproduces, with the differences of docs/fidelity.md",
    r"\b(?:tight(?:er|est)?|loos(?:e|er|est))\*?[-\s#]+(?:operating points?|rules?|thresholds?|points?|ones?|1%)": (
        "the rate: fpr=0.01; 'a lower threshold' / 'a higher rate' for the direction"
    ),
    r"\btight-threshold": "a low threshold",
}

NOTEBOOK_SOURCES = sorted((ROOT / "notebooks" / "sources").glob("*.py")) + sorted(
    (ROOT / "notebooks" / "solutions" / "sources").glob("*.py")
)


def _texts() -> list[Path]:
    """Every file a reader sees: notebooks (sources and committed .ipynb, outputs included), README, docs,
    the package's modules (docstrings, labels, errors), the shipped reports."""
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    files += NOTEBOOK_SOURCES + sorted((ROOT / "notebooks").glob("**/*.ipynb"))
    files += sorted((ROOT / "rts_tutorial").glob("**/*.py")) + sorted((ROOT / "data").glob("**/*.md"))
    return [f for f in files if f != GLOSSARY and ".ipynb_checkpoints" not in f.parts]


@pytest.mark.parametrize("path", NOTEBOOK_SOURCES, ids=lambda p: p.stem)
def test_every_notebook_links_to_the_glossary(path: Path) -> None:
    """The first markdown cell of each notebook and solution links to docs/glossary.md by a relative path
    that resolves from the notebook's folder."""
    first = path.read_text().split("# %% [markdown]", 1)[1].split("\n# %%", 1)[0]
    links = re.findall(r"\]\(([^)]*glossary\.md)\)", first)
    assert links, f"{path.name}: no link to the glossary in its first cell"
    notebook_dir = path.parent.parent  # sources/ sits beside the .ipynb it pairs with
    assert all((notebook_dir / link).resolve() == GLOSSARY for link in links), links


def test_no_retired_word_is_used() -> None:
    """No retired word in anything a reader sees (the glossary's own table of retired words excepted)."""
    found = []
    for path in _texts():
        text = path.read_text(errors="replace")
        for pattern, instead in RETIRED.items():
            for m in re.finditer(pattern, text, flags=re.IGNORECASE):
                found.append(f"{path.relative_to(ROOT)}: {m.group(0)!r} (say: {instead})")
    assert not found, "\n".join(found)


def test_glossary_defines_the_words_of_the_labels() -> None:
    """Each word the course's condition labels and CLI choices use has its glossary entry (bold)."""
    from rts_tutorial.config import BASELINE_DEFENDERS, OBJECTIVES, RECOVERY_RULES

    text = GLOSSARY.read_text()
    bold = {" ".join(w.lower().split()) for w in re.findall(r"\*\*([^*]+)\*\*", text)}
    terms = {"lock-out", "recovery rule", "objective", "operating point", "retention", "range box", "clean control"}
    terms |= {"single-step attack", "two-step attack", "paper recipe", "modern recipe", "inconclusive"}
    missing = sorted(t for t in terms if t not in bold)
    assert not missing, f"glossary lacks entries for {missing}"
    for word in (*OBJECTIVES, *RECOVERY_RULES, *BASELINE_DEFENDERS):
        assert f"`{word}`" in text or word in bold or f"{word}-objective" in bold, word
