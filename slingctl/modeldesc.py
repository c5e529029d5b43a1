"""What the FMU declares about its variables: value reference, type, unit, range, start."""

from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from fmpy import read_model_description

from .archives import check_archive
from .errors import SlingctlError



@dataclass(frozen=True)
class VariableInfo:
    """One model variable as modelDescription.xml declares it."""

    name: str
    vr: int
    type: str  # "Real", "Integer" or "Boolean"
    causality: str
    unit: str
    start: float | None
    min: float | None
    max: float | None
    description: str


def _type_name(variable) -> str:
    return {"Float64": "Real", "Int32": "Integer"}.get(variable.type, variable.type)


def _number(text) -> float | None:
    if text is None:
        return None
    if isinstance(text, str) and text.lower() in ("true", "false"):
        return float(text.lower() == "true")
    return float(text)


def _read_description(path: str):
    """fmpy's ModelDescription of `path`; a file that is not a readable FMU is a SlingctlError,
    and so is one that would unpack beyond the bounds of :mod:`slingctl.archives`."""
    if zipfile.is_zipfile(path):
        check_archive(path, "FMU")
    try:
        return read_model_description(path)
    except Exception as exc:  # noqa: BLE001 - zipfile, lxml, KeyError, OSError: all "not an FMU"
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise SlingctlError(f"{path} is not a readable FMU ({detail}): give the path of an "
                            "FMU file, or rebuild the project's with `python build_fmu.py`"
                            ) from None


@lru_cache(maxsize=8)
def _read(path: str, mtime: float) -> tuple:
    """The model description, its variables by name and those a user may set (parameters and
    inputs) by name; each VariableInfo is frozen."""
    md = _read_description(path)
    infos = {v.name: VariableInfo(
        name=v.name, vr=v.valueReference, type=_type_name(v), causality=v.causality,
        unit=v.unit or (v.declaredType.unit if v.declaredType is not None else "") or "",
        start=_number(v.start), min=_number(v.min), max=_number(v.max),
        description=v.description or "") for v in md.modelVariables}
    return md, infos, {n: v for n, v in infos.items() if v.causality in ("parameter", "input")}


def model_description(fmu: Path):
    """fmpy's ModelDescription of an FMU (cached while the file is unchanged)."""
    return _read(str(fmu), fmu_mtime(fmu))[0]


def variables(fmu: Path) -> dict[str, VariableInfo]:
    """Every variable of the FMU by name."""
    return dict(_read(str(fmu), fmu_mtime(fmu))[1])


def settable_variables(fmu: Path) -> dict[str, VariableInfo]:
    """The parameters and inputs of the FMU by name."""
    return dict(_read(str(fmu), fmu_mtime(fmu))[2])


def fmu_mtime(fmu: Path) -> float:
    """The FMU file's modification time (the key of caches of what is read from it); a missing
    file is a :class:`SlingctlError` that says how to build it."""
    try:
        return os.stat(fmu).st_mtime
    except FileNotFoundError:
        raise SlingctlError(f"FMU not found: {fmu}. Build it with `python build_fmu.py` "
                            "(or pass the path of an existing FMU)") from None
