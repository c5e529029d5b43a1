"""Serve a built documentation site on the loopback interface and photograph it offline.

Used by the browser test of the site (``tests/test_docs_site.py``) and, as a command, to
refresh the screenshots shown in the README::

    python docs/screenshots.py build/docs/html

writes ``docs/screenshots/home.png`` and ``docs/screenshots/lesson.png``. Every request the
pages make outside the served site is blocked and listed; the command fails if there is one.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import sys
import threading
from contextlib import contextmanager
from pathlib import Path

from slingctl.dashboard.browser import launch_chromium

VIEWPORT = {"width": 1280, "height": 900}
#: file name -> (page, id of the section scrolled to the top, or None)
SHOTS = {"home.png": ("index.html", None),
         "lesson.png": ("lessons/03-designing-the-web.html", "one-knob-at-a-time-fig-6")}
OUT = Path(__file__).resolve().parent / "screenshots"


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 - the base class's name
        pass


@contextmanager
def serve(directory: Path):
    """Serve `directory` over HTTP on 127.0.0.1 (a free port); yields the base URL."""
    handler = functools.partial(_QuietHandler, directory=str(directory))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join()


@contextmanager
def offline_page(base: str):
    """A Chromium page (playwright) that may load only URLs under `base`.

    Yields ``(page, blocked)``: every request outside `base` is aborted and its URL appended
    to the list `blocked`.
    """
    from playwright.sync_api import sync_playwright

    blocked: list[str] = []

    def route(r):
        url = r.request.url
        if url.startswith(base) or url.startswith(("data:", "blob:", "about:")):
            r.continue_()
        else:
            blocked.append(url)
            r.abort()

    with sync_playwright() as p:
        browser = launch_chromium(p)
        try:
            context = browser.new_context(viewport=VIEWPORT)
            context.route("**/*", route)
            yield context.new_page(), blocked
        finally:
            browser.close()


def take_screenshots(site: Path, out: Path = OUT) -> list[Path]:
    """Photograph the pages of `SHOTS` from the built `site` into `out`; returns the files."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    with serve(site) as base, offline_page(base) as (page, blocked):
        for name, (path, section) in SHOTS.items():
            page.goto(base + path, wait_until="networkidle")
            page.wait_for_timeout(500)                     # MathJax typesets after load
            page.add_style_tag(content="#pst-back-to-top { display: none !important; }")
            if section:                                    # its heading below the top bar
                page.evaluate(f"window.scrollTo(0, document.getElementById('{section}')"
                              ".getBoundingClientRect().top + window.scrollY - 130)")
            target = out / name
            temporary = target.with_suffix(".tmp.png")
            page.screenshot(path=str(temporary))
            temporary.replace(target)
            written.append(target)
    if blocked:
        raise RuntimeError(f"the site asked for {len(blocked)} outside URLs: {blocked[:5]}")
    return written


def main(argv=None) -> int:
    """Command line: ``python docs/screenshots.py SITE``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("site", type=Path, help="the built HTML site (e.g. build/docs/html)")
    args = parser.parse_args(argv)
    if not (args.site / "index.html").is_file():
        print(f"screenshots.py: error: {args.site} has no index.html; build the docs first",
              file=sys.stderr)
        return 2
    for path in take_screenshots(args.site):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
