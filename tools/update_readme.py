"""Write the claims table of the shipped results into README.md (between the claims-table markers).

    python tools/update_readme.py

tests/test_readme.py fails when the README's table differs from this output.
"""

from pathlib import Path

from rts_tutorial.experiments.report import claims_table
from rts_tutorial.experiments.results import load_results

README = Path(__file__).resolve().parent.parent / "README.md"
START, END = "<!-- claims-table:start -->", "<!-- claims-table:end -->"


def render(text: str) -> str:
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{START}\n{claims_table(load_results()['summary'])}\n{END}{tail}"


if __name__ == "__main__":
    README.write_text(render(README.read_text()))
    print("updated", README)
