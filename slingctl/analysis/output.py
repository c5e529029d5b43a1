"""The results folder of an analysis: figures as PNG and SVG, tables as CSV and Markdown, JSON.

Every file is written atomically (`slingctl.fileio`), so a reader never sees half a file, and
every CSV table gets the sidecar ``<table>.csv.json`` (`slingctl.provenance`) that records what
made it and the unit of each column; every JSON document carries the same record inside.
"""

from __future__ import annotations

from pathlib import Path

import csv
import json

from .. import provenance
from ..errors import SlingctlError
from ..fileio import atomic_path, write_text
from ..outputs import check_results_folder
from ..ownership import mark_markdown
from ..serialization import write_json
from ..tables import markdown_table

__all__ = ["FIGURE_FORMATS", "check_results_folder", "markdown_table", "results_folder", "save_figure", "write_csv",
           "write_json", "write_markdown", "write_summary", "record_outputs"]

FIGURE_FORMATS = ("png", "svg")


def results_folder(name: str, out: str | Path | None = None) -> Path:
    """The folder an analysis writes into, created if missing.

    Parameters
    ----------
    name : str
        The analysis name; the default folder is ``results/<name>`` under the working directory.
    out : path, optional
        A folder to use instead.

    Returns
    -------
    pathlib.Path
    """
    folder = Path(out) if out is not None else Path("results") / name
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SlingctlError(f"cannot create the results folder {folder}: {exc.strerror}") from None
    return folder


def save_figure(fig, folder: Path, stem: str) -> list[Path]:
    """Write a matplotlib figure as ``<stem>.png`` and ``<stem>.svg``; returns both paths."""
    from ..figures import write_figure  # matplotlib: not for `slingctl analysis --help`
    return [write_figure(fig, folder / f"{stem}.{fmt}", dpi=120) for fmt in FIGURE_FORMATS]


def write_summary(path: Path, summary: dict) -> Path:
    """Write an analysis' summary as JSON, without its ``folder`` and with its ``files`` by
    name: the document lies in that folder, which may be moved (or is written elsewhere first
    and then moved into place, see :mod:`slingctl.outputs`)."""
    document = {k: v for k, v in summary.items() if k != "folder"}
    if "files" in document:
        document["files"] = [Path(f).name for f in document["files"]]
    return write_json(path, document)


def write_markdown(path: Path, text: str) -> Path:
    """Write a Markdown document, marked as slingctl's (:mod:`slingctl.ownership`)."""
    return write_text(path, mark_markdown(text))


def write_csv(frame, path: Path) -> Path:
    """Write a pandas DataFrame as CSV without its index (NaN as an empty cell)."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False)
    return Path(path)


def record_outputs(files, made_by: str, fmu, options: dict,
                   units: dict[str, str] | None = None) -> list[Path]:
    """Make every table and number file in `files` say what made it; returns new files.

    A CSV table gets its sidecar ``<table>.csv.json`` (with the unit of each column); a JSON
    document gets the same record inside, under ``"made_with"``, and ``"units"``: the unit of
    each of its keys (`slingctl.provenance.with_units`). A document that is a list is kept
    under ``"items"``.

    Parameters
    ----------
    files : iterable of path
        What the analysis wrote.
    made_by : str
        The command, e.g. ``"slingctl analysis fig67"``.
    fmu : path
        The FMU the analysis ran.
    options : dict
        Its options as parsed (``--quick``, seeds, sample sizes, ...).
    units : dict, optional
        The analysis's units for the columns and keys it names (its module's ``UNITS``).
    """
    sidecars = []
    for path in map(Path, files):
        if path.suffix == ".csv":
            with open(path, newline="", encoding="utf-8") as handle:
                header = next(csv.reader(handle), [])
            data = provenance.record(made_by, fmu, "cs", header, own_units=units,
                                     options=options)
            sidecars.append(provenance.write(path, data))
        elif path.suffix == ".json":
            document = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(document, dict):
                document = {"items": document}
            record = provenance.record(made_by, fmu, "cs", [], options=options)
            record.pop("units")
            write_json(path, provenance.with_units({**document, "made_with": record}, fmu,
                                                   units))
    return sidecars
