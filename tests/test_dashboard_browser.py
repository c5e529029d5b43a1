"""The dashboard in headless Chromium: `slingctl dashboard` as a subprocess, the page driven by
playwright. A stiffer radial line raises the overshoot and moves the poles out; an
out-of-range value is refused in the page; the HTML snapshot opens offline from a file and the
PNGs download; two browser sessions keep their own designs. Issue 14: the validity banner, a
failed launch greyed out with its reason, the snapshot's figures inside their cells, the Teaching
tab's response, requirements, region, hints and predict-then-reveal. A slow answer never undoes a
newer one (one launch held on an in-process server while the page asks for the next)."""

import json
import queue
import re
import subprocess
import sys
import threading
import zipfile
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright
from werkzeug.serving import make_server
from processes import stop

from slingctl.dashboard import controls, tables, teaching, teachview
from slingctl.dashboard.app import Dashboard, create_app
from slingctl.dashboard.browser import launch_chromium
from slingctl.dashboard.run import analyse, preset_parameters
from slingctl.fielddata import default_field_data_path
from slingctl.simulator import Simulator

#: The figures of the page's PNG download.
GRAPHS = ("response", "splane", "path", "forces", "teach-response", "teach-splane")
ROOT = Path(__file__).resolve().parents[1]
START_TIMEOUT = 90  # s for the server to print its address
WAIT_MS = 60_000  # for the page to react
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
        stop([proc], timeout=10)


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        chromium = launch_chromium(p)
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
    answers = [r.response().text() for r in requests[refused_at:]
               if "_dash-update-component" in r.url and r.response() is not None]
    assert answers  # the boxes were read by the server ...
    for answer in answers:  # ... which redrew nothing and kept the design: no launch ran
        assert '"figure"' not in answer and '"design"' not in answer
    assert page.inner_text(OVERSHOOT) == after

    shot = tmp_path / "dashboard.png"
    page.screenshot(path=str(shot), full_page=False)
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


# --- issue 14 -----------------------------------------------------------------------------------

def tab(page, label):
    page.locator("#tabs .tab", has_text=label).click()


def test_reference_drag_x20_shows_the_validity_banner(server, browser, expected):
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = open_page(context, server)
    set_box(page, "web.dragScale", 20)
    wait_for_text(page, OVERSHOOT, expected(**{"web.dragScale": 20.0}))
    page.wait_for_function("document.querySelector('#message').className.includes('invalid')",
                           timeout=WAIT_MS)
    reason = page.inner_text("#message-reason")
    assert "past a radial anchor" in reason and "Lre = 33.95 mm" in reason
    assert "energy" in reason and "dissipated energy goes negative" in reason
    assert "drag opposes the velocity vector" in page.inner_text("#message-advice")
    # the advice names a control that is on the page: switching it on clears the banner
    page.get_by_label("drag opposes the velocity vector").check()
    page.wait_for_function("document.querySelector('#message').innerText === ''",
                           timeout=WAIT_MS)
    context.close()


def test_a_failed_launch_greys_every_view_and_says_why(server, browser, expected):
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = open_page(context, server)
    before = page.inner_text(OVERSHOOT)
    set_box(page, "web.dragScale", 1000)
    page.wait_for_function("document.querySelector('#message').className.includes('invalid')",
                           timeout=WAIT_MS)
    set_box(page, "radial.stiffnessScale", 0.01)
    page.wait_for_function("document.querySelector('#views').className.includes('stale')",
                           timeout=WAIT_MS)
    assert "the launch failed" in page.inner_text("#message-reason")
    assert "undo the last change" in page.inner_text("#message-advice")
    assert "failed" in page.get_attribute("#message", "class")
    content = page.locator("#views .tab-content, #views #tabs-content").first
    assert content.evaluate("e => Number(getComputedStyle(e).opacity)") < 0.5
    assert content.evaluate("e => getComputedStyle(e).filter").startswith("grayscale")
    assert page.is_visible("#" + controls.STOP_ID)  # the run's controls are on the page
    set_box(page, "radial.stiffnessScale", 1)
    wait_for_text(page, OVERSHOOT, expected(**{"web.dragScale": 1000.0}))
    page.wait_for_function("!document.querySelector('#views').className.includes('stale')",
                           timeout=WAIT_MS)
    assert page.inner_text(OVERSHOOT) != before
    set_box(page, "web.dragScale", 1)
    page.fill("#" + controls.STOP_ID, "300")
    page.press("#" + controls.STOP_ID, "Enter")
    page.wait_for_function("""() => { const d = document.querySelector('#response .js-plotly-plot')
        .data.find(t => t.meta && t.meta.kind === 'y' && t.meta.run === 'current');
        return d && Math.max(...d.x) > 299; }""", timeout=WAIT_MS)
    context.close()


