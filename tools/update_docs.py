"""Write the tables generated from the shipped files into the docs pages that show them, between their markers:
the claims table of the shipped results, the victim pool's claims and baselines tables and the other backdoors'
effects and claims into docs/results.md, the checks of the shipped stress run into docs/defender.md (a table the
summary lacks is left out).

    python tools/update_docs.py

tests/test_readme.py fails when a page's table differs from this output.
"""

from pathlib import Path

from rts_tutorial.experiments.backdoor_report import backdoor_claims_md, backdoor_effects_md
from rts_tutorial.experiments.claims import claims_table
from rts_tutorial.experiments.pool_report import baselines_table_md, pool_claims_table
from rts_tutorial.experiments.results import load_results
from rts_tutorial.experiments.stress import load_stress, stress_table

DOCS = Path(__file__).resolve().parent.parent / "docs"
#: The pages with generated tables.
PAGES = (DOCS / "results.md", DOCS / "defender.md")
START, END = "<!-- claims-table:start -->", "<!-- claims-table:end -->"


STRESS_START, STRESS_END = "<!-- stress-table:start -->", "<!-- stress-table:end -->"
POOL_START, POOL_END = "<!-- pool-table:start -->", "<!-- pool-table:end -->"
BASELINES_START, BASELINES_END = "<!-- baselines-table:start -->", "<!-- baselines-table:end -->"
BACKDOORS_START, BACKDOORS_END = "<!-- backdoors-table:start -->", "<!-- backdoors-table:end -->"


def _between(text: str, start: str, end: str, body: str) -> str:
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{start}\n{body}\n{end}{tail}"


def render(text: str) -> str:
    """The page's text with every table whose markers it holds regenerated from the shipped files.

    :param text: a page of docs/.
    """
    summary = load_results()["summary"]
    if START in text:
        text = _between(text, START, END, claims_table(summary))
    pool = summary.get("pool") or {}
    if POOL_START in text:
        text = _between(text, POOL_START, POOL_END, pool_claims_table(pool) if pool else "(no victim study shipped)")
    if BASELINES_START in text:
        b = pool.get("baselines")
        text = _between(text, BASELINES_START, BASELINES_END, baselines_table_md(b) if b else "(no baselines shipped)")
    if BACKDOORS_START in text:
        b = summary.get("backdoors") or {}
        shipped = any((b.get("victims") or {}).values())
        body = (
            f"{backdoor_effects_md(b)}\n\n{backdoor_claims_md(b)}"
            if shipped
            else "(no other backdoor's victim shipped)"
        )
        text = _between(text, BACKDOORS_START, BACKDOORS_END, body)
    if STRESS_START in text:
        text = _between(text, STRESS_START, STRESS_END, stress_table(load_stress()))
    return text


if __name__ == "__main__":
    for page in PAGES:
        page.write_text(render(page.read_text()))
        print("updated", page)
