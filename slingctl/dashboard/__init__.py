"""The step-response dashboard: a local Dash page that re-runs the launch on every change.

The figure builders work without the page, e.g. in a notebook::

    import plotly.graph_objects as go
    from slingctl import Simulator
    from slingctl.dashboard import analyse, view_figures, write_snapshot
    sim = Simulator()
    run = analyse(sim, sim.resolve("sim2", {"web.dragScale": 2.0}))
    go.Figure(view_figures(run)["splane"]).show()
    write_snapshot("sim2-drag2.html", run)

Modules: ``run`` (a launch and its analysis), ``figures`` and ``tables`` (the views),
``decimate`` (traces at screen resolution), ``controls`` (parameters in display units, range
checks), ``teaching`` (the design challenge's targets, requirements, hints, lessons),
``teachview`` (the Teaching tab), ``export`` (HTML snapshot, PNGs), ``app`` (layout, callbacks,
server), ``screenshots`` (the README's pictures, on request).
"""

from .export import png_zip, snapshot_html, write_pngs, write_snapshot
from .figures import (forces_figure, path_figure, response_figure, splane_figure,
                      view_figures)
from .run import FieldRun, Run, analyse, analyse_field, preset_parameters
from .tables import view_tables

__all__ = ["FieldRun", "Run", "analyse", "analyse_field", "forces_figure", "path_figure",
           "png_zip", "preset_parameters", "response_figure", "snapshot_html",
           "splane_figure", "view_figures", "view_tables", "write_pngs", "write_snapshot"]