@pytest.mark.parametrize("width", [1500, 1100])
def test_snapshot_figures_fit_their_cells(server, browser, width, tmp_path):
    context = browser.new_context(accept_downloads=True, viewport={"width": width,
                                                                   "height": 1000})
    page = open_page(context, server)
    with page.expect_download(timeout=WAIT_MS) as download:
        page.click("#export-html")
    snapshot = tmp_path / "snapshot.html"
    download.value.save_as(snapshot)
    offline = context.new_page()
    offline.goto(snapshot.as_uri())
    offline.wait_for_function("document.querySelectorAll('.js-plotly-plot .main-svg').length "
                              ">= 4", timeout=WAIT_MS)
    offline.wait_for_timeout(500)
    boxes = offline.evaluate("""() => [...document.querySelectorAll('.grid > div')].map(cell => {
        const c = cell.getBoundingClientRect();
        return {cell: [c.left, c.right], svgs: [...cell.querySelectorAll('.main-svg')]
                .map(s => { const b = s.getBoundingClientRect(); return [b.left, b.right]; })};
    })""")
    assert len(boxes) == len(GRAPHS)  # every tab's figures, the Teaching tab's too
    for box_ in boxes:
        left, right = box_["cell"]
        assert right - left > 300
        for svg_left, svg_right in box_["svgs"]:
            assert left - 0.5 <= svg_left and svg_right <= right + 0.5
    assert offline.evaluate("document.documentElement.scrollWidth") <= width
    context.close()


def test_splane_labels_do_not_collide(server, browser):
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = open_page(context, server)
    rects = page.evaluate("""() => [...document.querySelectorAll('#splane .annotation-text')]
        .map(a => { const r = a.getBoundingClientRect();
                    return [r.left, r.top, r.right, r.bottom]; })""")
    assert len(rects) >= 6
    for i, a in enumerate(rects):
        for b in rects[i + 1:]:
            overlap = min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1])
            assert not overlap, (a, b)
    context.close()


TICK_LABELS_INSIDE = """(ids) => ids.map(id => {
    const svg = document.querySelector('#' + id + ' .main-svg').getBoundingClientRect();
    const labels = [...document.querySelectorAll(['.xtick', '.ytick', '.y2tick']
                                                 .map(c => '#' + id + ' ' + c + ' text'))]
        .map(t => t.getBoundingClientRect()).filter(r => r.width > 0);
    return [id, labels.length, labels.every(r => r.left >= svg.left - 0.5 &&
        r.right <= svg.right + 0.5 && r.top >= svg.top - 0.5 && r.bottom <= svg.bottom + 0.5)];
})"""


def test_tick_labels_lie_inside_their_figures(server, browser):
    """The axes let tick labels overflow (plotly.js does not measure them to hide any), so
    automargin must keep every one inside its figure, in the six figures of the three tabs."""
    context = browser.new_context(viewport={"width": 1100, "height": 1000})
    page = open_page(context, server)
    set_box(page, "web.dragScale", 3)   # a creeping run: a longer time axis, other poles
    page.wait_for_timeout(1500)
    shown = page.evaluate(TICK_LABELS_INSIDE, ["response", "splane"])
    tab(page, "Motion")
    page.wait_for_function("document.querySelectorAll('#forces .js-plotly-plot').length == 1",
                           timeout=WAIT_MS)
    page.wait_for_timeout(1000)
    shown += page.evaluate(TICK_LABELS_INSIDE, ["path", "forces"])
    tab(page, "Teaching")
    page.wait_for_function("document.querySelectorAll('#teach-splane .js-plotly-plot').length "
                           "== 1", timeout=WAIT_MS)
    page.wait_for_timeout(1000)
    shown += page.evaluate(TICK_LABELS_INSIDE, ["teach-response", "teach-splane"])
    assert len(shown) == 6
    for name, count, all_inside in shown:
        assert count >= 8, name
        assert all_inside, name
    context.close()


