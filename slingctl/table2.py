"""The paper's Table 2 (field data against Simulations 1 and 2), reproduced cell by cell.

Every cell holds this project's value beside the paper's and the relative error between them.
How each column is read (MODEL.md sections 5 and 6):

Field data
    The raw recording, y relative to its first frame, final value = the last frame (85 ms),
    on-sample convention as in the paper (every time is a recorded frame's); the
    interpolated value is shown beside it.
Simulations 1 and 2
    The FMU's reference formulation at the presets ``sim1`` and ``sim2``, 200 ms at 0.1 ms.
    The final value is y 95 ms after release, as the authors' reference script takes it; this
    is what reproduces the numbers of MODEL.md section 6 (Simulation 2: overshoot 23.93 %
    against the paper's 23.89 %; with the true final value y_eq = 0 it would be 23.41 %).
    Times use the interpolated convention, which on the dense grid differs from on-sample by
    less than one output interval and does not depend on it (it gives the 21.67 ms peak time
    of the reference script under Octave).  The value with the rest point as final value
    (y_eq = 0, the web's only equilibrium) is shown beside it.

Cells that cannot match carry the explanation of MODEL.md section 6.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Mapping, Sequence

import numpy as np

from .errors import SlingctlError
from .fielddata import FieldTrajectory
from .metrics import StepMetrics, step_metrics
from .simulator import Simulator
from .tables import markdown_table
from .trajectory import Trajectory

#: Time after release at which the reference script reads the simulations' final value, s.
REFERENCE_FINAL_TIME = 0.095
#: Launch settings of the simulation columns.
STOP_TIME = 0.2
OUTPUT_INTERVAL = 1e-4
#: A cell "matches" the paper when its relative error is at most this.
MATCH_TOLERANCE = 0.02
SIMULATION_PRESETS = {"sim1": "Sim 1", "sim2": "Sim 2"}


@dataclass(frozen=True)
class RowSpec:
    """One row of Table 2: which metric it shows and in what unit.

    Attributes
    ----------
    key : str
        Row identifier (``"rise_time"``, ``"settling_time_absolute"``...).
    label : str
        Human-readable row name.
    unit : str
        Display unit (``"ms"``, ``"mm"`` or ``"%"``).
    metric : str
        The :class:`~slingctl.metrics.StepMetrics` attribute it reads.
    scale : float
        Factor from the metric's SI value to the display unit.
    paper_row : str
        Key of the paper's row it is compared with (both settling rows use the paper's one
        settling time).
    """

    key: str
    label: str
    unit: str
    metric: str
    scale: float
    paper_row: str


ROWS = (
    RowSpec("rise_time", "Rise time 10-90%", "ms", "rise_time", 1e3, "rise_time"),
    RowSpec("peak", "Peak", "mm", "peak", 1e3, "peak"),
    RowSpec("peak_time", "Peak time", "ms", "peak_time", 1e3, "peak_time"),
    RowSpec("overshoot", "Overshoot", "%", "overshoot", 1e2, "overshoot"),
    RowSpec("settling_time_paper", "Settling, paper", "ms",
            "settling_time_paper", 1e3, "settling_time"),
    RowSpec("settling_time_absolute", "Settling, +-1 BL", "ms",
            "settling_time_absolute", 1e3, "settling_time"),
)

#: The paper's Table 2, in the display units of :data:`ROWS`.
PAPER_TABLE2: dict[str, dict[str, float]] = {
    "field": {"rise_time": 9.48, "peak": 14.58, "peak_time": 20.81, "overshoot": 17.93,
              "settling_time": 37.84},
    "sim1": {"rise_time": 9.6, "peak": 15.07, "peak_time": 20.25, "overshoot": 30.5,
             "settling_time": 60.0},
    "sim2": {"rise_time": 9.6, "peak": 14.81, "peak_time": 20.5, "overshoot": 23.89,
             "settling_time": 40.0},
}

_SIM_SETTLING = ("The paper's simulated settling times (60 ms, 40 ms) match neither settling "
                 "definition exactly (MODEL.md section 6).")
#: Why a cell cannot match the paper, by (column, row): MODEL.md sections 5 and 6.
EXPLANATIONS: dict[tuple[str, str], str] = {
    ("field", "settling_time_absolute"): (
        "The paper's 37.84 ms is its own rule (first extremum after the peak within +-1 BL); "
        "the classical +-1 BL time (the last exit from the band) is another quantity, shown "
        "for comparison (MODEL.md section 5)."),
    ("sim1", "peak_time"): (
        "The paper's 20.25 ms cannot be obtained from the published reference "
        "implementation: it gives 21.67 ms under Octave as well (MODEL.md section 6)."),
    ("sim1", "overshoot"): (
        "The paper's 30.5 % cannot be obtained from the published reference implementation, "
        "which gives about 25 % (MODEL.md section 6)."),
    ("sim1", "settling_time_paper"): _SIM_SETTLING,
    ("sim1", "settling_time_absolute"): _SIM_SETTLING,
    ("sim2", "settling_time_paper"): _SIM_SETTLING,
    ("sim2", "settling_time_absolute"): _SIM_SETTLING,
}


@dataclass(frozen=True)
class Column:
    """How one column of Table 2 was computed.

    Attributes
    ----------
    key : str
        ``"field"``, ``"sim1"`` or ``"sim2"``.
    title : str
        Column heading (``"Field"``, ``"Sim 1"``, ``"Sim 2"``).
    method : str
        How the main value and the one beside it are read, one sentence.
    alternative : str
        Heading of the value shown beside it (``"interp."`` or ``"y_eq=0"``).
    final_value : float
        Final value y_eq of the main value, m, relative to the first sample.
    alternative_final_value : float
        Final value of the alternative, m, relative to the first sample.
    """

    key: str
    title: str
    method: str
    alternative: str
    final_value: float
    alternative_final_value: float


@dataclass(frozen=True)
class Cell:
    """One cell: this project's value, the paper's, and why they differ if they cannot agree.

    Attributes
    ----------
    value : float
        This project's value in the row's display unit (NaN if the metric does not exist).
    paper : float
        The paper's value.
    relative_error : float
        ``(value - paper) / paper``, a fraction.
    alternative : float
        The value by the column's alternative reading (see :attr:`Column.alternative`).
    note : str
        The explanation when the cell cannot match the paper, else "".
    """

    value: float
    paper: float
    relative_error: float
    alternative: float
    note: str = ""

    @property
    def matches(self) -> bool:
        """Whether the value is within :data:`MATCH_TOLERANCE` of the paper's."""
        return abs(self.relative_error) <= MATCH_TOLERANCE


