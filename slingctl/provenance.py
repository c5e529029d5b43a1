"""What a results file was made with: a JSON sidecar beside it, compared when a run is resumed.

Every CSV file slingctl writes (``slingctl launch``, ``slingctl sweep``, the analyses) gets a
sidecar ``<file>.json`` (``kr.csv`` -> ``kr.csv.json``) holding everything needed to make it
again: the slingctl version, the FMU's identity (GUID or FMI 3 instantiation token, and SHA-256
hashes of the FMU file and of the binary that ran), the FMI version and interface, the preset,
every ``--set``, the design with its seed, the stop time, the output interval, the metric
convention, and the unit of every column (``units``: column -> SI unit, "1" for a ratio, ""
for text). Units live only there, so column names stay the FMU's and the metrics' own names.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path
from typing import Iterable, Mapping

from . import __version__
from .errors import SlingctlError
from .fileio import write_text
from .modeldesc import model_description, variables
from .serialization import jsonable
from .units import COLUMN_UNITS, DERIVED_NAMES, PER_ROW

#: Names the format of a sidecar (bumped when its meaning changes).
FORMAT = "slingctl-results/1"
#: Items of a sidecar that describe the file rather than how it was made (never compared).
NOT_COMPARED = ("units", "made_by", "fmu_path", "fmu_sha256")
#: How each compared item is named in a message.
LABELS = {"slingctl_version": "slingctl version", "fmu_guid": "FMU (GUID/instantiation token)",
          "fmu_binary_sha256": "FMU binary (SHA-256)", "fmi_version": "FMI version",
          "interface": "interface", "preset": "preset", "set": "--set",
          "base_values": "parameter values under the design", "design": "design",
          "parameter_sets": "parameter sets", "stop_time_s": "stop time",
          "output_interval_s": "output interval", "rise_samples": "rise-time refinement",
          "metric_convention": "metric convention", "final_value": "final value",
          "format": "file format"}


def sidecar_path(path: str | Path) -> Path:
    """The sidecar of a results file: ``kr.csv`` -> ``kr.csv.json``."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def _sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _binary_sha256(fmu: Path, model_identifier: str) -> str:
    """SHA-256 of the FMU's shared library for this platform (of every binary if not found)."""
    from fmpy import platform, platform_tuple, sharedLibraryExtension
    wanted = {f"binaries/{folder}/{model_identifier}{sharedLibraryExtension}"
              for folder in (platform, platform_tuple)}
    digest = hashlib.sha256()
    with zipfile.ZipFile(fmu) as archive:
        names = sorted(n for n in archive.namelist() if n in wanted) or sorted(
            n for n in archive.namelist() if n.startswith("binaries/"))
        for name in names:
            digest.update(archive.read(name))
    return digest.hexdigest()


def fmu_identity(fmu: str | Path, interface: str) -> dict:
    """The FMU items of a sidecar: path, GUID, FMI version, interface and hashes."""
    fmu = Path(fmu).resolve()
    md = model_description(fmu)
    unit = md.coSimulation if interface == "cs" else md.modelExchange
    try:
        binary = _binary_sha256(fmu, unit.modelIdentifier)
    except (OSError, zipfile.BadZipFile) as exc:
        raise SlingctlError(f"cannot read the FMU {fmu}: {exc}") from None
    return {"fmu_path": str(fmu), "fmu_guid": md.guid, "fmi_version": md.fmiVersion,
            "interface": interface, "fmu_sha256": _sha256_file(fmu),
            "fmu_binary_sha256": binary}


def per_row(column: str) -> str:
    """The unit of a column whose unit changes from row to row: the one in `column` of the
    same row (a long table, e.g. fit_parameters.csv: ``"value": "per row: unit"``)."""
    return f"{PER_ROW}{column}"


def unit_of(name: str, declared: Mapping, own: Mapping[str, str] | None = None) -> str | None:
    """The unit of a column or key called `name`, or None if nothing names it.

    In this order: `own` (the writer's table for its own names), :data:`COLUMN_UNITS`
    (slingctl's metric and launch names), the rules of :data:`DERIVED_NAMES` (``delta_X``,
    ``X_sigma``, ``X_conf`` are in the unit of ``X``; ``X_capped`` is a switch), the FMU's
    declared unit (a switch has none, a plain number's is "1").
    """
    for table in (own or {}, COLUMN_UNITS):
        if name in table:
            return table[name]
    for affix, unit in DERIVED_NAMES.items():
        stem = (name.removeprefix(affix) if affix.endswith("_")
                else name.removesuffix(affix))
        if stem != name and stem:
            return unit if unit is not None else unit_of(stem, declared, own)
    if name in declared:
        info = declared[name]
        return "" if info.type == "Boolean" else info.unit or "1"
    return None


def column_units(columns: Iterable[str], fmu: str | Path,
                 own: Mapping[str, str] | None = None) -> dict[str, str]:
    """The unit of each column (or JSON key) that has one: see :func:`unit_of`.

    Parameters
    ----------
    columns : iterable of str
        The names.
    fmu : path
        The FMU whose declared units name its variables.
    own : mapping, optional
        The writer's units for the names it makes (e.g. an analysis's ``UNITS``).
    """
    declared = variables(Path(fmu))
    units = {}
    for name in columns:
        unit = unit_of(name, declared, own)
        if unit is not None:
            units[name] = unit
    return units