def test_the_page_keeps_the_browsers_own_trim_and_number_parsing(server, browser):
    """Dash's polyfill replaces them with slower regular-expression versions; the page puts
    the browser's own back (plotly.js parses every colour with them)."""
    context = browser.new_context()
    page = open_page(context, server)
    natives = page.evaluate("""() => [String.prototype.trim, String.prototype.trimEnd,
        parseInt, parseFloat, Number.parseInt].map(f => String(f).includes("[native code]"))""")
    assert natives == [True] * 5
    assert page.evaluate("[' 12 '.trim(), parseInt('08'), parseFloat(' -0.5')]") == [
        "12", 8, -0.5]
    context.close()


def test_a_change_on_the_teaching_tab_is_one_round_trip(server, browser):
    """The hint's Apply button is drawn anew (or removed) with each redraw, which fires its
    callback with nothing clicked; it runs in the browser, and the Search button is part of
    the page (a button drawn anew would fire the search), so a change asks the server once."""
    context = browser.new_context(viewport={"width": 1500, "height": 1300})
    requests = []
    page = open_page(context, server, requests)
    tab(page, "Teaching")
    page.wait_for_selector("#" + teachview.HINT_SEARCH_ID, timeout=WAIT_MS)
    page.click("#" + teachview.HINT_SEARCH_ID)
    page.wait_for_selector("#hints button.apply", timeout=WAIT_MS)
    page.wait_for_timeout(1000)
    updates = [r for r in requests if "_dash-update-component" in r.url]
    before = len(updates)
    set_box(page, "web.dragScale", 1.3)
    page.wait_for_function("document.querySelector('#status').innerText.length > 0",
                           timeout=WAIT_MS)
    page.wait_for_timeout(2000)
    updates = [r for r in requests if "_dash-update-component" in r.url][before:]
    assert len(updates) == 1
    assert "design.data" in updates[0].post_data   # the redraw's
    context.close()


def test_teaching_tab_hints_and_predict_then_reveal(server, browser, fmu_paths):
    sim = Simulator(fmu_paths[2])
    context = browser.new_context(viewport={"width": 1500, "height": 1300})
    page = open_page(context, server)
    tab(page, "Teaching")
    page.click(element({"role": "lesson", "name": "start"}))
    page.wait_for_function("document.querySelector('#teach-response .js-plotly-plot') && "
                           "document.querySelector('#targets--overshoot--value')",
                           timeout=WAIT_MS)
    start = controls.controlled(preset_parameters(sim, "consistent"))
    run = analyse(sim, start)
    wait_for_text(page, "#targets--overshoot--value",
                  f"{run.metrics.overshoot * 100:.2f} %")
    y = page.evaluate("""() => document.querySelector('#teach-response .js-plotly-plot').data
        .find(t => t.meta.kind === 'y' && t.meta.run === 'current').y.length""")
    assert y > 100  # y(t) is drawn beside the targets
    assert "ζ ≥ 0.59" in page.inner_text("#requirements--overshoot--requirement")
    region = page.evaluate("""() => document.querySelector('#teach-splane .js-plotly-plot')
        .data.filter(t => t.meta.kind === 'region' && t.fill === 'toself').length""")
    assert region == 1
    assert page.locator("#teach-splane .js-fill").count() >= 1  # drawn, shaded

    # the hint: `slingctl design`'s nearest design; applied, every target is met (issue 26
    # item 5: the old single-knob hints cycled) and nothing is left to hint
    page.click("#" + teachview.HINT_SEARCH_ID)
    page.wait_for_selector("#hint-text", timeout=WAIT_MS)
    hint = page.inner_text("#hint-text")
    assert "tension-line stiffness" in hint and "at the cost of" in hint
    announced = float(re.search(r"overshoot [\d.]+ % → ([\d.]+) %", hint).group(1))
    page.locator("#hints button.apply").click()
    page.wait_for_function("document.querySelector('#targets').innerText"
                           ".includes('3 of 3 met')", timeout=WAIT_MS)
    wait_for_text(page, "#hints", "Every target is met.")
    shown = percent(page.inner_text("#targets--overshoot--value"))
    assert shown == pytest.approx(announced, abs=0.006) and shown < 10
    announced = f"{shown:.1f}"

    # predict, then reveal
    page.get_by_label("predict, then reveal").check()
    page.wait_for_function("document.querySelector('#prediction').innerText.includes('Reveal')",
                           timeout=WAIT_MS)
    assert page.inner_text("#targets--overshoot--value") == "?"
    page.fill("#predict-overshoot", "20")
    page.fill("#predict-settling", "30")
    page.click("#reveal")
    page.wait_for_function("document.querySelector('#prediction').innerText"
                           ".startsWith('Revealed')", timeout=WAIT_MS)
    text = page.inner_text("#prediction")
    assert f"overshoot: predicted 20 %, actual {announced} %, error " \
        f"{20 - float(announced):+.1f} pp" in text
    assert "settling: predicted 30 ms" in text
    context.close()


