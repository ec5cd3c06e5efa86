"""The course website (``tools/build_site.py``): it builds without a warning, and every page opens in headless
Chromium without a console error, with every image loaded and every internal link resolving.

Needs Sphinx and myst-nb (environment.txt), Playwright's Python package (environment.txt) and a Chromium
(Debian: ``apt-get install -y chromium``; ``.ci/run`` installs it). Without a Chromium the browser test is
skipped with that reason, unless ``RTS_REQUIRE_BROWSER=1`` (set by CI), where it fails.
"""

from __future__ import annotations

import functools
import http.server
import os
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urldefrag, urljoin, urlparse

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from build_site import build, chromium  # noqa: E402

#: The pages the site must have (besides Sphinx's own index and search pages).
PAGES = (
    "site/index.html",
    "README.html",
    *(f"docs/{p.stem}.html" for p in sorted((ROOT / "docs").glob("*.md"))),
    "data/results/report.html",
    "data/stress/stress.html",
    *(f"notebooks/{p.stem}.html" for p in sorted((ROOT / "notebooks").glob("*.ipynb"))),
    *(f"notebooks/solutions/{p.stem}.html" for p in sorted((ROOT / "notebooks" / "solutions").glob("*.ipynb"))),
)


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site, built once for this module into a temporary folder."""
    out = tmp_path_factory.mktemp("site")
    front = build(out)
    written = sorted(p.name for p in out.iterdir())
    assert written == ["doctrees", "html", "jupyter_execute"], f"the build folder holds {written}"
    return front.parent


@pytest.fixture(scope="module")
def served(site: Path) -> Iterator[str]:
    """The built site served over HTTP on a free local port (what ``python -m http.server`` does)."""
    handler = functools.partial(_QuietHandler, directory=str(site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 (the base class's name)
        """No request log on stderr."""


def test_site_has_every_page(site: Path) -> None:
    """Every notebook, solution, doc and report is a page; the front page leads to the course."""
    missing = [p for p in PAGES if not (site / p).is_file()]
    assert not missing, f"pages missing from the site: {missing}"
    assert "url=site/index.html" in (site / "index.html").read_text()
    assert (site / "_images" / "late_single_step.gif").is_file(), "03's clip is missing"


def test_every_page_loads_in_chromium(site: Path, served: str) -> None:
    """Each page opens without a console error or an uncaught exception, every <img> has loaded (non-zero
    natural width), and every link inside the site reaches a page that exists, with its #anchor."""
    executable = chromium()
    if executable is None:
        if os.environ.get("RTS_REQUIRE_BROWSER") == "1":
            pytest.fail("RTS_REQUIRE_BROWSER=1 but no Chromium is installed (apt-get install -y chromium)")
        pytest.skip("no Chromium on this machine (apt-get install -y chromium)")
    from playwright.sync_api import sync_playwright

    problems: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=executable, args=["--no-sandbox"])
        page = browser.new_page()
        page.route(lambda url: not url.startswith(served), lambda route: route.abort())
        page.on("console", lambda m: _console(m, served, page.url, problems))
        page.on("pageerror", lambda e: problems.append(f"{page.url}: exception: {e}"))
        links: set[str] = set()
        for path in PAGES:
            response = page.goto(served + path, wait_until="networkidle")  # late console errors land here too
            if response is None or response.status != 200:
                problems.append(f"{path}: HTTP {None if response is None else response.status}")
                continue
            broken = page.eval_on_selector_all(
                "img", "els => els.filter(e => !(e.complete && e.naturalWidth > 0)).map(e => e.src)"
            )
            problems += [f"{path}: image not loaded: {src}" for src in broken]
            hrefs = page.eval_on_selector_all("a[href]", "els => els.map(e => e.getAttribute('href'))")
            links |= {urljoin(served + path, h) for h in hrefs if h and not h.startswith(("mailto:", "javascript:"))}
        browser.close()
    problems += _broken_links(site, served, links)
    assert not problems, "\n".join(problems[:40])


def _console(message: Any, served: str, url: str, problems: list[str]) -> None:
    """A console error is a problem unless it is a refused request to a host outside the site (MathJax's and
    the widgets' CDNs: the site needs them online, for maths and widgets only)."""
    source = (message.location or {}).get("url", "")
    if message.type == "error" and not (source and not source.startswith(served)):
        problems.append(f"{url}: console: {message.text}")


def _broken_links(site: Path, served: str, links: set[str]) -> list[str]:
    """Links inside the site whose file is missing, or whose ``#anchor`` is no id on the target page."""
    problems = []
    for link in sorted(links):
        if not link.startswith(served):
            continue  # outside the site (arXiv, GitHub, ...): not ours to check offline
        url, anchor = urldefrag(link)
        rel = urlparse(url).path.lstrip("/") or "index.html"
        target = site / rel
        if target.is_dir():
            target = target / "index.html"
        if not target.is_file():
            problems.append(f"broken link: {link}")
        elif anchor and target.suffix == ".html" and f'id="{anchor}"' not in target.read_text(errors="replace"):
            problems.append(f"missing anchor: {link}")
    return problems
