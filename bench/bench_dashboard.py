"""Benchmark: the dashboard's redraw latency in headless Chromium, and the server's share of it.

A change is typing a new value into the web-drag number box and pressing Enter. Its latency
is the time from the Enter key's event in the page (its ``timeStamp``: when the browser took
the key) until the metrics table shows the new run *and* every figure of the visible tab has
finished drawing (plotly.js's ``plotly_afterplot`` event), with no further drawing for
``QUIET_MS`` after it. The page times all of it itself and the script waits on one promise per
change, so the harness adds no work while a change runs (no polling from outside). Also kept,
for comparison with older runs: the latency from just before Playwright's key-press call
(``median_from_call_ms``), which adds Playwright's own round trip to the browser (about 9 ms).

The server's share is the time Dash's update requests of that change spent on the server
(``responseStart - requestStart`` of each, as Chromium times them). Each change moves the drag
to a new value (1.02x, 1.04x, ...), so every one re-runs the launch.

It also prints where a change's time goes: when its update request was sent and its answer
had arrived (Chromium's resource timing), and when the watched table changed (the answer
applied); the rest, to the latency, is the figures' drawing.

Baseline, in the same script and browser: a minimal Dash page whose number box drives one
callback that echoes the value into a text element (the same measurement): the round trip of
Dash and the browser on this machine, with no work in it. The dashboard's median is printed
in ms and as a ratio to it. Results go to ``bench/results/bench_dashboard.json``.

On the Teaching tab (``--tab Teaching``) the table watched is the targets table.

Usage: ``python bench/bench_dashboard.py [--changes 25] [--warmup 3] [--tab Teaching]``
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import queue
import re
import statistics
import subprocess
import sys
import threading

from _common import ROOT, machine_speed_ms, save

from slingctl.dashboard.browser import launch_chromium

QUIET_MS = 250
BOX = "[id='{\"name\":\"web.dragScale\",\"role\":\"number\"}']"
WATCH_JS = """(target) => {
    const b = window.__bench = {mutated: 0, plotted: {}, key: 0, wake: null};
    const note = () => { if (b.wake) b.wake(); };
    document.addEventListener('keydown', e => { if (e.key === 'Enter') b.key = e.timeStamp; },
                              true);
    new MutationObserver(() => { b.mutated = performance.now(); note(); })
        .observe(document.querySelector(target), {subtree: true, childList: true,
                                                  characterData: true});
    const hook = () => document.querySelectorAll('.js-plotly-plot').forEach(g => {
        if (g.__benchHooked) return;
        g.__benchHooked = true;
        g.on('plotly_afterplot', () => { b.plotted[g.parentElement.id || g.id]
                                         = performance.now(); note(); });
    });
    hook();
    window.__benchHook = hook;
}"""
# every visible graph has been drawn once (plotly.js loaded, nothing pending)
GRAPHS_DRAWN_JS = """() => [...document.querySelectorAll('.dash-graph')]
    .filter(g => g.offsetParent !== null)
    .every(g => g.querySelector('.js-plotly-plot') && !g.querySelector('.dash-graph--pending'))"""
# Resolves once every visible graph drew after the key, the target changed after it, and
# nothing since for QUIET_MS: [latency from the key, from t0 (before the key-press call)]. It
# checks only QUIET_MS after the last drawing event, so it does no work while a change runs.
WAIT_JS = """([t0, quiet]) => new Promise((resolve, reject) => {
    const b = window.__bench;
    let timer = null;
    const give_up = setTimeout(() => reject(new Error('no redraw within 60 s of the key')),
                               60000);
    const check = () => {
        window.__benchHook();
        const graphs = [...document.querySelectorAll('.js-plotly-plot')]
            .filter(g => g.offsetParent !== null).map(g => g.parentElement.id || g.id);
        const times = graphs.map(id => b.plotted[id] || 0);
        const last = Math.max(b.mutated, ...times);
        const start = b.key;
        if (start <= t0 || b.mutated <= start || times.some(t => t <= start)
            || performance.now() - last < quiet) {
            b.wake();
            return;
        }
        b.wake = null;
        clearTimeout(give_up);
        resolve([last - start, last - t0]);
    };
    b.wake = () => { clearTimeout(timer); timer = setTimeout(check, quiet); };
    b.wake();
})"""


# a change's moments from the key: its first update request sent, that request answered,
# the target changed
PHASES_JS = """() => {
    const start = window.__bench.key;
    const updates = performance.getEntriesByType('resource')
        .filter(e => e.name.includes('_dash-update-component') && e.startTime >= start);
    performance.clearResourceTimings();
    if (!updates.length) return null;
    return [updates[0].startTime - start, updates[0].responseEnd - start,
            window.__bench.mutated - start];
}"""
PHASES = ("request_sent", "answer_arrived", "answer_applied")


def start_dashboard() -> tuple[subprocess.Popen, str]:
    """`slingctl dashboard --port 0` and its address."""
    proc = subprocess.Popen([sys.executable, "-m", "slingctl", "dashboard", "--port", "0"],
                            cwd=ROOT, stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    lines = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
    match = re.search(r"(http://127\.0\.0\.1:\d+/)", lines.get(timeout=120))
    return proc, match.group(1)


def start_baseline() -> str:
    """A minimal Dash page (number box -> one callback -> text) on a free port."""
    import dash
    from dash import Input, Output, dcc, html
    from werkzeug.serving import make_server
    app = dash.Dash(__name__, serve_locally=True)
    app.layout = html.Div([dcc.Input(id={"name": "web.dragScale", "role": "number"},
                                     type="number", value=1, debounce=True),
                           html.Div(id="echo")])

    @app.callback(Output("echo", "children"),
                  Input({"name": "web.dragScale", "role": "number"}, "value"))
    def _echo(value):
        return f"value {value}"
    logging.getLogger("werkzeug").setLevel(logging.WARNING)
    server = make_server("127.0.0.1", 0, app.server, threaded=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return f"http://127.0.0.1:{server.server_port}/"


def measure(browser, url: str, target: str, changes: int, warmup: int,
            tab: str | None = None) -> dict:
    """Median latency (ms) of `changes` changes after `warmup`, and the server's share."""
    page = browser.new_page(viewport={"width": 1500, "height": 1100})
    page.goto(url)
    ready = "document.querySelector('{}')?.innerText.length > 0"
    page.wait_for_function(ready.format("#metrics" if tab else target), timeout=120_000)
    if tab:
        page.locator("#tabs .tab", has_text=tab).click()
        page.wait_for_function(ready.format(target), timeout=120_000)
    # plotly.js loads on its own after the page: the first change must find every graph drawn
    page.wait_for_function(GRAPHS_DRAWN_JS, timeout=120_000)
    page.wait_for_timeout(1500)
    page.evaluate(WATCH_JS, target)
    server_ms: list[float] = []
    page.on("requestfinished", lambda r: server_ms.append(
        r.timing["responseStart"] - r.timing["requestStart"])
        if "_dash-update-component" in r.url else None)
    latencies, from_call, shares, phases, speeds = [], [], [], [], []
    page.evaluate("performance.clearResourceTimings()")
    for k in range(warmup + changes):
        server_ms.clear()
        page.fill(BOX, f"{1 + 0.02 * (k + 1):.2f}")
        t0 = page.evaluate("performance.now()")
        page.press(BOX, "Enter")
        latency, latency_from_call = page.evaluate(WAIT_JS, [t0, QUIET_MS])
        phase = page.evaluate(PHASES_JS)
        if k >= warmup:
            speeds.append(machine_speed_ms())  # after the change: it takes nothing from it
            latencies.append(latency)
            from_call.append(latency_from_call)
            shares.append(sum(server_ms))
            if phase:
                phases.append(phase)
    page.close()
    return {"median_ms": statistics.median(latencies), "server_median_ms":
            statistics.median(shares), "median_from_call_ms": statistics.median(from_call),
            "latencies_ms": latencies, "latencies_from_call_ms": from_call, "server_ms": shares,
            "machine_speed_ms": speeds,
            "phases_median_ms": {name: statistics.median(p[i] for p in phases)
                                 for i, name in enumerate(PHASES)} if phases else {}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=25, help="timed changes (at least 1)")
    parser.add_argument("--warmup", type=int, default=3, help="untimed changes first")
    parser.add_argument("--tab", choices=("Teaching",), default=None,
                        help="the tab to time instead of the first (Step response)")
    args = parser.parse_args()
    if args.changes < 1 or args.warmup < 0:
        parser.error(f"--changes must be at least 1 and --warmup at least 0 (got "
                     f"{args.changes} and {args.warmup})")
    from playwright.sync_api import sync_playwright
    proc, url = start_dashboard()
    try:
        with sync_playwright() as p:
            browser = launch_chromium(p)
            base = measure(browser, start_baseline(), "#echo", args.changes, args.warmup)
            target = "#targets" if args.tab == "Teaching" else "#metrics"
            dash_run = measure(browser, url, target, args.changes, args.warmup, args.tab)
            browser.close()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    result = {"machine": platform.node(), "load_average": os.getloadavg(),
              "changes": args.changes, "warmup": args.warmup, "tab": args.tab or "Explore",
              "baseline": base, "dashboard": dash_run,
              "ratio": dash_run["median_ms"] / base["median_ms"]}
    save("bench_dashboard", result)
    print(f"load average {result['load_average'][0]:.1f}; {args.changes} changes after "
          f"{args.warmup} warm-up, tab {result['tab']}")
    print(f"baseline (minimal Dash echo):  median {base['median_ms']:7.1f} ms "
          f"(server {base['server_median_ms']:.1f} ms)")
    print(f"dashboard, box -> all redrawn: median {dash_run['median_ms']:7.1f} ms "
          f"(server {dash_run['server_median_ms']:.1f} ms) = {result['ratio']:.2f} x baseline")
    print(f"  the same from before Playwright's key-press call: echo "
          f"{base['median_from_call_ms']:.1f} ms, dashboard {dash_run['median_from_call_ms']:.1f} ms")
    speeds = dash_run["machine_speed_ms"]
    print(f"  machine speed over the dashboard's changes: a fixed Python loop took "
          f"{statistics.median(speeds):.1f} ms (median; {min(speeds):.1f}-{max(speeds):.1f})")
    if dash_run["phases_median_ms"]:
        sent, arrived, applied = (dash_run["phases_median_ms"][name] for name in PHASES)
        print(f"  where a change's time goes (medians): request sent at {sent:.0f} ms, answer "
              f"arrived at {arrived:.0f}, applied (target changed) at {applied:.0f}, every "
              f"figure drawn by {dash_run['median_ms']:.0f}")


if __name__ == "__main__":
    main()
