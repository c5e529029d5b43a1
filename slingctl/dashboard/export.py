"""Export the current view: a self-contained HTML snapshot and a PNG of each figure.

The snapshot inlines plotly.js (``include_plotlyjs=True``) and loads nothing else, so it opens
offline from a file, without a server. The PNGs are drawn by kaleido, which drives a local
Chrome or Chromium (it finds ``chromium`` on the PATH; set ``BROWSER_PATH`` to choose another).
"""

from __future__ import annotations

import datetime as _dt
import html as html_text
import io
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Mapping

import plotly.io as pio

from ..errors import SlingctlError
from ..fileio import replace, write_text
from . import figures, tables, teaching, teachview
from .run import FieldRun, Run

#: Width of the exported PNGs in pixels (the height is each figure's own).
PNG_WIDTH = 1100
SNAPSHOT_STYLE = """
body { font-family: Arial, sans-serif; margin: 1.5em; color: #222; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(min(100%, 560px), 1fr));
  gap: 1em; }
.grid > div { min-width: 0; overflow: hidden; }
table.data { border-collapse: collapse; font-size: 13px; }
table.data th, table.data td { border: 1px solid #ddd; padding: 3px 8px; text-align: left; }
table.data th { background: #f3f3f3; }
.tables { display: flex; flex-wrap: wrap; gap: 2em; align-items: flex-start; }
.note { color: #666; font-size: 12px; max-width: 48em; }
"""


def teaching_figures(run: Run, pinned=None, locus: list | None = None) -> dict[str, dict]:
    """The Teaching tab's figures: y(t) against the targets and the allowed s-plane region."""
    return {"teach-response": teachview.response(run, figures.pins(pinned), None, False),
            "teach-splane": teachview.splane(run, figures.pins(pinned), False, locus)}


def snapshot_html(run: Run, *, field: FieldRun | None = None, pinned=None,
                  reference_mass: float | None = None, hint_text: str = "",
                  locus: list | None = None) -> str:
    """The current view as one self-contained HTML page.

    Parameters
    ----------
    run : Run
        The launch shown.
    field : FieldRun, optional
        A measured launch overlaid and tabulated.
    pinned : Run or sequence of Run, optional
        Pinned launches overlaid (compare mode).
    reference_mass : float, optional
        The teaching challenge's spider mass, kg; with it the Teaching tab is included: its
        figures, the design targets and the second-order requirements.
    hint_text : str
        The Teaching tab's hint, if one was searched for.
    locus : list, optional
        The Teaching s-plane's root-locus traces.

    Returns
    -------
    str
        HTML with plotly.js inlined once; every figure, the metrics, equivalents and design
        tables (and the targets).
    """
    # each figure fills its grid cell and follows the window's width (responsive); the grid
    # has its columns before the first figure is drawn (auto-fill keeps empty tracks)
    figs = figures.view_figures(run, field=field, pinned=pinned)
    if reference_mass is not None:
        figs.update(teaching_figures(run, pinned, locus))
    plots = [pio.to_html(fig, full_html=False, include_plotlyjs=k == 0, validate=False,
                         config={"displaylogo": False, "responsive": True},
                         default_width="100%", div_id=f"snapshot-{name}")
             for k, (name, fig) in enumerate(figs.items())]
    blocks = list(tables.view_tables(run, field=field, pinned=pinned).values())
    if reference_mass is not None:
        verdicts = teaching.assess(run)
        blocks += [teaching.targets_table(verdicts),
                   teaching.requirements_table(run, verdicts)]
    blocks.append(tables.design_table(run.parameters))
    stamp = _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    title = "Slingshot-web launch: snapshot"
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{title}</title>"
            f"<style>{SNAPSHOT_STYLE}</style></head><body><h1>{title}</h1>"
            f"<p class=\"note\">Exported {html_text.escape(stamp)} by slingctl's dashboard. "
            "Self-contained: opens offline.</p>"
            + _validity_banner(run) +
            f"<div class=\"grid\">{''.join(plots)}</div>"
            f"<div class=\"tables\">{''.join(tables.html_table(t) for t in blocks)}</div>"
            + (f"<p>{html_text.escape(teachview.mass_rule(run, reference_mass))}</p>"
               if reference_mass is not None else "")
            + (f"<h4>Hint from the model</h4><p class=\"hint\">{html_text.escape(hint_text)}</p>"
               if hint_text else "") +
            "</body></html>\n")


def _validity_banner(run: Run) -> str:
    if run.validity.valid:
        return ""
    esc = html_text.escape
    return (f'<p class="invalid"><b>Not a physical launch:</b> {esc(run.validity.reason)}. '
            f"<b>What to do:</b> {esc(run.validity.advice)}</p>")


def write_snapshot(path: str | os.PathLike, run: Run, **options) -> Path:
    """Write :func:`snapshot_html` to `path` atomically; options as for it."""
    return write_text(path, snapshot_html(run, **options))


def write_pngs(folder: str | os.PathLike, figs: Mapping[str, dict]) -> list[Path]:
    """Write ``<folder>/<name>.png`` for each figure, drawn by kaleido in one browser session.

    Parameters
    ----------
    folder : path
        An existing folder.
    figs : mapping of str to dict
        Plotly figures by name (e.g. from :func:`~slingctl.dashboard.figures.view_figures`).

    Returns
    -------
    list of pathlib.Path
        The PNG files, in the order of `figs`; each appears only once complete.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise SlingctlError(f"cannot write PNGs to {folder}: the folder does not exist")
    with tempfile.TemporaryDirectory(dir=folder, prefix=".png-") as scratch:
        drafts = [Path(scratch) / f"{name}.png" for name in figs]
        pio.write_images(list(figs.values()), drafts, format="png", width=PNG_WIDTH)
        paths = [folder / draft.name for draft in drafts]
        for draft, path in zip(drafts, paths):
            replace(draft, path)
    return paths


def png_zip(figs: Mapping[str, dict], notes: Mapping[str, str] | None = None) -> bytes:
    """A zip archive holding ``<name>.png`` for each figure, and each non-empty text of
    `notes` (``{file name: text}``, e.g. the Teaching tab's hint)."""
    buffer = io.BytesIO()
    with tempfile.TemporaryDirectory() as scratch, \
            zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in write_pngs(scratch, figs):
            archive.write(path, path.name)
        for name, text in (notes or {}).items():
            if text:
                archive.writestr(name, text + "\n")
    return buffer.getvalue()
