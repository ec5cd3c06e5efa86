"""Write the course notebooks from their jupytext sources, keeping the outputs stored in them.

The sources are the percent-format files ``notebooks/sources/*.py`` and
``notebooks/solutions/sources/*.py``; each is paired (``formats: ipynb,sources//py:percent``) with
the ``.ipynb`` of the same stem one folder up. Edit the source, then run

    python tools/build_notebooks.py [SOURCE.py ...]

which runs ``jupytext --update --output NOTEBOOK.ipynb SOURCE.py`` for each source (all of them by
default): the notebook's cells are replaced by the source's, and the outputs of unchanged cells are
kept. Then execute the notebooks with tools/execute_notebooks.sh.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"


def sources() -> list[Path]:
    return sorted(NOTEBOOKS.glob("sources/*.py")) + sorted(NOTEBOOKS.glob("solutions/sources/*.py"))


def paired_notebook(source: Path) -> Path:
    return source.parent.parent / f"{source.stem}.ipynb"


if __name__ == "__main__":
    todo = [Path(p).resolve() for p in sys.argv[1:]] or sources()
    for src in todo:
        nb = paired_notebook(src)
        subprocess.run(
            [sys.executable, "-m", "jupytext", "--quiet", "--update", "--output", str(nb), str(src)], check=True
        )
        print("wrote", nb.relative_to(NOTEBOOKS.parent))
    orphans = sorted(
        (set(NOTEBOOKS.glob("*.ipynb")) | set(NOTEBOOKS.glob("solutions/*.ipynb")))
        - {paired_notebook(s) for s in sources()}
    )
    for nb in orphans:
        print("warning: no source for", nb.relative_to(NOTEBOOKS.parent), file=sys.stderr)