def test_predict_mode_hides_the_run_on_every_tab(server, browser):
    """Issue 26 item 9: "predict, then reveal" hid only the Teaching tab; the Step response
    tab's plot and tables and the root locus showed the answer."""
    context = browser.new_context(viewport={"width": 1500, "height": 1300})
    page = open_page(context, server)
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    tab(page, "Teaching")
    page.wait_for_selector("#teach-splane .js-plotly-plot", timeout=WAIT_MS)
    page.get_by_label("predict, then reveal").check()
    page.wait_for_function("document.querySelector('#prediction').innerText.includes('Reveal')",
                           timeout=WAIT_MS)
    shown_kinds = """(id) => document.querySelector('#' + id + ' .js-plotly-plot').data
        .filter(t => t.meta && t.meta.run === 'current' && t.visible !== false)
        .map(t => t.meta.kind)"""
    assert "locus" not in page.evaluate(shown_kinds, "teach-splane")
    tab(page, "Step response")
    page.wait_for_function(f"!({shown_kinds})('response').includes('y')", timeout=WAIT_MS)
    assert set(page.evaluate(shown_kinds, "response")) <= {"axis"}
    assert set(page.evaluate(shown_kinds, "splane")) <= {"zeta-grid", "wn-grid", "axis"}
    assert page.locator(OVERSHOOT).count() == 0
    assert "Hidden until Reveal" in page.inner_text("#metrics")
    tab(page, "Motion")
    page.wait_for_selector("#path .js-plotly-plot", timeout=WAIT_MS)
    page.wait_for_timeout(500)
    assert set(page.evaluate(shown_kinds, "path")) <= {"axis"}
    tab(page, "Teaching")
    page.click("#reveal")
    tab(page, "Step response")
    page.wait_for_selector(OVERSHOOT, timeout=WAIT_MS)
    assert "y" in page.evaluate(shown_kinds, "response")
    assert page.is_checked("#" + teachview.PREDICT_ID + " input")  # the mode outlives tabs
    assert not errors
    context.close()


# --- answers applied in the order asked ----------------------------------------------------------

