"""The Dash app: the page's layout, its callbacks, and a local server for it.

State lives in the browser, per page: the design and the pinned run are ``dcc.Store``
components (memory storage), and every callback is a function of its inputs alone. The server
keeps only what all sessions share and nobody changes: one :class:`~slingctl.simulator.Simulator`
(loaded once; callbacks may run in threads, so a lock guards it), the FMU's declared ranges and
the field record. Two pages with different designs therefore never see each other's.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable, Mapping

import dash
from dash import ALL, MATCH, Input, Output, State, ctx, dcc, html, no_update
from werkzeug.serving import make_server

from ..errors import SlingctlError
from ..fielddata import FieldTrajectory
from ..parameters import settable
from ..simulator import Simulator
from . import controls, export, figures, tables, teaching
from .run import OUTPUT_INTERVAL, Run, analyse, analyse_field, preset_parameters

DESIGN, PINNED = "design", "pinned"
GRAPHS = ("response", "splane", "path", "forces")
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
.buttons { display: flex; flex-wrap: wrap; gap: 6px; margin: 8px 0; }
button { padding: 5px 10px; cursor: pointer; }
.views { flex: 1; min-width: 0; }
.graphs { display: grid; grid-template-columns: repeat(auto-fit, minmax(460px, 1fr)); gap: 10px; }
.graphs > div { background: white; border: 1px solid #e3e3e3; }
.tables { display: flex; flex-wrap: wrap; gap: 24px; align-items: flex-start; margin-top: 10px; }
table.data { border-collapse: collapse; font-size: 13px; background: white; }
table.data th, table.data td { border: 1px solid #ddd; padding: 3px 8px; text-align: left; }
table.data th { background: #f0f3f6; }
.note { color: #666; font-size: 12px; max-width: 46em; }
#refusals { color: #b00020; font-weight: bold; min-height: 1em; white-space: pre-line; }
#status { color: #555; font-size: 12px; min-height: 1em; }
.teaching { max-width: 60em; background: white; padding: 6px 18px; }
"""
INDEX = f"""<!DOCTYPE html>
<html><head>{{%metas%}}<title>{{%title%}}</title>{{%favicon%}}{{%css%}}
<style>{PAGE_STYLE}</style></head>
<body>{{%app_entry%}}<footer>{{%config%}}{{%scripts%}}{{%renderer%}}</footer></body></html>"""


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
    without a browser. None of them keeps anything between calls.
    """

    def __init__(self, simulator: Simulator | None = None,
                 field: FieldTrajectory | None = None, *,
                 output_interval: float = OUTPUT_INTERVAL) -> None:
        self.simulator = simulator or Simulator()
        self.variables = settable(self.simulator.fmu)
        self.reference = preset_parameters(self.simulator, "sim1")
        self.field = (analyse_field(field, float(self.reference["spider.bodyLength"]))
                      if field is not None else None)
        self.output_interval = output_interval
        self._lock = threading.Lock()

    # -- runs ------------------------------------------------------------------------------------

    def analyse(self, values: Mapping) -> Run:
        """One launch through the shared simulator, analysed (serialised by a lock)."""
        with self._lock:
            return analyse(self.simulator, values, output_interval=self.output_interval)

    @property
    def reference_mass(self) -> float:
        """The teaching challenge's spider mass (Simulation 1's), kg."""
        return float(self.reference["spider.mass"])

    def initial_design(self) -> dict:
        """The design a new page starts with: Simulation 1's controlled parameters."""
        return controls.controlled(self.reference)

    # -- callbacks -------------------------------------------------------------------------------

    def preset_inputs(self, preset: str, number_ids: list[dict]) -> tuple[list, list]:
        """Box values and switches of a preset (on choosing it, and on Reset)."""
        shown = controls.display_values(preset_parameters(self.simulator, preset))
        return [shown["numbers"][i["name"]] for i in number_ids], shown["switches"]

    def read_design(self, numbers: list, number_ids: list[dict], switches: list) -> tuple:
        """The design store from the boxes, or a refusal: (store, message, box classes).

        A value outside its declared range (or not a number) is refused: the store keeps the
        last accepted design, so the refused value never reaches the FMU.
        """
        given = {i["name"]: value for i, value in zip(number_ids, numbers)}
        values, refusals = controls.read_inputs(self.variables, given, switches or [])
        classes = ["number refused" if i["name"] in refusals else "number" for i in number_ids]
        if refusals:
            return no_update, "\n".join(refusals.values()), classes
        return values, "", classes

    def redraw(self, design: Mapping, pinned: Mapping | None) -> tuple:
        """Every view of a design: figures, tables, targets and a status line.

        Returns
        -------
        tuple
            Figures in :data:`GRAPHS` order, the metrics and equivalents tables, the targets
            and the status text; on a failed launch no view changes and the status says why.
        """
        start = time.perf_counter()
        try:
            run = self.analyse(design)
            pin = self.analyse(pinned) if pinned else None
        except SlingctlError as exc:
            return (*[no_update] * (len(GRAPHS) + 3), f"launch failed: {exc}")
        computed = time.perf_counter()
        figs = figures.view_figures(run, field=self.field, pinned=pin)
        blocks = tables.view_tables(run, field=self.field, pinned=pin)
        targets = teaching.targets_view(teaching.assess(run, self.reference_mass))
        drawn = time.perf_counter()
        status = (f"launch and analysis {1e3 * (computed - start):.0f} ms, views "
                  f"{1e3 * (drawn - computed):.0f} ms"
                  + (" — compare mode: the pinned run is dashed grey" if pin else ""))
        return (*[figs[name] for name in GRAPHS], tables.dash_table(blocks["metrics"]),
                tables.dash_table(blocks["equivalents"]), targets, status)

    @staticmethod
    def pin(trigger: str | None, design: Mapping) -> Mapping | None:
        """The pinned store: the current design on Pin, nothing on Unpin."""
        return dict(design) if trigger == "pin" else None

    def snapshot(self, design: Mapping, pinned: Mapping | None) -> dict:
        """dcc.Download data of the current view's offline HTML snapshot."""
        run, pin = self.analyse(design), self.analyse(pinned) if pinned else None
        page = export.snapshot_html(run, field=self.field, pinned=pin,
                                    reference_mass=self.reference_mass)
        return dcc.send_string(page, "slingshot-web-snapshot.html")

    def pngs(self, design: Mapping, pinned: Mapping | None) -> dict:
        """dcc.Download data of a zip of a PNG of each figure of the current view."""
        run, pin = self.analyse(design), self.analyse(pinned) if pinned else None
        archive = export.png_zip(figures.view_figures(run, field=self.field, pinned=pin))
        return dcc.send_bytes(archive, "slingshot-web-figures.zip")


