"""Plain-JSON views of the package's numbers (NaN becomes null, arrays become lists)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .fileio import write_text


def jsonable(value):
    """Plain-JSON version of numbers, arrays and dataclass dicts (NaN becomes null)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return jsonable(value.tolist())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value


def write_json(path: Path, data) -> Path:
    """Write `data` as indented JSON atomically."""
    return write_text(path, json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")
