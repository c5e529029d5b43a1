"""The dashboard's tables as plain data, and their two renderings: the page's and the snapshot's.

A :class:`Table` is rows of :class:`Cell` (text and a tooltip); the page shows it in a place made
once by :func:`table_place`, each redraw sending only its HTML (:func:`page_html`), the offline
snapshot with :func:`html_table`. The builders here turn step
metrics, equivalent second-order systems and the design into tables.
"""

from __future__ import annotations

import html as html_text
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

from dash import dcc

from ..equivalent import does_not_apply
from ..metrics import StepMetrics
from ..stability import AXIS_TOLERANCE
from . import controls, figures
from .run import FieldRun, Run

CURRENT, PINNED, FIELD = "current", "pinned", "field"
COLUMN_TITLES = {CURRENT: "this run", PINNED: "pinned run", FIELD: "field"}
#: Metric rows: StepMetrics attribute, label, definition, display unit, factor to it.
METRIC_ROWS = (
    ("rise_time", "rise time", "10 % → 90 % of the final value (classical = paper)", "ms", 1e3),
    ("peak", "peak", "largest displacement from the release (classical = paper)", "mm", 1e3),
    ("peak_time", "peak time", "time of the peak from the release (classical = paper)", "ms",
     1e3),
    ("overshoot", "overshoot", "(y_max − y_eq) / (y_eq − y0) (classical = paper)", "%", 1e2),
    ("settling_time_relative", "settling time, 2 %",
     "classical: from the last exit of a band of 2 % of the step", "ms", 1e3),
    ("settling_time_absolute", "settling time, ±1 BL",
     "classical: from the last exit of a band of ±1 body length", "ms", 1e3),
    ("settling_time_paper", "settling time, paper's",
     "paper's: first extremum after the peak within ±1 body length", "ms", 1e3),
)
SETTLING_ROWS = ("settling_time_relative", "settling_time_absolute", "settling_time_paper")


@dataclass(frozen=True)
class Cell:
    """One table cell: its text, a tooltip (empty for none) and a CSS class (e.g. "ok")."""

    text: str
    title: str = ""
    kind: str = ""


@dataclass(frozen=True)
class Table:
    """A table with a key (for element ids), a caption, a header and keyed rows.

    Attributes
    ----------
    key : str
        Identifies the table; the page's cell ids are ``"<key>--<row key>--<column key>"``.
    caption : str
        Shown above the table.
    columns : tuple of (str, str)
        Column keys and header texts.
    rows : tuple of (str, tuple of Cell)
        Row keys and one cell per column.
    note : str
        Shown below the table.
    """

    key: str
    caption: str
    columns: tuple
    rows: tuple
    note: str = ""


def format_value(value: float, factor: float, unit: str) -> str:
    """A metric in its display unit, e.g. ``"25.6 %"`` or ``"21.67 ms"``; "—" for NaN."""
    if not math.isfinite(value):
        return "—"
    digits = 1 if unit == "%" else 2
    return f"{value * factor:.{digits}f} {unit}"


def metrics_table(columns: Mapping[str, StepMetrics]) -> Table:
    """The step metrics of each run, classical and paper's definitions, one column per run.

    Parameters
    ----------
    columns : mapping of str to StepMetrics
        ``{column key: metrics}``, keys from ``"current"``, ``"pinned"``, ``"field"``.

    Returns
    -------
    Table
        Rows keyed by the StepMetrics attribute; a NaN metric reads "—" ("not settled" for a
        settling time) with the reason as tooltip.
    """
    rows = []
    for key, label, definition, unit, factor in METRIC_ROWS:
        cells = [Cell(label, definition)]
        for metrics in columns.values():
            value = getattr(metrics, key)
            text = format_value(value, factor, unit)
            if text == "—" and key in SETTLING_ROWS:
                text = "not settled"
            cells.append(Cell(text, metrics.reasons.get(key, "")))
        rows.append((key, tuple(cells)))
    return Table("metrics", "Step-response metrics", _header("metric", columns), tuple(rows),
                 "Model runs: final value the rest point (y_eq = −y0), interpolated between "
                 "samples. Field: final value its last frame, on-sample as in the paper's "
                 "Table 2.")


def pin_key(k: int) -> str:
    """Column key of the k-th pinned run."""
    return f"{PINNED}{k + 1}"


