"""Build the course website: the committed notebooks (with their committed outputs), the README, the docs and
the shipped reports, as static HTML, without executing anything.

    python tools/build_site.py                 # -> site/_build/html (open site/_build/html/index.html)
    python tools/build_site.py --out DIR       # elsewhere: DIR/html (DIR also holds the build's caches)
    python -m http.server -d site/_build/html  # serve it at http://localhost:8000
    python tools/build_site.py --screenshot site/screenshot.png   # and photograph one page (headless Chromium)

Sphinx with myst-nb (``site/conf.py``): the notebooks are read as they are committed
(``nb_execution_mode = "off"``), so the site shows their committed outputs (as last executed by
``tools/execute_notebooks.sh``; CI re-executes every notebook with nbval and checks its asserts, not the stored
outputs); every warning (a broken toctree entry, a missing image, a page left out of the table of contents)
fails the build, and every build reads every page afresh (``-E``).
``tests/test_site.py`` builds it and opens every page in headless Chromium.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SITE = ROOT / "site"
DEFAULT_OUT = SITE / "_build"


def build(out: Path = DEFAULT_OUT) -> Path:
    """Build the site into ``out/html`` (warnings are errors) and return the path of its front page.

    Everything the build writes stays inside ``out``: the HTML, Sphinx's doctrees and myst-nb's
    ``jupyter_execute`` folder (which myst-nb puts beside the HTML folder).

    :param out: the build folder (created; an earlier build there is rebuilt from scratch, ``-E``).
    """
    html = Path(out) / "html"
    cmd = [sys.executable, "-m", "sphinx", "-b", "html", "-c", str(SITE), "-W", "--keep-going", "-q", "-E"]
    subprocess.run([*cmd, "-d", str(Path(out) / "doctrees"), str(ROOT), str(html)], check=True, cwd=ROOT)
    return html / "index.html"


#: The page ``--screenshot`` photographs: the single-step lesson, with its clip and figures.
SCREENSHOT_PAGE = "notebooks/03_single_step_attack.html"


def chromium() -> str | None:
    """The Chromium executable on this machine, if any (Debian: ``apt-get install -y chromium``)."""
    import shutil

    for name in ("chromium", "chromium-browser", "google-chrome"):
        if found := shutil.which(name):
            return found
    return None


def screenshot(site: Path, png: Path, page_path: str = SCREENSHOT_PAGE) -> Path:
    """Photograph one page of a built site in headless Chromium (1280 x 1600, the top of the page).

    :param site: the built site.
    :param png: where the PNG goes.
    :param page_path: the page, relative to the site.
    """
    from playwright.sync_api import sync_playwright

    executable = chromium()
    if executable is None:
        raise SystemExit("--screenshot needs Chromium (apt-get install -y chromium)")
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=executable, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 1600})
        page.goto((site / page_path).resolve().as_uri(), wait_until="load")
        page.screenshot(path=str(png))
        browser.close()
    return png


def main(argv: list[str] | None = None) -> int:
    """The command line: ``--out DIR``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"build folder, HTML in OUT/html (default: {DEFAULT_OUT})"
    )
    parser.add_argument("--screenshot", type=Path, help=f"also photograph {SCREENSHOT_PAGE} into this PNG")
    args = parser.parse_args(argv)
    if args.out.exists() and not args.out.is_dir():
        parser.error(f"argument --out: {str(args.out)!r} is a file; expected a folder to build the site into")
    if args.screenshot is not None and args.screenshot.suffix != ".png":
        parser.error(f"argument --screenshot: {str(args.screenshot)!r}; expected a path ending in .png")
    front = build(args.out)
    print(front)
    if args.screenshot is not None:
        print(screenshot(front.parent, args.screenshot))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
