"""The results folder of an analysis: figures as PNG and SVG, tables as CSV and Markdown, JSON.

Every file is written atomically (`slingctl.fileio`), so a reader never sees half a file.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import SlingctlError
from ..fileio import atomic_path
from ..serialization import write_json
from ..tables import markdown_table

__all__ = ["FIGURE_FORMATS", "markdown_table", "results_folder", "save_figure", "write_csv",
           "write_json"]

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
    paths = []
    for fmt in FIGURE_FORMATS:
        path = folder / f"{stem}.{fmt}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt, dpi=120)
        paths.append(path)
    return paths


def write_csv(frame, path: Path) -> Path:
    """Write a pandas DataFrame as CSV without its index (NaN as an empty cell)."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False)
    return Path(path)
