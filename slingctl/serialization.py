"""Plain-JSON views of the package's numbers (NaN becomes null, arrays become lists)."""

from __future__ import annotations

import math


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