class HeldDashboard(Dashboard):
    """A dashboard whose redraw of one chosen web-drag multiple waits for the test's release,
    so that the page's next request overtakes it (a slow launch, made deterministic)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.held = None
        self.arrived, self.release = threading.Event(), threading.Event()

    def hold(self, drag):
        """Hold the next redraw of drag multiple `drag` until :attr:`release` is set."""
        self.arrived.clear()
        self.release.clear()
        self.held = drag

    def redraw(self, design, *args, **kwargs):
        if design["web.dragScale"] == self.held:
            self.held = None
            self.arrived.set()
            assert self.release.wait(WAIT_MS / 1e3)
        return super().redraw(design, *args, **kwargs)


@pytest.fixture(scope="module")
def held(fmu_paths):
    """(address, dashboard) of the app of a :class:`HeldDashboard`, served in this process."""
    dashboard = HeldDashboard(Simulator(fmu_paths[2]))
    server = make_server("127.0.0.1", 0, create_app(dashboard).server, threaded=True)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_port}/", dashboard
    dashboard.release.set()
    server.shutdown()
    thread.join()


def overtake(page, dashboard, drag, then):
    """Ask for drag multiple `drag` (held on the server), then do `then` while it is held."""
    dashboard.hold(drag)
    set_box(page, "web.dragScale", drag)
    assert dashboard.arrived.wait(WAIT_MS / 1e3)
    then()


def test_a_slow_answer_never_undoes_a_newer_one(held, browser, expected):
    url, dashboard = held
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = open_page(context, url)
    newer = expected(**{"web.dragScale": 3.0})
    older = expected(**{"web.dragScale": 2.0})
    assert newer != older

    def ask_for_newer():
        set_box(page, "web.dragScale", 3)
        wait_for_text(page, OVERSHOOT, newer)  # answered while the older call is held
        dashboard.release.set()

    overtake(page, dashboard, 2, ask_for_newer)
    # the older answer arrives last: it is dropped (counted) or, were it applied, shown
    page.wait_for_function(f"(window.slingctlAnswers && window.slingctlAnswers.dropped > 0) || "
                           f"document.querySelector({json.dumps(OVERSHOOT)}).innerText != "
                           f"{json.dumps(newer)}", timeout=WAIT_MS)
    assert page.inner_text(OVERSHOOT) == newer
    assert page.input_value(box("web.dragScale")) == "3"
    context.close()


def test_a_refusal_does_not_stop_the_last_accepted_design_from_being_drawn(held, browser,
                                                                          expected):
    url, dashboard = held
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = open_page(context, url)

    def refuse():
        set_box(page, "radial.E", 5000)  # refused at once, while the accepted change is held
        page.wait_for_function("document.querySelector('#refusals').innerText"
                               ".includes('refused')", timeout=WAIT_MS)
        dashboard.release.set()

    overtake(page, dashboard, 4, refuse)
    wait_for_text(page, OVERSHOOT, expected(**{"web.dragScale": 4.0}))  # its views are drawn
    assert "5000 GPa refused" in page.inner_text("#refusals")  # ... and the refusal stays
    container = page.locator(box("radial.E")).locator("xpath=..")
    assert "refused" in container.get_attribute("class").split()
    context.close()


# --- issue 26 item 1: the page shows the design it plotted -----------------------------------

KNOBS = ("radial.stiffnessScale", "tension.stiffnessScale", "web.dragScale")
EDITED = (*KNOBS, "radial.E")
#: Values typed in the random sequences: the box's display unit; negative ones and 20000 lie
#: outside every edited parameter's declared range (refused).
TYPED = (0.5, 2, 3, 5, 0.25, 1, 1.5, -5, 20000)
CONTROLS_BY_NAME = {c.name: c for c in controls.CONTROLS}


class PageModel:
    """What the page must show after a sequence of actions: the boxes as typed, the refused
    ones, and the last accepted design (every box and switch, display units)."""

    def __init__(self, sim, preset="sim1"):
        self.sim, self.variables = sim, sim.variables
        self.load(preset)

    def load(self, preset, multiples=None):
        shown = controls.display_values(preset_parameters(self.sim, preset))
        self.preset = preset
        self.boxes = {**shown["numbers"], **(multiples or {})}
        self.switches = sorted(shown["switches"])
        self.refused = set()
        self.design = dict(self.boxes)

    def type(self, name, value):
        self.boxes[name] = value
        info, control = self.variables[name], CONTROLS_BY_NAME[name]
        si = controls.to_si(control, value)
        if info.min <= si <= info.max:
            self.refused.discard(name)
        else:
            self.refused.add(name)
        if not self.refused:
            self.design = dict(self.boxes)

    def cli_args(self):
        """`slingctl metrics` options of the accepted design (SI values, every control)."""
        args = ["--preset", "sim1"]
        for name, value in self.design.items():
            args += ["--set", f"{name}={controls.to_si(CONTROLS_BY_NAME[name], value)!r}"]
        for name, _ in controls.SWITCHES:
            args += ["--set", f"{name}={'true' if name in self.switches else 'false'}"]
        return args


class Settled:
    """Counts the page's callback requests, to wait until every answer has arrived."""

    def __init__(self, page):
        self.page, self.pending = page, 0
        page.on("request", lambda r: self._count(r, 1))
        page.on("requestfinished", lambda r: self._count(r, -1))
        page.on("requestfailed", lambda r: self._count(r, -1))

    def _count(self, request, step):
        if "_dash-update-component" in request.url:
            self.pending += step

    def wait(self, quiet_ms=600):
        quiet = 0
        for _ in range(WAIT_MS // 100):
            self.page.wait_for_timeout(100)
            quiet = quiet + 100 if self.pending == 0 else 0
            if quiet >= quiet_ms:
                return
        pytest.fail("the page's requests did not settle")


def cli_metrics(fmu, args):
    """Interpolated metrics and validity of `slingctl metrics ... --json` at the page's grid."""
    proc = subprocess.run([sys.executable, "-m", "slingctl", "metrics", "--fmu", str(fmu),
                           "--output-interval", "0.25ms", "--json", *args], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    out = json.loads(proc.stdout)
    metrics = {k: float("nan") if v is None else v for k, v in out["model"]["interpolated"].items()}
    return metrics, out["validity"]["valid"]


def slider_place(page, name):
    thumb = page.locator(element(controls.slider_id(name)) + " [role=slider]")
    return float(thumb.get_attribute("aria-valuenow"))


CURRENT_Y_MAX = """() => { const d = document.querySelector('#response .js-plotly-plot').data
    .find(t => t.meta && t.meta.kind === 'y' && t.meta.run === 'current');
    return Math.max(...d.y); }"""


def assert_page_shows(page, model, fmu, cache):
    """Boxes, refusal marks, sliders, the preset, the metrics table and the plotted y(t)
    against the model, and the table and plot against `slingctl metrics` of its design."""
    for name, value in model.boxes.items():
        assert float(page.input_value(box(name))) == pytest.approx(value, rel=1e-12), name
        classes = page.locator(box(name)).locator("xpath=..").get_attribute("class").split()
        assert ("refused" in classes) == (name in model.refused), name
    assert (page.inner_text("#refusals").strip() != "") == bool(model.refused)
    for name in KNOBS:  # a slider stands at its accepted box, or at the plotted design
        value = model.boxes[name] if name not in model.refused else model.design[name]
        assert slider_place(page, name) == pytest.approx(controls.slider_position(value),
                                                         abs=0.006), name
    shown_preset = page.inner_text("#" + controls.PRESET_ID).strip()
    assert shown_preset == controls.PRESET_LABELS[model.preset]
    key = tuple(model.cli_args())
    if key not in cache:
        cache[key] = cli_metrics(fmu, model.cli_args())
    metrics, _ = cache[key]
    assert page.inner_text(OVERSHOOT) == tables.format_value(metrics["overshoot"], 100, "%")
    assert page.inner_text("#metrics--rise_time--current") == tables.format_value(
        metrics["rise_time"], 1e3, "ms")
    assert page.evaluate(CURRENT_Y_MAX) == pytest.approx(metrics["peak"] * 1e3, rel=2e-3)


def choose_preset(page, preset):
    page.click("#" + controls.PRESET_ID)
    page.get_by_role("option", name=controls.PRESET_LABELS[preset], exact=True).click()


@pytest.mark.parametrize("seed", [26, 2026])
def test_random_edits_resets_presets_and_lessons_keep_the_page_on_its_design(
        server, browser, fmu_paths, seed):
    """Issue 26 item 1: after Reset or a lesson, typing the value typed before sent nothing
    (the box said 5, the plots showed x1). A seeded random sequence of box edits (accepted
    and refused, one after the other without waiting), slider steps, Reset, presets and
    lesson buttons; after each, the boxes, refusal marks, sliders, preset, tables and the
    plotted y(t) agree with what was typed and with `slingctl metrics` of that design."""
    import random
    rng = random.Random(seed)
    sim = Simulator(fmu_paths[2])
    model, cache = PageModel(sim), {}
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = open_page(context, server)
    settled = Settled(page)
    last_typed = {}
    for step in range(14):
        action = rng.choice(["edit", "edit", "again", "fast", "reset", "preset", "lesson",
                             "slider"])
        if action in ("edit", "again"):
            name = rng.choice(EDITED)
            value = (last_typed.get(name) if action == "again" and name in last_typed
                     else rng.choice(TYPED))
            set_box(page, name, value)
            model.type(name, value)
            last_typed[name] = value
        elif action == "fast":  # two boxes, the second before the first is answered
            for name in rng.sample(KNOBS, 2):
                value = rng.choice(TYPED[:7])
                set_box(page, name, value)
                model.type(name, value)
                last_typed[name] = value
        elif action == "reset":
            page.click("#" + controls.RESET_ID)
            model.load(model.preset)
        elif action == "preset":
            preset = rng.choice([p for p in ("sim1", "sim2", "consistent") if p != model.preset])
            choose_preset(page, preset)
            model.load(preset)
        elif action == "lesson":
            key, _, _, multiples = rng.choice(teaching.LESSONS)
            tab(page, "Teaching")
            page.click(element({"role": teachview.LESSON_ID, "name": key}))
            settled.wait()
            tab(page, "Step response")
            model.load(teaching.CHALLENGE_PRESET, {n: multiples.get(n, 1.0)
                                                   for n in teaching.LESSON_CONTROLS})
        else:
            name = rng.choice(KNOBS)
            if name in model.refused or slider_place(page, name) > 1.8:
                continue
            thumb = page.locator(element(controls.slider_id(name)) + " [role=slider]")
            thumb.focus()
            thumb.press("PageUp")
            settled.wait()
            model.type(name, multiple3(10 ** slider_place(page, name)))
        settled.wait()
        try:
            assert_page_shows(page, model, fmu_paths[2], cache)
        except AssertionError as exc:
            raise AssertionError(f"seed {seed}, step {step} ({action}): {exc}") from exc
    context.close()


def multiple3(value):
    """A slider position's multiple as the page writes it (three significant digits)."""
    return float(f"{value:.3g}")


@pytest.mark.parametrize("between", ["reset", "lesson"])
def test_a_value_typed_again_after_reset_or_a_lesson_is_plotted(server, browser, fmu_paths,
                                                                 between):
    """Issue 26 item 1, as reported: Kr box 5, Enter -> Reset (or Challenge start) -> Kr box 5,
    Enter sent no request: the box said 5, the plots showed x1."""
    sim = Simulator(fmu_paths[2])
    model, cache = PageModel(sim), {}
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = open_page(context, server)
    settled = Settled(page)
    set_box(page, "radial.stiffnessScale", 5)
    model.type("radial.stiffnessScale", 5)
    settled.wait()
    if between == "reset":
        page.click("#" + controls.RESET_ID)
        model.load("sim1")
    else:
        tab(page, "Teaching")
        page.click(element({"role": teachview.LESSON_ID, "name": "start"}))
        settled.wait()
        tab(page, "Step response")
        model.load(teaching.CHALLENGE_PRESET)
    settled.wait()
    set_box(page, "radial.stiffnessScale", 5)
    model.type("radial.stiffnessScale", 5)
    settled.wait()
    assert_page_shows(page, model, fmu_paths[2], cache)
    context.close()


def test_a_projector_shows_y_and_the_s_plane_side_by_side(server, browser):
    """Issue 26 item 10: at 1280x720 (a projector) the figures stacked, so y(t) and the
    s-plane were never seen together."""
    context = browser.new_context(viewport={"width": 1280, "height": 720})
    page = open_page(context, server)
    boxes = [page.locator(f"#{name} .main-svg").first.bounding_box()
             for name in ("response", "splane")]
    (a, b) = boxes
    assert abs(a["y"] - b["y"]) < 2 and a["x"] + a["width"] <= b["x"] + 1
    assert b["x"] + b["width"] <= 1280 and max(a["y"], b["y"]) < 720 / 2
    assert page.evaluate("document.documentElement.scrollWidth") <= 1280
    context.close()
