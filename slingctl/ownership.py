"""Which files slingctl wrote, and the one rule for replacing a file.

The rule, for every command: slingctl replaces an existing file only if slingctl wrote it,
unless the command is given ``--overwrite``. The results of a sweep (a table whose sidecar says
``slingctl sweep``) and of a Sobol study are never replaced without ``--overwrite``, whoever
asks. slingctl knows its files by a mark they carry wherever they are copied:

- a table with a results sidecar ``<file>.json`` (:mod:`slingctl.provenance`), which names
  the command that made it;
- a JSON document: a sidecar itself, or an object with ``slingctl_version`` at its top or under
  ``made_with``;
- a figure: its metadata (PNG "Software", SVG and PDF "Creator") ``slingctl <version>``;
- an SSP: its zip comment ``slingctl <version>``;
- Markdown: its last line ``<!-- written by slingctl <version> -->``;
- an FMU: the generation tool slingshot-web's build names in its model description.

Anything else (another program's file, or a slingctl file the user changed so that it lost its
mark) is not slingctl's.
"""

from __future__ import annotations

import json
import os
import re
import zipfile
from pathlib import Path

from . import __version__
from .errors import SlingctlError

#: The mark's text: a figure's Software/Creator, an SSP's comment.
MARK = f"slingctl {__version__}"
#: The last line of Markdown slingctl writes.
MARKDOWN_MARK = f"<!-- written by {MARK} -->"
#: Commands whose results are replaced only with --overwrite (long runs).
PROTECTED = ("slingctl sweep", "slingctl sobol")
#: The generation tool in the model description of slingshot-web's FMUs.
FMU_TOOL = "slingshot-web"
#: How much of a figure's head or tail holds its metadata.
_HEAD = 1 << 16


def figure_metadata(fmt: str) -> dict:
    """The ``metadata`` for matplotlib's ``savefig`` in format `fmt` (png, svg, pdf): the mark,
    and no date, so the same figure is the same bytes."""
    return {"png": {"Software": MARK}, "svg": {"Creator": MARK, "Date": None},
            "pdf": {"Creator": MARK, "Producer": MARK, "CreationDate": None}}.get(fmt, {})


def mark_markdown(text: str) -> str:
    """`text` with the Markdown mark as its last line."""
    return text.rstrip("\n") + f"\n\n{MARKDOWN_MARK}\n"


def _head(path: Path, size: int = _HEAD) -> bytes:
    with open(path, "rb") as handle:
        return handle.read(size)


def _tail(path: Path, size: int = _HEAD) -> bytes:
    with open(path, "rb") as handle:
        handle.seek(max(0, path.stat().st_size - size))
        return handle.read()


def _png_software(path: Path) -> str:
    """The "Software" text of a PNG (before its image data), or ""."""
    data = _head(path)
    position = 8
    while position + 8 <= len(data):
        length = int.from_bytes(data[position:position + 4], "big")
        kind = data[position + 4:position + 8]
        if kind in (b"IDAT", b"IEND"):
            break
        if kind == b"tEXt":
            keyword, _, value = data[position + 8:position + 8 + length].partition(b"\0")
            if keyword == b"Software":
                return value.decode("latin-1")
        position += 12 + length
    return ""


def _json_maker(path: Path) -> str | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, ValueError):
        return None
    if not isinstance(data, dict):
        return None
    inner = data.get("made_with")
    for record in (data, inner if isinstance(inner, dict) else {}):
        if "slingctl_version" in record:
            return str(record.get("made_by") or "slingctl")
    return None


def _sidecar_maker(path: Path) -> str | None:
    """The command a results sidecar ``<path>.json`` names, or None without one."""
    side = path.with_name(path.name + ".json")
    return _json_maker(side) if side.is_file() else None


def _fmu_maker(path: Path) -> str | None:
    try:
        with zipfile.ZipFile(path) as archive:
            head = archive.open("modelDescription.xml").read(4096).decode("utf-8", "replace")
    except (zipfile.BadZipFile, KeyError, OSError):
        return None
    tool = re.search(r'generationTool="([^"]*)"', head)
    return "slingctl fmu" if tool and tool.group(1).startswith(FMU_TOOL) else None


def written_by(path: str | os.PathLike) -> str | None:
    """Who of slingctl wrote the existing file `path` (e.g. ``"slingctl sweep"``, or
    ``"slingctl"`` when the mark names no command), or None if slingctl did not."""
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        maker = _sidecar_maker(path)
        if maker is not None:
            return maker
        if suffix == ".json":
            return _json_maker(path)
        if suffix == ".png":
            return "slingctl" if _png_software(path).startswith("slingctl ") else None
        if suffix == ".svg":
            found = b"<dc:title>slingctl " in _head(path)
            return "slingctl" if found else None
        if suffix == ".pdf":
            return "slingctl" if b"/Creator (slingctl " in _tail(path) else None
        if suffix == ".ssp":
            with zipfile.ZipFile(path) as archive:
                return "slingctl" if archive.comment.startswith(b"slingctl ") else None
        if suffix == ".md":
            lines = _tail(path, 512).decode("utf-8", "replace").rstrip().splitlines()
            return "slingctl" if lines and lines[-1].startswith("<!-- written by slingctl ") \
                else None
        if suffix == ".fmu":
            return _fmu_maker(path)
    except (OSError, zipfile.BadZipFile):
        return None
    return None


def _records(path: Path) -> Path | None:
    """The results file whose sidecar `path` is, if both exist."""
    if path.suffix.lower() != ".json" or not path.with_suffix("").is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    return path.with_suffix("") if isinstance(data, dict) and "units" in data and \
        "made_by" in data else None


def check_replaceable(path: str | os.PathLike, overwrite: bool, option: str = "--overwrite",
                      what: str = "", sidecar: bool = False) -> None:
    """Refuse to replace the existing file `path` unless slingctl wrote it or `overwrite`.

    Parameters
    ----------
    path : path-like
        A file about to be replaced (nothing is checked if it does not exist).
    overwrite : bool
        The user asked to replace it.
    option : str
        How the user asks, for the message.
    what : str
        What `path` is to the command, for the message (e.g. "the sidecar of launch.csv").
    sidecar : bool
        `path` is to be the sidecar of a new results file (a sidecar of another file is
        replaced only so, with its file).

    Raises
    ------
    SlingctlError
        If `path` exists, `overwrite` is false, and slingctl did not write it, it holds the
        results of a sweep or Sobol study, or it is the sidecar of another file.
    """
    path = Path(path)
    if overwrite or not os.path.lexists(path):
        return
    shown = f"{path} ({what})" if what else str(path)
    maker = written_by(path)
    if maker is None:
        raise SlingctlError(f"{shown} exists and was not written by slingctl: replace it "
                            f"with {option}, or write elsewhere")
    if maker in PROTECTED:
        raise SlingctlError(f"{shown} holds the results of `{maker}`: replace them with "
                            f"{option}, or write elsewhere")
    records = None if sidecar else _records(path)
    if records is not None:
        raise SlingctlError(f"{shown} is the record of how {records.name} was made: replace "
                            f"it with {option}, or write elsewhere")