def column_title(key: str) -> str:
    """Header text of a column key."""
    if key.startswith(PINNED) and key != PINNED:
        return f"pinned {key[len(PINNED):]}"
    return COLUMN_TITLES[key]


def equivalents_table(columns: Mapping) -> Table:
    """Equivalent second-order ζ and ωn of each run by each method, where the method applies.

    Parameters
    ----------
    columns : mapping of str to Run or FieldRun
        ``{column key: run}``; each run's ``equivalents`` (the same methods in the same order).

    Returns
    -------
    Table
        Rows keyed by method; the method's cell has when it applies as tooltip; a value cell
        reads "does not apply: <why>" when
        :func:`slingctl.equivalent.does_not_apply` says so.
    """
    runs = list(columns.values())
    first = runs[0].equivalents
    verdicts = [(r.equivalents, getattr(r, "validity", None)) for r in runs]
    rows = []
    for k, estimate in enumerate(first):
        cells = [Cell(estimate.method, estimate.applies)]
        for estimates, validity in verdicts:
            e = estimates[k]
            verdict = does_not_apply(e, validity is None or validity.valid)
            text = verdict or f"ζ = {figures.number(e.zeta, '.3f')}, ωn = {e.wn:.0f} rad/s"
            cells.append(Cell(text, e.note, "na" if verdict else ""))
        rows.append((estimate.method, tuple(cells)))
    return Table("equivalents", "Equivalent second-order system", _header("method", columns),
                 tuple(rows), "Each method's 'applies when' (hover the method) is checked on "
                 "the run; where it fails the method gives no number.")


def _per_pole(mode, which: int, style: str) -> str:
    """ωn (which = 0) or ζ (1) per pole as control.damp: one value for a complex pair."""
    shown = mode.damp[:1] if mode.label != "real" else mode.damp
    return ", ".join("n/a" if math.isnan(d[which]) else figures.number(d[which], style)
                     for d in shown)


def poles_table(run: Run, groups) -> Table:
    """ζ and ωn of each mode of the s-plane's operating points, per pole, and what each point
    is (a snapshot of the moving web, or the rest point where the dynamics switch)."""
    rows = []
    for point in figures.shown_points(run, groups):
        for mode in point.modes:
            rows.append((f"{point.name}--{mode.label}", (
                Cell(figures.POINT_LABELS.get(point.name, point.name), point.regime),
                Cell(point.kind, point.notes[0] if point.notes else ""),
                Cell(mode.label), Cell(_per_pole(mode, 1, ".3f")), Cell(_per_pole(mode, 0, ".0f")),
                Cell(mode.stability))))
    return Table("poles", "Modes at the shown operating points",
                 (("point", "point"), ("kind", "kind"), ("mode", "mode"), ("zeta", "ζ"),
                  ("wn", "ωn (rad/s)"), ("stability", "stability")),
                 tuple(rows), "ζ = −Re p/|p| and ωn = |p| per pole (a real pair lists both). "
                 "Negative ζ: the mode grows (anti-damped); marginal: a pole within "
                 f"{AXIS_TOLERANCE:g} of the largest pole magnitude of the imaginary axis. "
                 "Snapshot: the web moves through the point; its poles hold while the regime "
                 "lasts, not as a resting state.")


def pins_table(current: Mapping, pinned: Sequence[Mapping], reference: Mapping) -> Table:
    """The parameters of this run and each pinned run that differ from `reference`."""
    designs = [current, *pinned]
    rows = []
    for c in controls.CONTROLS:
        if any(not math.isclose(d[c.name], reference[c.name]) for d in designs):
            rows.append((c.name, (Cell(c.label, c.name),
                                  *[Cell(_with_unit(c, d[c.name])) for d in designs])))
    for name, text in controls.SWITCHES:
        if any(bool(d[name]) != bool(reference[name]) for d in designs):
            rows.append((name, (Cell(text, name),
                                *[Cell("on" if d[name] else "off") for d in designs])))
    columns = (("parameter", "parameter"), (CURRENT, "this run"),
               *[(pin_key(k), column_title(pin_key(k))) for k in range(len(pinned))])
    return Table("pins", "Runs compared: what differs from Simulation 1", columns,
                 tuple(rows) or (("same", (Cell("every parameter as Simulation 1"),
                                           *[Cell("") for _ in designs])),))


