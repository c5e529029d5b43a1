"""Photograph the dashboard for the README: an explicit command, never run by the tests.

::

    python -m slingctl.dashboard.screenshots            # writes into docs/
    python -m slingctl.dashboard.screenshots --out DIR

writes ``dashboard.png`` (the Step response tab, Simulation 1, one run pinned and the radial
lines three times stiffer), ``teaching.png`` (the Teaching tab at the challenge start: the
response beside the targets) and ``teaching-splane.png`` (its second-order requirements, the
allowed region and the hints). It serves the page from this process on the loopback interface
and drives headless Chromium (playwright) as the browser tests do.
"""

from __future__ import annotations

import argparse
import json
import logging
import threading
from pathlib import Path

from werkzeug.serving import make_server

from .app import Dashboard, create_app
from .browser import launch_chromium
from .controls import number_id

OUT = Path(__file__).resolve().parents[2] / "docs"
WAIT_MS = 60_000


def _selector(pattern_id: dict) -> str:
    return "[id='" + json.dumps(pattern_id, sort_keys=True, separators=(",", ":")) + "']"


def _settle(page) -> None:
    page.wait_for_load_state("networkidle")
    page.wait_for_timeout(2000)  # plotly.js draws after the last answer


def take(out: Path) -> list[Path]:
    """Write the three screenshots into `out`; returns their paths."""
    from playwright.sync_api import sync_playwright
    logging.getLogger("werkzeug").setLevel(logging.WARNING)
    server = make_server("127.0.0.1", 0, create_app(Dashboard()).server, threaded=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_port}/"
    paths = [out / "dashboard.png", out / "teaching.png", out / "teaching-splane.png"]
    try:
        with sync_playwright() as p:
            browser = launch_chromium(p)
            page = browser.new_page(viewport={"width": 1500, "height": 1100})
            page.goto(url)
            page.wait_for_selector("#metrics--overshoot--current", timeout=WAIT_MS)
            page.click("#pin")
            box = _selector(number_id("radial.stiffnessScale"))
            page.fill(box, "3")
            page.press(box, "Enter")
            _settle(page)
            page.click("header")  # leave the box, back to the top of the page
            page.evaluate("window.scrollTo(0, 0)")
            page.screenshot(path=str(paths[0]))
            page.locator("#tabs .tab", has_text="Teaching").click()
            page.click("#unpin")
            page.click(_selector({"role": "lesson", "name": "start"}))
            _settle(page)
            page.click("#pin")
            page.click(_selector({"role": "lesson", "name": "solution"}))
            _settle(page)
            page.locator(".teaching").screenshot(path=str(paths[1]))
            page.locator("#teach-splane").locator("xpath=../..").screenshot(
                path=str(paths[2]))
            browser.close()
    finally:
        server.shutdown()
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help="folder (default: docs/)")
    args = parser.parse_args(argv)
    for path in take(args.out):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