@dataclass(frozen=True)
class Row:
    """One metric across the three columns.

    Attributes
    ----------
    key, label, unit : str
        As in :class:`RowSpec`.
    cells : Mapping[str, Cell]
        By column key.
    """

    key: str
    label: str
    unit: str
    cells: Mapping[str, Cell]


@dataclass(frozen=True)
class Table2:
    """The reproduced Table 2.

    Attributes
    ----------
    columns : tuple of Column
        Field data, Simulation 1, Simulation 2.
    rows : tuple of Row
        One per entry of :data:`ROWS`.
    field_source : str
        The field recording read.
    """

    columns: tuple[Column, ...]
    rows: tuple[Row, ...]
    field_source: str

    def to_dict(self) -> dict:
        """Plain data: columns, and rows with one dict per cell (``matches`` included)."""
        return {
            "field_source": self.field_source,
            "match_tolerance": MATCH_TOLERANCE,
            "columns": [asdict(c) for c in self.columns],
            "rows": [{"key": r.key, "label": r.label, "unit": r.unit,
                      "cells": {k: {**asdict(c), "matches": c.matches}
                                for k, c in r.cells.items()}} for r in self.rows],
        }


def simulation_final_value(trajectory: Trajectory) -> float:
    """y 95 ms after release (linear between samples), the reference script's final value.

    Parameters
    ----------
    trajectory : Trajectory
        A launch recorded at least 95 ms past its release.

    Returns
    -------
    float
        ``y(release_time + 0.095)`` in m (absolute).
    """
    at = trajectory.release_time + REFERENCE_FINAL_TIME
    if not trajectory.time[0] <= at <= trajectory.time[-1]:
        raise SlingctlError(f"the launch must run until {at:g} s to read the final value at "
                            f"{REFERENCE_FINAL_TIME * 1e3:g} ms; raise the stop time")
    return float(np.interp(at, trajectory.time, trajectory.y))


def field_metrics(field: FieldTrajectory) -> tuple[StepMetrics, StepMetrics]:
    """The field column's metrics: on-sample (the paper's) and interpolated, y_eq = last frame."""
    return tuple(step_metrics(field.t, field.y, convention=c)
                 for c in ("on-sample", "interpolated"))


def simulation_metrics(trajectory: Trajectory) -> tuple[StepMetrics, StepMetrics]:
    """A simulation column's metrics: y_eq = y(95 ms), and y_eq = 0 (rest point); interpolated."""
    t, y = trajectory.time, trajectory.y
    return tuple(step_metrics(t, y, final_value=v, convention="interpolated",
                              t0=trajectory.release_time)
                 for v in (simulation_final_value(trajectory), 0.0))


