"""The dashboard in headless Chromium: `slingctl dashboard` as a subprocess, the page driven by
playwright. A stiffer radial line raises the overshoot and moves the poles out; an
out-of-range value is refused in the page; the HTML snapshot opens offline from a file and the
PNGs download; two browser sessions keep their own designs."""

import json
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import zipfile
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright

from slingctl.dashboard import controls, tables
from slingctl.dashboard.app import GRAPHS
from slingctl.dashboard.run import analyse, preset_parameters
from slingctl.fielddata import default_field_data_path
from slingctl.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
START_TIMEOUT = 90  # s for the server to print its address
WAIT_MS = 60_000  # for the page to react
# the README's screenshot is written only on request (the suite writes nothing into the checkout):
#   SLINGCTL_SCREENSHOT=docs/dashboard.png python -m pytest tests/test_dashboard_browser.py -k stiffer
SCREENSHOT = os.environ.get("SLINGCTL_SCREENSHOT")
OVERSHOOT = "#" + "metrics--overshoot--current"
STATUS_RE = re.compile(r"serving (http://127\.0\.0\.1:\d+/)")
# |Im p| of every pole of the current run in the page's s-plane figure
POLE_FREQUENCIES = """() => document.querySelector('#splane .js-plotly-plot').data
    .filter(t => t.meta && t.meta.kind === 'poles' && t.meta.run === 'current')
    .flatMap(t => Array.from(t.y, Math.abs))"""


@pytest.fixture(scope="module")
def server(fmu_paths):
    """The address of `slingctl dashboard --port 0 --field <shared record>`, stopped after."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "slingctl", "dashboard", "--port", "0", "--fmu",
         str(fmu_paths[2]), "--field", str(default_field_data_path())],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in proc.stdout],
                     daemon=True).start()
    try:
        try:
            line = lines.get(timeout=START_TIMEOUT)
        except queue.Empty:
            pytest.fail(f"the dashboard printed no address within {START_TIMEOUT} s")
        match = STATUS_RE.search(line)
        assert match, f"unexpected first line: {line!r}"
        yield match.group(1)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def expected(fmu_paths):
    """The overshoot text the table must show for a design, from a run in this process."""
    sim = Simulator(fmu_paths[2])
    base = controls.controlled(preset_parameters(sim, "sim1"))

    def overshoot(**changes):
        run = analyse(sim, {**base, **changes})
        return tables.format_value(run.metrics.overshoot, 100, "%")
    return overshoot


def element(pattern_id):
    """CSS selector of a component with a pattern id (Dash writes it as sorted JSON)."""
    return "[id='" + json.dumps(pattern_id, sort_keys=True, separators=(",", ":")) + "']"


def box(name):
    """CSS selector of a parameter's number box."""
    return element(controls.number_id(name))


def open_page(context, url, requests=None):
    """A new page of the dashboard, once its first views are drawn; `requests` (a list)
    collects every request the page makes."""
    page = context.new_page()
    if requests is not None:
        page.on("request", requests.append)
    page.goto(url)
    page.wait_for_selector(OVERSHOOT, timeout=WAIT_MS)
    page.wait_for_function("document.querySelectorAll('#splane .js-plotly-plot').length == 1",
                           timeout=WAIT_MS)
    return page


def set_box(page, name, value):
    page.fill(box(name), str(value))
    page.press(box(name), "Enter")


def wait_for_text(page, selector, text):
    page.wait_for_function(f"document.querySelector({json.dumps(selector)}).innerText "
                           f"== {json.dumps(text)}", timeout=WAIT_MS)


def pole_frequencies(page):
    """|Im p| of every pole of the current run in the page's s-plane."""
    return page.evaluate(POLE_FREQUENCIES)


def percent(text):
    return float(text.split()[0])


