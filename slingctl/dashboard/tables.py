"""The dashboard's tables as plain data, and their two renderings: Dash components and HTML.

A :class:`Table` is rows of :class:`Cell` (text and a tooltip); the page renders it with
:func:`dash_table`, the offline snapshot with :func:`html_table`. The builders here turn step
metrics, equivalent second-order systems and the design into tables.
"""

from __future__ import annotations

import html as html_text
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

from dash import html

from ..metrics import StepMetrics
from . import controls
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
    """One table cell: its text and a tooltip (empty for none)."""

    text: str
    title: str = ""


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


def equivalents_table(columns: Mapping[str, Sequence]) -> Table:
    """Equivalent second-order ζ and ωn of each run by each method.

    Parameters
    ----------
    columns : mapping of str to sequence of SecondOrderEstimate
        ``{column key: estimates}`` as :func:`slingctl.equivalent.equivalent_second_order`
        returns them (the same methods in the same order for each column).

    Returns
    -------
    Table
        Rows keyed by method; the method's cell has when it applies as tooltip, each value
        cell its note.
    """
    first = next(iter(columns.values()))
    rows = []
    for k, estimate in enumerate(first):
        cells = [Cell(estimate.method, estimate.applies)]
        for estimates in columns.values():
            e = estimates[k]
            text = (f"ζ = {e.zeta:.3f}, ωn = {e.wn:.0f} rad/s"
                    if math.isfinite(e.zeta) and math.isfinite(e.wn) else "—")
            cells.append(Cell(text, e.note))
        rows.append((estimate.method, tuple(cells)))
    return Table("equivalents", "Equivalent second-order system", _header("method", columns),
                 tuple(rows), "Hover a method for when it applies, a value for what it was "
                 "computed from.")


def design_table(parameters: Mapping) -> Table:
    """The design a run was made with: every parameter the page controls, in display units."""
    rows = [(c.name, (Cell(c.label, c.name), Cell(_with_unit(c, parameters[c.name]))))
            for c in controls.CONTROLS]
    rows += [(name, (Cell(text, name), Cell("on" if parameters[name] else "off")))
             for name, text in controls.SWITCHES]
    return Table("design", "Design", (("parameter", "parameter"), ("value", "value")),
                 tuple(rows))


def view_tables(run: Run, *, field: FieldRun | None = None,
                pinned: Run | None = None) -> dict[str, Table]:
    """The metrics and equivalents tables of the page for one launch.

    Parameters
    ----------
    run : Run
        The launch.
    field : FieldRun, optional
        A measured launch: a column of its own (read as the paper reads it).
    pinned : Run, optional
        A pinned launch: a column of its own.

    Returns
    -------
    dict of str to Table
        ``"metrics"`` and ``"equivalents"``.
    """
    metrics = {CURRENT: run.metrics}
    equivalents = {CURRENT: run.equivalents}
    if pinned is not None:
        metrics[PINNED], equivalents[PINNED] = pinned.metrics, pinned.equivalents
    if field is not None:
        metrics[FIELD], equivalents[FIELD] = field.metrics, field.equivalents
    return {"metrics": metrics_table(metrics), "equivalents": equivalents_table(equivalents)}


def _with_unit(control: controls.Control, value: float) -> str:
    unit = f" {control.unit}" if control.unit else ""
    return f"{controls.to_display(control, value):g}{unit}"


def _header(first: str, columns: Mapping) -> tuple:
    return ((first, first),) + tuple((key, COLUMN_TITLES[key]) for key in columns)


def cell_id(table: Table, row: str, column: str) -> str:
    """Element id of a cell in the page."""
    return f"{table.key}--{row}--{column}"


def dash_table(table: Table) -> html.Div:
    """The table as Dash components (each cell with its id and tooltip)."""
    keys = [key for key, _ in table.columns]
    head = html.Tr([html.Th(text) for _, text in table.columns])
    body = [html.Tr([html.Td(cell.text, title=cell.title or None, id=cell_id(table, row, key))
                     for key, cell in zip(keys, cells)]) for row, cells in table.rows]
    parts = [html.H4(table.caption), html.Table([html.Thead(head), html.Tbody(body)],
                                                className="data", id=f"{table.key}-table")]
    if table.note:
        parts.append(html.P(table.note, className="note"))
    return html.Div(parts, className="table-block")


def html_table(table: Table) -> str:
    """The table as an HTML fragment (for the offline snapshot)."""
    esc = html_text.escape
    head = "".join(f"<th>{esc(text)}</th>" for _, text in table.columns)
    body = "".join(
        "<tr>" + "".join(f'<td title="{esc(c.title)}">{esc(c.text)}</td>' for c in cells)
        + "</tr>" for _, cells in table.rows)
    note = f'<p class="note">{esc(table.note)}</p>' if table.note else ""
    return (f'<div class="table-block"><h4>{esc(table.caption)}</h4><table class="data">'
            f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>{note}</div>")