def design_table(parameters: Mapping) -> Table:
    """The design a run was made with: every parameter the page controls, in display units."""
    rows = [(c.name, (Cell(c.label, c.name), Cell(_with_unit(c, parameters[c.name]))))
            for c in controls.CONTROLS]
    rows += [(name, (Cell(text, name), Cell("on" if parameters[name] else "off")))
             for name, text in controls.SWITCHES]
    return Table("design", "Design", (("parameter", "parameter"), ("value", "value")),
                 tuple(rows))


def view_tables(run: Run, *, field: FieldRun | None = None, pinned=None) -> dict[str, Table]:
    """The metrics and equivalents tables of the page for one launch.

    Parameters
    ----------
    run : Run
        The launch.
    field : FieldRun, optional
        A measured launch: a column of its own (read as the paper reads it).
    pinned : Run or sequence of Run, optional
        Pinned launches: a column each.

    Returns
    -------
    dict of str to Table
        ``"metrics"`` and ``"equivalents"``.
    """
    runs = {CURRENT: run}
    runs.update({pin_key(k): pin for k, pin in enumerate(figures.pins(pinned))})
    if field is not None:
        runs[FIELD] = field
    marks = {k: mark for k, r in runs.items() if (mark := run_mark(r))}
    return {"metrics": marked(metrics_table({k: r.metrics for k, r in runs.items()}), marks),
            "equivalents": equivalents_table(runs)}


def run_mark(run) -> str:
    """Why a run's numbers describe no spider's web ("" when they do): not a physical launch
    (:mod:`slingctl.validity`), or a stiffness no silk has."""
    if isinstance(run, FieldRun):
        return ""
    if not run.validity.valid:
        return f"✘ not a physical launch: {run.validity.reason}"
    return f"⚠ {'; '.join(run.flags)}" if run.flags else ""


def marked(table: Table, marks: Mapping[str, str]) -> Table:
    """`table` with the cells of each marked column (``{column key: why}``) drawn as failing,
    the reason as their tooltip, and the column's title saying so."""
    if not marks:
        return table
    keys = [key for key, _ in table.columns]
    columns = tuple((key, f"{title} {marks[key][0]}" if key in marks else title)
                    for key, title in table.columns)
    rows = tuple((row, tuple(Cell(c.text, marks[keys[i]], "fail") if keys[i] in marks else c
                             for i, c in enumerate(cells)))
                 for row, cells in table.rows)
    notes = [f"{column_title(key)}: {why}" for key, why in marks.items()]
    return Table(table.key, table.caption, columns, rows,
                 " ".join([*notes, table.note]).strip())


def _with_unit(control: controls.Control, value: float) -> str:
    unit = f" {control.unit}" if control.unit else ""
    return f"{controls.to_display(control, value):g}{unit}"


def _header(first: str, columns: Mapping) -> tuple:
    return ((first, first),) + tuple((key, column_title(key)) for key in columns)


def cell_id(table: Table, row: str, column: str) -> str:
    """Element id of a cell in the page."""
    return f"{table.key}--{row}--{column}"


def table_place(key: str) -> dcc.Markdown:
    """The page's place for the table `key`: one component whose id is the key, empty until
    the first redraw, which (like every later one) sets only its text, :func:`page_html` (the
    page keeps the component; one HTML component renders much faster than one per cell)."""
    return dcc.Markdown("", id=key, dangerously_allow_html=True, className="table-md")


def page_html(table: Table) -> str:
    """The table's HTML in the page: :func:`html_table` with the cell ids."""
    return html_table(table, ids=True)


def html_table(table: Table, ids: bool = False) -> str:
    """The table as an HTML fragment (the snapshot's; with `ids`, each cell has its
    :func:`cell_id` and the table ``"<key>-table"``, as the page needs)."""
    esc = html_text.escape
    keys = [key for key, _ in table.columns]

    def cell(row, key, c):
        where = f' id="{esc(cell_id(table, row, key))}"' if ids else ""
        return f'<td{where} title="{esc(c.title)}" class="{esc(c.kind)}">{esc(c.text)}</td>'

    head = "".join(f"<th>{esc(text)}</th>" for _, text in table.columns)
    body = "".join("<tr>" + "".join(cell(row, key, c) for key, c in zip(keys, cells)) + "</tr>"
                   for row, cells in table.rows)
    note = f'<p class="note">{esc(table.note)}</p>' if table.note else ""
    table_id = f' id="{esc(table.key)}-table"' if ids else ""
    return (f'<div class="table-block"><h4>{esc(table.caption)}</h4><table class="data"'
            f"{table_id}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>{note}"
            "</div>")
