"""Sphinx configuration of the course website (``python tools/build_site.py``).

The site is built from the committed notebooks *without executing them* (``nb_execution_mode = "off"``):
what a reader sees is their committed outputs, as last executed by ``tools/execute_notebooks.sh`` (CI
re-executes every notebook with nbval and checks its asserts; it does not compare the stored outputs).
The source directory is the repository root and only the files in ``include_patterns`` are pages, so the
README, the docs, the notebooks and the shipped reports are read where they live (no copies to go stale).
"""

project = "rts-tutorial"
author = "rts-tutorial"
copyright = "2026, rts-tutorial"

extensions = ["myst_nb"]
root_doc = "site/index"
include_patterns = [
    "site/*.md",
    "README.md",
    "docs/*.md",
    "notebooks/*.ipynb",
    "notebooks/solutions/*.ipynb",
    "data/results/report.md",
    "data/stress/stress.md",
]
exclude_patterns = ["site/_build", ".ci", "runs", "**/.ipynb_checkpoints"]

# Notebooks: never executed here; their committed outputs are the page.
nb_execution_mode = "off"
nb_output_stderr = "remove"
# Markdown a cell displays (tables of live numbers) is rendered as MyST, which has tables; CommonMark has none.
nb_render_markdown_format = "myst"
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]

html_theme = "sphinx_book_theme"
html_title = "RTS: Recover Triggered States, as a course"
html_theme_options = {"show_toc_level": 2}
# A set colour mode (an unset one makes the theme log a console error on every page).
html_context = {"default_mode": "light"}
html_static_path: list[str] = []
# The front page of the output folder: a redirect to site/index.html (the root document lives in site/).
html_extra_path = ["extra"]
