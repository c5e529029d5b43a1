"""Read the FMU's one table of variables, ``fmu_src/variables.h``."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

FIELDS = ("vr", "type", "name", "causality", "variability", "initial", "unit", "start", "min",
          "max", "member", "description")

_TOKEN = re.compile(r'"[^"]*"|[^,]+')


@dataclass(frozen=True)
class Variable:
    """One row of the table (strings as written, numbers parsed)."""

    vr: int
    type: str
    name: str
    causality: str
    variability: str
    initial: str
    unit: str
    start: str
    min: str
    max: str
    member: str
    description: str

    @property
    def derivative_of(self) -> str | None:
        """Name of the state this variable is the derivative of, or None."""
        match = re.fullmatch(r"der\((.+)\)", self.name)
        return match.group(1) if match else None

    @property
    def has_range(self) -> bool:
        """Whether min/max are a valid range (parameters and inputs)."""
        return self.causality in ("PARAMETER", "INPUT") and self.type != "BOOLEAN"


def _parse_row(text: str, line_number: int) -> Variable:
    tokens = [t.strip() for t in _TOKEN.findall(text)]
    if len(tokens) != len(FIELDS):
        raise ValueError(f"variables.h line {line_number}: expected {len(FIELDS)} fields, "
                         f"found {len(tokens)}")
    values = dict(zip(FIELDS, tokens))
    for key in ("name", "unit", "description"):
        values[key] = values[key].strip('"')
    values["vr"] = int(values["vr"])
    return Variable(**values)


def read_variables(path: Path) -> list[Variable]:
    """Parse every ``VAR(...)`` row of the table, in file order, checking value references."""
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("VAR(") and stripped.endswith(")"):
            rows.append(_parse_row(stripped[4:-1], number))
    seen: dict[int, str] = {}
    for row in rows:
        if row.vr in seen:
            raise ValueError(f"value reference {row.vr} used by both {seen[row.vr]} and {row.name}")
        seen[row.vr] = row.name
    return rows
