"""The Dash app: the page's layout, its callbacks, and a local server for it.

State lives in the browser, per page: the design, the pinned runs, the revealed design, the
tabs already drawn and the root locus's control are ``dcc.Store`` components (memory storage),
and every callback is a function of its inputs alone. The server keeps only what all sessions
share and nobody changes: one :class:`~slingctl.simulator.Simulator` (loaded once; callbacks
may run in threads, so a lock guards it), the FMU's declared ranges, the field record, and
caches of analysed designs and root loci (pure functions of the design). Two pages with
different designs therefore never see each other's.

One change is one server round trip: the boxes are read and range-checked and the visible
tab's views drawn in one callback; a tab's figures are sent whole once, then as a ``Patch``.
The sliders follow the boxes in the browser without holding that request back, and the page's
request hooks (:mod:`.ordering`) apply the answers in the order they were asked for.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import OrderedDict
from typing import Callable, Mapping

import dash
from dash import ALL, MATCH, Input, Output, Patch, State, ctx, dcc, html, no_update
from werkzeug.serving import make_server

from ..errors import SlingctlError
from ..fielddata import FieldTrajectory
from ..parameters import settable
from ..rootlocus import poles_vs_parameter
from ..simulator import Simulator
from ..validity import check_failure
from . import (controls, docsite, export, figures, hints, ordering, tables, teaching,
               teachview)
from .run import OUTPUT_INTERVAL, STOP_TIME, Run, analyse, analyse_field, preset_parameters

DESIGN, PINNED, REVEALED, DRAWN, LOCUS = "design", "pinned", "revealed", "drawn", "locus"
#: The page's tabs and the figures each shows; only the visible tab's views are redrawn.
TABS = {"explore": ("response", "splane"), "motion": ("path", "forces"),
        "teaching": ("teach-response", "teach-splane")}
#: At most this many pinned runs; pinning one more drops the oldest.
MAX_PINS = 3
#: The design store's key for the stop time (s); every other key is an FMU parameter.
STOP_KEY = "stop_time"
#: Layout keys a figure never changes after its first draw: a redraw patches the others.
STATIC_LAYOUT = ("title", "height", "template", "margin", "legend", "uirevision")
#: Views redrawn per tab, in the order of the redraw callback's outputs.
EXPLORE_VIEWS = ("response", "splane", "metrics", "equivalents", "poles", "pins")
MOTION_VIEWS = ("path", "forces")
TEACHING_VIEWS = ("teach-response", "teach-splane", "targets", "mass-rule", "coefficients",
                  "requirements", "arrest", "hints")
#: Views above the tabs, redrawn with every tab's.
COMMON_VIEWS = ("prediction",)
VIEWS = EXPLORE_VIEWS + MOTION_VIEWS + TEACHING_VIEWS + COMMON_VIEWS
FIGURE_VIEWS = {name for names in TABS.values() for name in names}
PAGE_STYLE = """
body { font-family: Arial, sans-serif; margin: 0; color: #222; background: #fafafa; }
header { padding: 10px 18px; background: #24425e; color: white; }
header h1 { font-size: 20px; margin: 0; } header p { margin: 2px 0 0; font-size: 13px; }
.main { display: flex; gap: 14px; padding: 12px; align-items: flex-start; }
.sidebar { width: 330px; flex: none; }
.controls { font-size: 13px; }
.controls fieldset { border: 1px solid #ccc; border-radius: 4px; margin: 0 0 8px;
  padding: 4px 8px 8px; background: white; }
.controls legend { font-weight: bold; }
.control { display: grid; grid-template-columns: 150px 95px auto; align-items: center;
  gap: 2px 6px; margin: 4px 0; }
.control .slider { grid-column: 1 / 4; padding: 0 4px; }
.control .refused input { border: 2px solid #d62728; background: #fdecea; }
.preset-row { display: flex; gap: 6px; margin-bottom: 8px; }
.preset-row > div { flex: 1; }
.buttons { display: flex; flex-wrap: wrap; gap: 6px; margin: 8px 0; align-items: center; }
button { padding: 5px 10px; cursor: pointer; }
.views { flex: 1; min-width: 0; }
.views.stale .tab-content, .views.stale #tabs-content { opacity: 0.35; filter: grayscale(1);
  pointer-events: none; }
.graphs { display: grid; grid-template-columns: repeat(auto-fit, minmax(390px, 1fr)); gap: 10px;
  margin-top: 8px; }
.graphs > div { background: white; border: 1px solid #e3e3e3; min-width: 0; }
.graphs > .cell { padding: 4px 8px; }
.tables { display: flex; flex-wrap: wrap; gap: 24px; align-items: flex-start; margin-top: 10px; }
table.data { border-collapse: collapse; font-size: 13px; background: white; }
table.data th, table.data td { border: 1px solid #ddd; padding: 3px 8px; text-align: left; }
table.data th { background: #f0f3f6; }
td.ok { background: #e3f4e3; color: #1b5e20; } td.close { background: #fff4d6; color: #7a5200; }
td.fail { background: #fde3e3; color: #9b111e; font-weight: bold; } td.na { color: #777; }
.note { color: #666; font-size: 12px; max-width: 46em; }
#refusals { color: #b00020; font-weight: bold; min-height: 1em; white-space: pre-line; }
#message { min-height: 1em; margin: 4px 0; }
#message.invalid { background: #fff4d6; border: 2px solid #e0a800; padding: 8px 12px; }
#message.flagged { background: #fff4d6; border: 2px dashed #e0a800; padding: 8px 12px; }
#message.failed { background: #fde3e3; border: 2px solid #d62728; padding: 8px 12px; }
#status { color: #555; font-size: 12px; min-height: 1em; }
.teaching { background: white; padding: 6px 18px; }
.predict-row { display: flex; flex-wrap: wrap; gap: 8px; align-items: center; font-size: 13px; }
.predict-row .guess { width: 150px; }
.prediction { font-weight: bold; margin: 6px 0; min-height: 1em; }
.hint { margin: 6px 0; font-size: 13px; } .hint button { margin-right: 8px; }
.rule { font-size: 13px; }
"""
#: Dash's polyfill (core-js 2) replaces the browser's string trimming and number parsing,
#: because they no longer count U+180E as white space (Unicode 6.3), with regular-expression
#: versions that cost plotly.js's colour parsing ~4 ms a redraw; the page puts the browser's
#: own back once the scripts have loaded.
KEEP_NATIVES = """<script>window.__natives = [String.prototype, window, Number].flatMap(o =>
  ["trim", "trimStart", "trimEnd", "trimLeft", "trimRight", "parseInt", "parseFloat"]
  .filter(k => typeof o[k] === "function").map(k => [o, k, o[k]]));</script>"""
RESTORE_NATIVES = "<script>window.__natives.forEach(([o, k, f]) => { o[k] = f; });</script>"
INDEX = f"""<!DOCTYPE html>
<html><head>{{%metas%}}<title>{{%title%}}</title>{{%favicon%}}{{%css%}}
<style>{PAGE_STYLE}</style>{KEEP_NATIVES}</head>
<body>{{%app_entry%}}<footer>{{%config%}}{{%scripts%}}{RESTORE_NATIVES}{{%renderer%}}</footer>
</body></html>"""


class Dashboard:
    """What the server shares between sessions, and the bodies of the page's callbacks.

    Parameters
    ----------
    simulator : Simulator, optional
        The FMU's runner; default a new one for ``build/SlingshotWeb.fmu``.
    field : FieldTrajectory, optional
        A measured launch to overlay and tabulate (analysed once, here).
    output_interval : float
        Output spacing of the page's launches, s.

    Notes
    -----
    The callback methods take and return plain data (what Dash passes), so tests call them
    without a browser. None of them keeps anything between calls but a cache of analysed
    launches, a pure function of the design (so sessions never see each other's state).
    """

    def __init__(self, simulator: Simulator | None = None,
                 field: FieldTrajectory | None = None, *,
                 output_interval: float = OUTPUT_INTERVAL) -> None:
        self.simulator = simulator or Simulator()
        self.variables = settable(self.simulator.fmu)
        self.reference = preset_parameters(self.simulator, "sim1")
        self.challenge = controls.controlled(preset_parameters(self.simulator,
                                                               teaching.CHALLENGE_PRESET))
        self.field = (analyse_field(field, float(self.reference["spider.bodyLength"]))
                      if field is not None else None)
        self.output_interval = output_interval
        self._lock = threading.Lock()
        self._cache: OrderedDict = OrderedDict()
        self._loci: OrderedDict = OrderedDict()
        self._hints = hints.HintCache()

    # -- runs ------------------------------------------------------------------------------------

    def analyse(self, design: Mapping) -> Run:
        """One launch of a design through the shared simulator, analysed (serialised by a
        lock, remembered for the last :data:`CACHE_SIZE` designs)."""
        values, stop = _split(design)
        key = (stop, tuple(sorted(values.items())))
        with self._lock:
            if key not in self._cache:
                self._cache[key] = analyse(self.simulator, values, stop_time=stop,
                                           output_interval=self.output_interval)
                while len(self._cache) > CACHE_SIZE:
                    self._cache.popitem(last=False)
            self._cache.move_to_end(key)
            return self._cache[key]

    def _runs(self, design: Mapping, pinned: list | None) -> tuple[Run, list[Run]]:
        """The analysed launches of a design and of the pinned designs."""
        return self.analyse(design), [self.analyse(p) for p in pinned or []]

    def hint(self, design: Mapping) -> hints.Hint:
        """The hint search of a design (:func:`.hints.search`, remembered; it launches with
        its own simulator, so other sessions do not wait for it)."""
        values, _ = _split(design)
        return self._hints.get(values) or self._hints.put(
            hints.search(self.simulator.fmu, values))

    def hint_view(self, design: Mapping) -> list:
        """The Hints block after a search of `design` (its run analysed, or remembered)."""
        run = self.analyse(design)
        failing = sum(not v.met for v in teaching.assess(run))
        return teachview.hint_block(self.hint(design), run.metrics, failing, False,
                                    run.validity.valid)

    @property
    def reference_mass(self) -> float:
        """The teaching challenge's spider mass (Simulation 1's), kg."""
        return float(self.reference["spider.mass"])

    def initial_design(self) -> dict:
        """The design a new page starts with: Simulation 1's controlled parameters."""
        return {**controls.controlled(self.reference), STOP_KEY: STOP_TIME}

    # -- callbacks -------------------------------------------------------------------------------

    def preset_inputs(self, preset: str, number_ids: list[dict]) -> tuple[list, list]:
        """Box values and switches of a preset (on choosing it, and on Reset)."""
        return self._inputs(preset_parameters(self.simulator, preset), number_ids)

    def lesson_inputs(self, lesson: str, number_ids: list[dict]) -> tuple[list, list]:
        """Box values and switches of a lesson preset (:data:`teaching.LESSONS`)."""
        return self._inputs(teaching.lesson_design(lesson, self.challenge), number_ids)

    @staticmethod
    def _inputs(parameters: Mapping, number_ids: list[dict]) -> tuple[list, list]:
        shown = controls.display_values(parameters)
        return [shown["numbers"][i["name"]] for i in number_ids], shown["switches"]

    def read_design(self, numbers: list, number_ids: list[dict], switches: list,
                    stop_ms=STOP_TIME * 1e3) -> tuple[dict | None, str, list]:
        """The design from the boxes, or a refusal: (design or None, message, box classes).

        A value outside its declared range (or not a number) is refused: the design is None
        and the page keeps the last accepted one, so the refused value never reaches the FMU.
        """
        given = {i["name"]: value for i, value in zip(number_ids, numbers)}
        values, refusals = controls.read_inputs(self.variables, given, switches or [])
        stop, refused_stop = controls.read_stop_time(stop_ms)
        classes = ["number refused" if i["name"] in refusals else "number" for i in number_ids]
        messages = list(refusals.values()) + ([refused_stop] if refused_stop else [])
        if messages:
            return None, "\n".join(messages), classes
        return {**values, STOP_KEY: stop}, "", classes

    def redraw(self, design: Mapping, pinned: list | None, tab: str = "explore", *,
               zoom: str = "all", points=figures.DEFAULT_POINTS, predict: bool = False,
               revealed: Mapping | None = None, predictions=(None, None),
               locus_control: str = "web.dragScale", patch: bool = False) -> tuple:
        """The views of the visible tab for a design, the message and the status.

        Returns
        -------
        tuple
            The message (children, class), the views' class, the status text, then one value
            per :data:`VIEWS` (no_update for the other tabs' views; figures as a ``Patch``
            of their data and changing layout when `patch`). A failed launch leaves every
            view, greys them out and says why and what to change in the message area.
        """
        start = time.perf_counter()
        try:
            run, pins = self._runs(design, pinned)
        except SlingctlError as exc:
            failure = check_failure(str(exc))
            return (_message(failure), "message failed", "views stale", "launch failed",
                    *[no_update] * len(VIEWS))
        computed = time.perf_counter()
        time_range = controls.ZOOMS.get(zoom, controls.ZOOMS["all"])[1]
        views = dict.fromkeys(VIEWS, no_update)
        # predict mode hides the run on every tab until it is revealed
        hidden = predict and (revealed is None or dict(revealed) != dict(design))
        if tab == "explore":
            views.update(self._explore(run, pins, design, pinned or [], time_range, points))
        elif tab == "motion":
            views.update(path=figures.path_figure(run, field=self.field, pinned=pins,
                                                  time_range=time_range),
                         forces=figures.forces_figure(run, time_range=time_range))
        else:
            views.update(self._teaching(run, pins, design, time_range, hidden, locus_control))
        if hidden and tab != "teaching":
            views.update(_hidden(views, TABS[tab], run))
        views["prediction"] = ("Enter your predictions, then press Reveal." if hidden else
                               teachview.prediction_text(run, *predictions) if predict else "")
        if patch:
            views = {k: _patched(v) if k in FIGURE_VIEWS and v is not no_update else v
                     for k, v in views.items()}
        drawn = time.perf_counter()
        status = (f"launch and analysis {1e3 * (computed - start):.0f} ms, views "
                  f"{1e3 * (drawn - computed):.0f} ms"
                  + (f" — compare mode: {len(pins)} pinned run(s), grey" if pins else ""))
        if not run.validity.valid:
            message, kind = _message(run.validity), "message invalid"
        elif run.slow or run.flags:
            message, kind = _flags_message(run, _split(design)[1]), "message flagged"
        else:
            message, kind = "", "message"
        return (message, kind, "views", status, *[views[name] for name in VIEWS])

    def _explore(self, run, pins, design, pinned, time_range, points) -> dict:
        blocks = tables.view_tables(run, field=self.field, pinned=pins)
        return {"response": figures.response_figure(run, field=self.field, pinned=pins,
                                                    time_range=time_range),
                "splane": figures.splane_figure(run, pinned=pins, groups=points),
                "metrics": tables.page_html(blocks["metrics"]),
                "equivalents": tables.page_html(blocks["equivalents"]),
                "poles": tables.page_html(tables.poles_table(run, points)),
                "pins": tables.page_html(tables.pins_table(
                    design, pinned, controls.controlled(self.reference)))}

    def locus(self, design: Mapping, name: str) -> list:
        """The root-locus traces of scale `name` about a design (cached: changing that
        control alone reuses them)."""
        values = {k: v for k, v in design.items() if k not in (STOP_KEY, name)}
        key = (name, tuple(sorted(values.items())))
        with self._lock:
            if key not in self._loci:
                try:
                    poles = poles_vs_parameter(name, teachview.LOCUS_MULTIPLES,
                                               base={**values}, fmu=self.simulator.fmu)
                except SlingctlError:  # a multiple's launch has no operating points: no locus
                    poles = {}
                self._loci[key] = teachview.locus_traces(poles, dict(
                    teaching.HINT_CONTROLS)[name])
                while len(self._loci) > CACHE_SIZE:
                    self._loci.popitem(last=False)
            return self._loci[key]

    def _teaching(self, run, pins, design, time_range, hidden, locus_control) -> dict:
        verdicts = teaching.assess(run)
        failing = [v for v in verdicts if not v.met]
        si = self.simulator.calculated_parameters(
            _split(design)[0],
            [name for name, *_ in teachview.COEFFICIENTS])
        return {
            "teach-response": teachview.response(run, pins, time_range, hidden),
            "teach-splane": teachview.splane(run, pins, hidden,
                                             None if hidden else self.locus(design,
                                                                            locus_control)),
            "targets": tables.page_html(teaching.targets_table(verdicts, hidden)),
            "mass-rule": teachview.mass_rule(run, self.reference_mass),
            "coefficients": tables.page_html(teachview.coefficients_table(run, si)),
            "requirements": tables.page_html(teaching.requirements_table(run, verdicts,
                                                                         hidden)),
            "arrest": teachview.arrest_text(run, hidden),
            "hints": teachview.hint_block(self._hints.get(_split(design)[0]), run.metrics,
                                          len(failing), hidden, run.validity.valid)}

    @staticmethod
    def pin(trigger: str | None, design: Mapping, pinned: list | None) -> list:
        """The pinned store: the current design added on Pin (the oldest dropped beyond
        :data:`MAX_PINS`), nothing on Unpin."""
        if trigger != "pin":
            return []
        return ([*(pinned or []), dict(design)])[-MAX_PINS:]

    def _hint_text(self, design: Mapping, run: Run) -> str:
        hint = self._hints.get(_split(design)[0])
        return hint.text(run.metrics) if hint is not None else ""

    def snapshot(self, design: Mapping, pinned: list | None, locus_control: str = "") -> dict:
        """dcc.Download data of the offline HTML snapshot: every tab's figures and tables,
        the Teaching tab's included (its hint, if one was searched for)."""
        run, pins = self._runs(design, pinned)
        locus = self.locus(design, locus_control) if locus_control else None
        page = export.snapshot_html(run, field=self.field, pinned=pins,
                                    reference_mass=self.reference_mass,
                                    hint_text=self._hint_text(design, run), locus=locus)
        return dcc.send_string(page, "slingshot-web-snapshot.html")

    def pngs(self, design: Mapping, pinned: list | None, locus_control: str = "") -> dict:
        """dcc.Download data of a zip of a PNG of each figure of every tab (and the hint)."""
        run, pins = self._runs(design, pinned)
        locus = self.locus(design, locus_control) if locus_control else None
        figs = {**figures.view_figures(run, field=self.field, pinned=pins),
                **export.teaching_figures(run, pins, locus)}
        archive = export.png_zip(figs, notes={"hint.txt": self._hint_text(design, run)})
        return dcc.send_bytes(archive, "slingshot-web-figures.zip")


#: Analysed designs the server remembers (pinned runs and tab switches cost nothing).
CACHE_SIZE = 64


def _split(design: Mapping) -> tuple[dict, float]:
    """A design store's FMU parameters and its stop time (s)."""
    values = dict(design)
    return values, float(values.pop(STOP_KEY, STOP_TIME))


def _message(validity) -> list:
    """The main message area's text for a run that is not valid or failed."""
    title = "Launch failed" if validity.failed else "Not a physical launch"
    return [html.B(f"{title}: "), html.Span(validity.reason.rstrip(". ") + ".",
                                                          id="message-reason"),
            html.Br(), html.B("What to do: "), html.Span(validity.advice, id="message-advice")]


def _flags_message(run: Run, stop: float) -> list:
    """The message for a valid run that is slow, or that no silk can build."""
    parts = []
    if run.slow:
        parts += [html.B("Slow launch: "), html.Span(
            f"the spider does not rise halfway to the rest point within the stop time "
            f"({stop * 1e3:g} ms), so the launch has no operating points and no rise time.",
            id="message-slow"), html.Br(), html.B("What to do: "),
            html.Span("run it longer: a larger stop time (Run, below the controls).",
                      id="message-slow-advice"), html.Br()]
    if run.flags:
        parts += [html.B("Not a spider's web: "),
                  html.Span("; ".join(run.flags) + ".", id="message-flags"), html.Br(),
                  html.B("What to do: "),
                  html.Span("bring the stiffness multiple back so that multiple × E lies in "
                            "the silk's range.", id="message-flags-advice")]
    return parts


def _hidden(views: Mapping, figure_names, run: Run) -> dict:
    """A tab's views in predict mode before the reveal: its figures without the run's
    results, its result tables replaced by a note (the pinned designs' table stays)."""
    ranges = {"response": figures.hidden_step_range(run)}
    out = {name: figures.hide_current(views[name], teachview.HIDDEN_FIGURE_NOTE,
                                      ranges.get(name))
           for name in figure_names}
    out.update({name: f'<p class="note">{teachview.HIDDEN_TABLE_NOTE}</p>'  # a table place's HTML
                for name in HIDDEN_TABLES if views.get(name, no_update) is not no_update})
    return out


#: Tables of the run's results, hidden in predict mode.
HIDDEN_TABLES = ("metrics", "equivalents", "poles")


def _patched(figure: dict) -> Patch:
    """A figure as a partial update: its data and the layout keys that can change."""
    patch = Patch()
    patch["data"] = figure["data"]
    for key, value in figure["layout"].items():
        if key not in STATIC_LAYOUT:
            patch["layout"][key] = value
    return patch


def layout(dashboard: Dashboard) -> html.Div:
    """The page."""
    buttons = html.Div([
        html.Button("Pin this run (compare)", id="pin",
                    title=f"keep this run and overlay the next ones on it (up to {MAX_PINS})"),
        html.Button("Unpin all", id="unpin"),
        html.Button("Download HTML snapshot", id="export-html",
                    title="the current view as one self-contained, offline HTML file"),
        html.Button("Download PNGs", id="export-png", title="a PNG of each figure (zip)"),
    ], className="buttons")
    points = dcc.Checklist(id="points", value=list(figures.DEFAULT_POINTS), inline=True,
                           options=[{"label": f" {label} ", "value": key}
                                    for key, (label, _) in figures.POINT_GROUPS.items()])
    graph = {"config": {"displaylogo": False}}
    explore = html.Div([
        html.Div([html.Div(dcc.Graph(id="response", **graph)),
                  html.Div([dcc.Graph(id="splane", **graph),
                            html.Div([html.Span("operating points: ", className="note"),
                                      points], className="cell")])], className="graphs"),
        html.Div([tables.table_place(key) for key in ("metrics", "poles", "equivalents", "pins")],
                 className="tables"),
    ])
    motion = html.Div(html.Div([html.Div(dcc.Graph(id=name, **graph))
                                for name in TABS["motion"]], className="graphs"))
    stop_ms = dashboard.initial_design()[STOP_KEY] * 1e3
    return html.Div([
        html.Header([html.H1("Slingshot spider web: the launch as a step response"),
                     html.P("Each change re-runs the launch through the FMU. Values outside "
                            "the FMU's declared ranges are refused.")]),
        html.Div([
            html.Div([controls.panel(dashboard.reference, stop_ms), buttons],
                     className="sidebar"),
            html.Div([
                html.Div(id="refusals"), html.Div(id="message", className="message"),
                html.Div(id="status"), teachview.predict_row(),
                dcc.Loading(html.Div([dcc.Download(id="download-html"),
                                      dcc.Download(id="download-png")]), type="dot"),
                dcc.Tabs([dcc.Tab(explore, label="Step response", value="explore"),
                          dcc.Tab(motion, label="Motion and forces", value="motion"),
                          dcc.Tab(teachview.panel(), label="Teaching", value="teaching")],
                         value="explore", id="tabs"),
            ], className="views", id="views"),
        ], className="main"),
        dcc.Store(id=DESIGN, storage_type="memory", data=dashboard.initial_design()),
        dcc.Store(id=PINNED, storage_type="memory", data=[]),
        dcc.Store(id=REVEALED, storage_type="memory", data=None),
        dcc.Store(id=DRAWN, storage_type="memory", data=[]),
        dcc.Store(id=LOCUS, storage_type="memory", data="web.dragScale"),
    ])


def create_app(dashboard: Dashboard) -> dash.Dash:
    """The Dash app of a dashboard, its scripts and styles served from this machine."""
    app = dash.Dash(__name__, title="slingshot-web dashboard", serve_locally=True,
                    update_title=None, index_string=INDEX, suppress_callback_exceptions=True,
                    hooks=ordering.renderer_hooks(f"{DESIGN}.data"))  # late answers never win
    app.layout = layout(dashboard)
    docsite.register(app.server)                   # /docs/: the lessons the Teaching tab links
    numbers = {"role": controls.NUMBER, "name": ALL}

    # a preset, Reset and a lesson set the boxes in one callback: a lesson also shows its
    # preset in the dropdown (without choosing it again, which would undo the lesson)
    @app.callback(Output(numbers, "value", allow_duplicate=True),
                  Output(controls.SWITCHES_ID, "value", allow_duplicate=True),
                  Output(controls.PRESET_ID, "value"),
                  Input(controls.PRESET_ID, "value"), Input(controls.RESET_ID, "n_clicks"),
                  Input({"role": teachview.LESSON_ID, "name": ALL}, "n_clicks"),
                  State(numbers, "id"), prevent_initial_call=True)
    def _preset(preset, _reset, lessons, ids):
        if isinstance(ctx.triggered_id, dict):
            if not any(lessons):
                return no_update, no_update, no_update
            return (*dashboard.lesson_inputs(ctx.triggered_id["name"], ids),
                    teaching.CHALLENGE_PRESET if preset != teaching.CHALLENGE_PRESET
                    else no_update)
        return (*dashboard.preset_inputs(preset, ids), no_update)

    app.clientside_callback(teachview.APPLY_HINT_JS,
                            Output(numbers, "value", allow_duplicate=True),
                            Input({"role": teachview.HINT, "name": ALL, "value": ALL},
                                  "n_clicks"),
                            State(numbers, "id"), State(numbers, "value"),
                            prevent_initial_call=True)

    app.clientside_callback(controls.SLIDER_TO_BOX_JS,
                            Output({"role": controls.NUMBER, "name": MATCH}, "value"),
                            Input({"role": controls.SLIDER, "name": MATCH}, "value"),
                            State({"role": controls.NUMBER, "name": MATCH}, "value"),
                            prevent_initial_call=True)
    app.clientside_callback(controls.box_to_slider_js(dashboard.variables),
                            Input(numbers, "value"),
                            State({"role": controls.SLIDER, "name": ALL}, "value"),
                            prevent_initial_call=True)
    app.clientside_callback(controls.COMMIT_BOX_JS, Input(numbers, "n_submit"),
                            Input(numbers, "n_blur"), State(numbers, "value"),
                            prevent_initial_call=True)

    @app.callback(Output(DESIGN, "data"), Output(DRAWN, "data"), Output(LOCUS, "data"),
                  Output("refusals", "children"),
                  Output(numbers, "className"),
                  Output("message", "children"), Output("message", "className"),
                  Output("views", "className"), Output("status", "children"),
                  *[Output(name, "children" if name not in FIGURE_VIEWS else "figure")
                    for name in VIEWS],
                  Input(numbers, "value"), Input(controls.SWITCHES_ID, "value"),
                  Input(controls.STOP_ID, "value"), Input(PINNED, "data"),
                  Input("tabs", "value"), Input(controls.ZOOM_ID, "value"),
                  Input("points", "value"), Input(teachview.PREDICT_ID, "value"),
                  Input(REVEALED, "data"), State(numbers, "id"),
                  State(teachview.PREDICT_OVERSHOOT, "value"),
                  State(teachview.PREDICT_SETTLING, "value"), State(DRAWN, "data"),
                  State(DESIGN, "data"), State(LOCUS, "data"), State(numbers, "className"),
                  State("refusals", "children"))
    def _update(values, switches, stop, pinned, tab, zoom, points, predict, revealed, ids,
                overshoot, settling, drawn, last, locus, shown_classes, shown_refusal):
        design, refusal, classes = dashboard.read_design(values, ids, switches, stop)
        if design is None:
            return (no_update, no_update, no_update, refusal, classes,
                    *[no_update] * (4 + len(VIEWS)))
        # a tab's figures are drawn whole once, then patched (their data, changing layout)
        patch = tab in (drawn or []) and ctx.triggered_id != "tabs"
        # the root locus follows the scale that changed last
        changed = [n for n, _ in teaching.HINT_CONTROLS if last and last.get(n) != design[n]]
        last_locus, locus = locus, changed[0] if changed else locus
        out = dashboard.redraw(design, pinned, tab, zoom=zoom, points=points or [],
                               predict=bool(predict), revealed=revealed,
                               predictions=(overshoot, settling), locus_control=locus,
                               patch=patch)
        # a redraw sends the boxes' classes and the refusal line only when a refusal is cleared
        cleared = ((no_update, [no_update] * len(classes))
                   if not shown_refusal and shown_classes == classes else ("", classes))
        if out[2] == "views stale":
            return (no_update, no_update, no_update, *cleared, *out)
        now_drawn = sorted({*(drawn or []), tab})
        return (design, now_drawn if now_drawn != drawn else no_update,
                locus if locus != last_locus else no_update, *cleared, *out)

    @app.callback(Output("hints", "children", allow_duplicate=True),
                  Input(teachview.HINT_SEARCH_ID, "n_clicks"), State(DESIGN, "data"),
                  prevent_initial_call=True)
    def _hint(clicks, design):
        return dashboard.hint_view(design) if clicks else no_update

    @app.callback(Output(REVEALED, "data"), Input(teachview.REVEAL_ID, "n_clicks"),
                  State(DESIGN, "data"), prevent_initial_call=True)
    def _reveal(_clicks, design):
        return design

    @app.callback(Output(PINNED, "data"), Input("pin", "n_clicks"), Input("unpin", "n_clicks"),
                  State(DESIGN, "data"), State(PINNED, "data"), prevent_initial_call=True)
    def _pin(_pin, _unpin, design, pinned):
        return dashboard.pin(ctx.triggered_id, design, pinned)

    @app.callback(Output("download-html", "data"), Input("export-html", "n_clicks"),
                  State(DESIGN, "data"), State(PINNED, "data"), State(LOCUS, "data"),
                  prevent_initial_call=True)
    def _snapshot(_clicks, design, pinned, locus):
        return dashboard.snapshot(design, pinned, locus)

    @app.callback(Output("download-png", "data"), Input("export-png", "n_clicks"),
                  State(DESIGN, "data"), State(PINNED, "data"), State(LOCUS, "data"),
                  prevent_initial_call=True)
    def _pngs(_clicks, design, pinned, locus):
        return dashboard.pngs(design, pinned, locus)

    return app


def serve(app: dash.Dash, port: int = 0, announce: Callable[[str], None] = print,
          host: str = "127.0.0.1") -> None:
    """Serve the app on `host` until interrupted (port 0: a free one), threaded.

    Parameters
    ----------
    app : dash.Dash
        The app.
    port : int
        TCP port; 0 picks a free one.
    announce : callable
        Called with the page's address once the server listens.
    host : str
        Interface to listen on (local only by default).
    """
    logging.getLogger("werkzeug").setLevel(logging.WARNING)
    server = make_server(host, port, app.server, threaded=True)
    announce(f"http://{host}:{server.server_port}/")
    try:
        server.serve_forever()
    finally:
        server.server_close()