def layout(dashboard: Dashboard) -> html.Div:
    """The page."""
    buttons = html.Div([
        html.Button("Pin this run (compare)", id="pin",
                    title="keep this run and overlay the next ones on it"),
        html.Button("Unpin", id="unpin"),
        html.Button("Download HTML snapshot", id="export-html",
                    title="the current view as one self-contained, offline HTML file"),
        html.Button("Download PNGs", id="export-png", title="a PNG of each figure (zip)"),
    ], className="buttons")
    explore = html.Div([
        html.Div([dcc.Graph(id=name, config={"displaylogo": False}) for name in GRAPHS],
                 className="graphs"),
        html.Div([html.Div(id="metrics"), html.Div(id="equivalents")], className="tables"),
    ])
    return html.Div([
        html.Header([html.H1("Slingshot spider web: the launch as a step response"),
                     html.P("Each change re-runs the launch through the FMU. Values outside "
                            "the FMU's declared ranges are refused.")]),
        html.Div([
            html.Div([controls.panel(dashboard.reference), buttons], className="sidebar"),
            html.Div([
                html.Div(id="refusals"), html.Div(id="status"),
                dcc.Loading(html.Div([dcc.Download(id="download-html"),
                                      dcc.Download(id="download-png")]), type="dot"),
                dcc.Tabs([dcc.Tab(explore, label="Explore", value="explore"),
                          dcc.Tab(teaching.panel(), label="Teaching", value="teaching")],
                         value="explore", id="tabs"),
            ], className="views"),
        ], className="main"),
        dcc.Store(id=DESIGN, storage_type="memory", data=dashboard.initial_design()),
        dcc.Store(id=PINNED, storage_type="memory", data=None),
    ])


def create_app(dashboard: Dashboard) -> dash.Dash:
    """The Dash app of a dashboard, its scripts and styles served from this machine."""
    app = dash.Dash(__name__, title="slingshot-web dashboard", serve_locally=True,
                    update_title=None, index_string=INDEX)
    app.layout = layout(dashboard)
    numbers = {"role": controls.NUMBER, "name": ALL}

    @app.callback(Output(numbers, "value", allow_duplicate=True),
                  Output(controls.SWITCHES_ID, "value"),
                  Input(controls.PRESET_ID, "value"), Input(controls.RESET_ID, "n_clicks"),
                  State(numbers, "id"), prevent_initial_call=True)
    def _preset(preset, _reset, ids):
        return dashboard.preset_inputs(preset, ids)

    app.clientside_callback(controls.SYNC_MULTIPLE_JS,
                            Output({"role": controls.SLIDER, "name": MATCH}, "value"),
                            Output({"role": controls.NUMBER, "name": MATCH}, "value"),
                            Input({"role": controls.SLIDER, "name": MATCH}, "value"),
                            Input({"role": controls.NUMBER, "name": MATCH}, "value"),
                            prevent_initial_call=True)

    @app.callback(Output(DESIGN, "data"), Output("refusals", "children"),
                  Output(numbers, "className"),
                  Input(numbers, "value"), Input(controls.SWITCHES_ID, "value"),
                  State(numbers, "id"), prevent_initial_call=True)
    def _read(values, switches, ids):
        return dashboard.read_design(values, ids, switches)

    @app.callback(*[Output(name, "figure") for name in GRAPHS],
                  Output("metrics", "children"), Output("equivalents", "children"),
                  Output("targets", "children"), Output("status", "children"),
                  Input(DESIGN, "data"), Input(PINNED, "data"))
    def _redraw(design, pinned):
        return dashboard.redraw(design, pinned)

    @app.callback(Output(PINNED, "data"), Input("pin", "n_clicks"), Input("unpin", "n_clicks"),
                  State(DESIGN, "data"), prevent_initial_call=True)
    def _pin(_pin, _unpin, design):
        return dashboard.pin(ctx.triggered_id, design)

    @app.callback(Output("download-html", "data"), Input("export-html", "n_clicks"),
                  State(DESIGN, "data"), State(PINNED, "data"), prevent_initial_call=True)
    def _snapshot(_clicks, design, pinned):
        return dashboard.snapshot(design, pinned)

    @app.callback(Output("download-png", "data"), Input("export-png", "n_clicks"),
                  State(DESIGN, "data"), State(PINNED, "data"), prevent_initial_call=True)
    def _pngs(_clicks, design, pinned):
        return dashboard.pngs(design, pinned)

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