def test_stiffer_radials_overshoot_more_and_out_of_range_is_refused(server, browser, expected,
                                                                    tmp_path):
    requests = []
    context = browser.new_context(viewport={"width": 1500, "height": 1350})
    page = open_page(context, server, requests)
    before = page.inner_text(OVERSHOOT)
    assert before == expected()
    poles_before = pole_frequencies(page)
    page.click("#pin")  # compare mode: Simulation 1 stays on the plots
    page.wait_for_function("document.querySelector('#status').innerText.includes('compare')",
                           timeout=WAIT_MS)

    # the log slider, by keyboard: five pages of 0.1 decade, 10**0.5 = 3.16 x Kr
    thumb = page.locator(element(controls.slider_id("radial.stiffnessScale")) + " [role=slider]")
    thumb.focus()
    for _ in range(5):
        thumb.press("PageUp")  # each step is a change: the page redraws for each
    after = expected(**{"radial.stiffnessScale": 3.16})
    wait_for_text(page, OVERSHOOT, after)
    assert float(thumb.get_attribute("aria-valuenow")) == pytest.approx(0.5)
    assert page.input_value(box("radial.stiffnessScale")) == "3.16"
    assert percent(after) > percent(before) + 20
    page.wait_for_function(f"({POLE_FREQUENCIES})().length > 0 && "
                           f"Math.max(...({POLE_FREQUENCIES})()) > {max(poles_before)}",
                           timeout=WAIT_MS)
    poles_after = pole_frequencies(page)
    assert max(poles_after) > 1.5 * max(poles_before)  # wn ~ sqrt(Kr): 1.78 x at release

    refused_at = len(requests)
    set_box(page, "radial.E", 5000)  # GPa: the FMU declares at most 1000 GPa
    page.wait_for_function("document.querySelector('#refusals').innerText.includes('refused')",
                           timeout=WAIT_MS)
    message = page.inner_text("#refusals")
    assert "5000 GPa refused" in message and "1000 GPa" in message
    container = page.locator(box("radial.E")).locator("xpath=..")  # Dash's input wrapper
    assert "refused" in container.get_attribute("class").split()
    page.wait_for_timeout(500)  # time enough for a redraw to be asked for, were it wanted
    asked = [r for r in requests[refused_at:] if "response.figure" in (r.post_data or "")]
    assert asked == []  # no redraw was asked for: nothing was sent to the FMU
    assert page.inner_text(OVERSHOOT) == after

    shot = tmp_path / "dashboard.png"
    page.screenshot(path=str(shot), full_page=False)
    if SCREENSHOT:
        shutil.copyfile(shot, SCREENSHOT)
    assert shot.read_bytes()[:4] == b"\x89PNG"
    hosts = {re.match(r"^(\w+://[^/]*)", r.url).group(1) for r in requests}
    assert hosts == {server.rstrip("/")}  # everything from the local server
    context.close()


def test_snapshot_opens_offline_from_a_file_and_pngs_download(server, browser, expected,
                                                               tmp_path):
    context = browser.new_context(accept_downloads=True)
    page = open_page(context, server)
    set_box(page, "web.dragScale", 2)
    wait_for_text(page, OVERSHOOT, expected(**{"web.dragScale": 2.0}))
    with page.expect_download(timeout=WAIT_MS) as download:
        page.click("#export-html")
    snapshot = tmp_path / "snapshot.html"
    download.value.save_as(snapshot)
    with page.expect_download(timeout=WAIT_MS) as download:
        page.click("#export-png")  # kaleido, in the server
    with zipfile.ZipFile(download.value.path()) as archive:
        assert sorted(archive.namelist()) == sorted(f"{name}.png" for name in GRAPHS)
        assert all(archive.read(name)[:4] == b"\x89PNG" for name in archive.namelist())

    requests = []
    offline = context.new_page()
    offline.on("request", lambda r: requests.append(r.url))
    offline.goto(snapshot.as_uri())
    offline.wait_for_function("document.querySelectorAll('.js-plotly-plot .main-svg').length "
                              ">= 4", timeout=WAIT_MS)
    assert expected(**{"web.dragScale": 2.0}) in offline.inner_text("body")
    assert requests and all(url.startswith("file://") for url in requests)
    assert not [url for url in requests if url.startswith(("http://", "https://"))]
    context.close()


def test_two_sessions_keep_their_own_designs(server, browser, expected):
    first, second = browser.new_context(), browser.new_context()
    a, b = open_page(first, server), open_page(second, server)
    start = expected()
    a_value = expected(**{"radial.stiffnessScale": 3.0})
    b_value = expected(**{"tension.stiffnessScale": 10.0})
    assert len({start, a_value, b_value}) == 3
    set_box(a, "radial.stiffnessScale", 3)
    set_box(b, "tension.stiffnessScale", 10)
    wait_for_text(a, OVERSHOOT, a_value)
    wait_for_text(b, OVERSHOOT, b_value)
    b_slider = b.locator(element(controls.slider_id("tension.stiffnessScale")) + " [role=slider]")
    assert b_slider.get_attribute("aria-valuenow") == "1"  # log10(10): the box moved it
    a.click("#pin")
    a.wait_for_function("document.querySelector('#status').innerText.includes('compare')",
                        timeout=WAIT_MS)
    set_box(a, "web.dragScale", 2)
    wait_for_text(a, OVERSHOOT, expected(**{"radial.stiffnessScale": 3.0, "web.dragScale": 2.0}))
    b.wait_for_timeout(500)
    assert b.inner_text(OVERSHOOT) == b_value  # b did not follow a
    assert b.input_value(box("radial.stiffnessScale")) == "1"
    assert b.input_value(box("web.dragScale")) == "1"
    assert "compare" not in b.inner_text("#status")
    pinned_in_b = b.evaluate("""() => document.querySelector('#response .js-plotly-plot').data
        .filter(t => t.meta && t.meta.run === 'pinned').length""")
    assert pinned_in_b == 0
    b.reload()  # a new page starts from Simulation 1, whatever the other session did
    b.wait_for_selector(OVERSHOOT, timeout=WAIT_MS)
    assert b.inner_text(OVERSHOOT) == start
    first.close()
    second.close()