def table2_from(field: FieldTrajectory, simulations: Mapping[str, Trajectory]) -> Table2:
    """Table 2 from the field recording and the launches of Simulations 1 and 2.

    Parameters
    ----------
    field : FieldTrajectory
        The measured launch.
    simulations : mapping
        ``{"sim1": Trajectory, "sim2": Trajectory}``, launches of those presets reaching at
        least 95 ms past release.

    Returns
    -------
    Table2
    """
    missing = [k for k in SIMULATION_PRESETS if k not in simulations]
    if missing:
        raise SlingctlError(f"Table 2 needs the launches {', '.join(missing)} as well")
    measured = field_metrics(field)
    columns = [(_column("field", "Field", measured, "the recording, on-sample convention (as "
                        "the paper), y_eq = last frame", "interp.", "interpolated convention"),
                measured)]
    for key, title in SIMULATION_PRESETS.items():
        metrics = simulation_metrics(simulations[key])
        columns.append((_column(key, title, metrics, f"preset {key}, interpolated convention, "
                                f"y_eq = y(95 ms) as the reference script", "y_eq=0",
                                "y_eq = 0, the rest point"), metrics))
    rows = tuple(Row(spec.key, spec.label, spec.unit,
                     {col.key: _cell(spec, col.key, *metrics) for col, metrics in columns})
                 for spec in ROWS)
    return Table2(tuple(col for col, _ in columns), rows, str(field.source))


def compute_table2(simulator: Simulator, field: FieldTrajectory) -> Table2:
    """Run Simulations 1 and 2 through `simulator` and reproduce Table 2 against `field`."""
    launches = {key: simulator.launch(preset=key, stop_time=STOP_TIME,
                                      output_interval=OUTPUT_INTERVAL, outputs=["position.y"])
                for key in SIMULATION_PRESETS}
    return table2_from(field, launches)


def _column(key: str, title: str, metrics: Sequence[StepMetrics], method: str,
            alternative: str, alternative_method: str) -> Column:
    main, other = (m.final_value - m.initial_value for m in metrics)
    sentence = (f"{method} ({main * 1e3:.3f} mm above y0); in brackets ({alternative}): "
                f"{alternative_method} ({other * 1e3:.3f} mm)")
    return Column(key, title, sentence, alternative, main, other)


def _cell(spec: RowSpec, column: str, main: StepMetrics, alternative: StepMetrics) -> Cell:
    value = getattr(main, spec.metric) * spec.scale
    paper = PAPER_TABLE2[column][spec.paper_row]
    return Cell(value=value, paper=paper, relative_error=(value - paper) / paper,
                alternative=getattr(alternative, spec.metric) * spec.scale,
                note=EXPLANATIONS.get((column, spec.key), ""))


# -- rendering --------------------------------------------------------------------------------

def grid(table: Table2) -> tuple[list[str], list[list[str]], list[str]]:
    """Table 2 as strings: header, rows, and the numbered notes the cells refer to.

    Each column contributes four cells: this project's value (with ``[n]`` when note n
    explains it), the paper's value, the relative error, and the alternative value.
    """
    header = ["Quantity"]
    for col in table.columns:
        header += [col.title, "paper", "error", f"({col.alternative})"]
    notes: list[str] = []
    rows = []
    for row in table.rows:
        line = [f"{row.label} ({row.unit})"]
        for col in table.columns:
            cell = row.cells[col.key]
            mark = ""
            if cell.note:
                if cell.note not in notes:
                    notes.append(cell.note)
                mark = f" [{notes.index(cell.note) + 1}]"
            line += [_number(cell.value) + mark, _number(cell.paper),
                     _percent(cell.relative_error), f"({_number(cell.alternative)})"]
        rows.append(line)
    return header, rows, notes


def method_lines(table: Table2) -> list[str]:
    """One line per column saying how it was computed."""
    return [f"{c.title}: {c.method}." for c in table.columns]


def format_text(table: Table2) -> str:
    """Table 2 as aligned plain text with the column methods and the notes."""
    header, rows, notes = grid(table)
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    lines = ["Table 2 of the paper, reproduced: each value beside the paper's, the relative "
             "error, and (in brackets) another reading", ""]
    for r in [header] + rows:
        lines.append("  ".join(r[0].ljust(widths[0]) if i == 0 else r[i].rjust(widths[i])
                               for i in range(len(r))).rstrip())
    lines += [""] + method_lines(table)
    lines += [f"[{i}] {n}" for i, n in enumerate(notes, start=1)]
    return "\n".join(lines) + "\n"


def format_markdown(table: Table2) -> str:
    """Table 2 as a Markdown table followed by the column methods and the notes."""
    header, rows, notes = grid(table)
    parts = [markdown_table(header, rows), ""]
    parts += [f"- {line}" for line in method_lines(table)]
    parts += [""] + [f"{i}. {n}" for i, n in enumerate(notes, start=1)]
    return "\n".join(parts) + "\n"


def _number(value: float) -> str:
    return "n/a" if math.isnan(value) else f"{value:.2f}"


def _percent(fraction: float) -> str:
    if math.isnan(fraction):
        return "n/a"
    return f"{round(fraction * 100, 1) + 0.0:+.1f}%"  # + 0.0 turns -0.0 into 0.0
