"""Unpack a zip archive from someone else (an SSP, an FMU) within bounds.

A small archive can unpack to gigabytes (a "zip bomb": a 306 kB SSP holding 300 MB of zeros).
Before anything is unpacked, the sizes the archive declares are added up and refused beyond
:data:`MAX_UNPACKED_BYTES` (or :data:`MAX_MEMBERS` entries); while unpacking, the bytes really
written are counted against the same bound, so an archive that lies about its sizes is stopped
as well. An entry's path must stay inside the target folder. Every refusal is one line naming
the archive and what to do.
"""

from __future__ import annotations

import os
import shutil
import zipfile
from pathlib import Path, PurePosixPath

from .errors import SlingctlError

#: Most bytes an archive may unpack to: far beyond slingctl's own FMUs (under 1 MB each) and
#: an SSP of both.
MAX_UNPACKED_BYTES = 100 * 1024**2
#: Most entries an archive may hold.
MAX_MEMBERS = 10_000
_BLOCK = 1 << 20


def _too_large(path: Path, what: str, size: float) -> SlingctlError:
    return SlingctlError(f"{path} is not a usable {what}: it unpacks to more than "
                         f"{MAX_UNPACKED_BYTES / 1024**2:.0f} MiB ({size / 1024**2:,.0f} MiB "
                         "or more), far beyond any FMU slingctl runs; use the file slingctl "
                         "wrote, or one from a source you trust")


def checked_members(archive: zipfile.ZipFile, path: Path, what: str) -> list[zipfile.ZipInfo]:
    """The entries of `archive`, refused if they declare too much or leave the folder.

    Raises
    ------
    SlingctlError
        More than :data:`MAX_MEMBERS` entries, declared sizes beyond
        :data:`MAX_UNPACKED_BYTES`, or an entry whose path is absolute or goes up (``..``).
    """
    members = archive.infolist()
    if len(members) > MAX_MEMBERS:
        raise SlingctlError(f"{path} is not a usable {what}: it holds {len(members):,} entries, "
                            f"more than {MAX_MEMBERS:,}")
    declared = sum(m.file_size for m in members)
    if declared > MAX_UNPACKED_BYTES:
        raise _too_large(path, what, declared)
    for member in members:
        name = PurePosixPath(member.filename.replace("\\", "/"))
        if name.is_absolute() or ".." in name.parts or ":" in member.filename:
            raise SlingctlError(f"{path} is not a usable {what}: its entry {member.filename!r} "
                                "points outside the archive's folder")
    return members


def check_archive(path: str | os.PathLike, what: str = "FMU") -> None:
    """Refuse an archive whose declared contents exceed the bounds (see
    :func:`checked_members`), before anything reads it."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            checked_members(archive, path, what)
    except zipfile.BadZipFile:
        raise SlingctlError(f"{path} is not a usable {what}: it is not a zip archive") from None


def extract(path: str | os.PathLike, folder: str | os.PathLike, what: str = "FMU") -> Path:
    """Unpack the archive `path` into `folder` within the bounds; returns `folder`.

    Raises
    ------
    SlingctlError
        If `path` is not a zip archive, or declares or unpacks to more than the bounds, or
        holds an entry outside `folder` (a `folder` this call made is removed again).
    """
    path, folder = Path(path), Path(folder)
    made = not folder.exists()
    try:
        with zipfile.ZipFile(path) as archive:
            members = checked_members(archive, path, what)
            written = 0
            for member in members:
                target = folder.joinpath(*PurePosixPath(member.filename).parts)
                if member.is_dir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)
                with archive.open(member) as source, open(target, "wb") as sink:
                    for block in iter(lambda: source.read(_BLOCK), b""):
                        written += len(block)
                        if written > MAX_UNPACKED_BYTES:
                            raise _too_large(path, what, written)
                        sink.write(block)
    except BaseException as exc:
        if made:
            shutil.rmtree(folder, ignore_errors=True)
        if isinstance(exc, zipfile.BadZipFile):
            raise SlingctlError(f"{path} is not a usable {what}: {exc}") from None
        raise
    return folder