def json_keys(document) -> list[str]:
    """Every key of a JSON document, at any depth, in order of first appearance."""
    keys: dict[str, None] = {}
    stack = [document]
    while stack:
        item = stack.pop(0)
        if isinstance(item, dict):
            keys.update(dict.fromkeys(map(str, item)))
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return list(keys)


def with_units(document: Mapping, fmu: str | Path, own: Mapping[str, str] | None = None) -> dict:
    """`document` with ``"units"``: the unit of each of its keys (:func:`column_units`).

    A number is in the unit of the outermost key above it that has one (``"capped":
    {"rise_time": 0.2}`` is a fraction), else in the ``"unit"`` of the nearest object holding
    it (a Table 2 row's ``"unit": "ms"``).
    """
    body = {k: v for k, v in document.items() if k != "units"}
    return {**body, "units": column_units(json_keys(body), fmu, own)}


def record(made_by: str, fmu: str | Path, interface: str, columns: Iterable[str],
           own_units: Mapping[str, str] | None = None, **items) -> dict:
    """A sidecar: the version, the FMU's identity, the given `items` and the column units.

    Parameters
    ----------
    made_by : str
        The command, e.g. ``"slingctl sweep"``.
    fmu, interface
        The FMU that ran, and how.
    columns : iterable of str
        The file's columns (their units are recorded).
    own_units : mapping, optional
        The writer's units for the columns it names (see :func:`unit_of`).
    **items
        Everything else that made the file (preset, set, design, stop_time_s, ...).
    """
    return jsonable({"format": FORMAT, "made_by": made_by, "slingctl_version": __version__,
                     **fmu_identity(fmu, interface), **items,
                     "units": column_units(columns, fmu, own_units)})


def write(path: str | Path, data: Mapping) -> Path:
    """Write the sidecar of the results file `path` (atomically); returns the sidecar's path."""
    return write_text(sidecar_path(path), json.dumps(jsonable(data), indent=2,
                                                     allow_nan=False) + "\n")


def read(path: str | Path) -> dict:
    """The sidecar of results file `path` (or the sidecar itself when `path` is one).

    Raises
    ------
    SlingctlError
        If neither the file nor its sidecar exists, if there is no sidecar, or it is not one.
    """
    path = Path(path)
    side = path if path.suffix == ".json" and not sidecar_path(path).exists() else \
        sidecar_path(path)
    if not side.exists() and not path.exists():
        raise SlingctlError(f"{path} not found: check the path (a results file, or its "
                            "sidecar FILE.json)")
    if not side.exists():
        raise SlingctlError(f"{path} has no record of how it was made ({side.name} is missing):"
                            " it was not written by this slingctl; make it again")
    try:
        data = json.loads(side.read_text(encoding="utf-8-sig"))  # a BOM an editor added
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SlingctlError(f"{side} is damaged ({exc}): make {path.name} again "
                            "(--overwrite)") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise SlingctlError(f"{side} is not a slingctl results record: make {path.name} again")
    return data


def _shown(value, key: str = "") -> str:
    if key.endswith("_s") and isinstance(value, (int, float)):
        return f"{value:.12g} s"
    if value is None or value == [] or value == {}:
        return "(none)"
    if isinstance(value, list):
        return ", ".join(_shown(v) for v in value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} {_shown(v)}" for k, v in value.items()) + "}"
    if isinstance(value, float):
        return f"{value:.12g}"
    return str(value)


def differences(old: Mapping, new: Mapping) -> list[str]:
    """One phrase per compared item that differs: ``"preset: sim1 in the file, sim2 now"``.

    ``base_values`` and ``parameter_sets`` follow from the preset, ``--set`` and the design; they
    are named only when those agree (e.g. for sweeps started from Python).
    """
    keys = [k for k in dict.fromkeys([*old, *new]) if k not in NOT_COMPARED]
    changed = [k for k in keys if old.get(k) != new.get(k)]
    if any(k in changed for k in ("preset", "set", "fmu_guid", "fmu_binary_sha256")):
        changed = [k for k in changed if k != "base_values"]
    if "design" in changed or "base_values" in changed:
        changed = [k for k in changed if k != "parameter_sets"]
    if "design" in changed and isinstance(old.get("design"), dict) and isinstance(
            new.get("design"), dict):
        parts = [k for k in dict.fromkeys([*old["design"], *new["design"]])
                 if old["design"].get(k) != new["design"].get(k)]
        phrases = [f"design {part}: {_shown(old['design'].get(part))} in the file, "
                   f"{_shown(new['design'].get(part))} now" for part in parts]
        changed.remove("design")
    else:
        phrases = []
    return [f"{LABELS.get(k, k)}: {_shown(old.get(k), k)} in the file, "
            f"{_shown(new.get(k), k)} now" for k in changed] + phrases


def describe(data: Mapping) -> list[str]:
    """The sidecar as lines ``label: value`` for people (``slingctl sweep --describe``)."""
    lines = [f"made by: {data.get('made_by', '?')}"]
    for key, value in data.items():
        if key in ("made_by", "units", "format"):
            continue
        if key == "design" and isinstance(value, dict):
            lines += [f"design {k}: {_shown(v)}" for k, v in value.items()]
        else:
            lines.append(f"{LABELS.get(key, key.replace('_', ' '))}: {_shown(value, key)}")
    units = data.get("units") or {}
    if units:
        lines.append("units: " + ", ".join(f"{c} [{u or 'text'}]" for c, u in units.items()))
    return lines

