"""The README's results table is generated from the shipped summary, never typed."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from update_readme import render  # noqa: E402


def test_readme_claims_table_is_the_generated_one():
    text = (ROOT / "README.md").read_text()
    assert render(text) == text, "README.md's claims table is stale: run python tools/update_readme.py"
