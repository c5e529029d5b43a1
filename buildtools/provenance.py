"""Who made the FMUs, under which license, and when, for modelDescription.xml and the FMU's
``documentation/licenses/`` folder (FMI 2.0.4 section 2.2.2, FMI 3.0 section 2.5).

The generation time is reproducible: ``SOURCE_DATE_EPOCH`` when set (the reproducible-builds
convention), else the commit time of the checkout's HEAD, so the same sources give the same
modelDescription.xml.
"""

from __future__ import annotations

import os
import subprocess
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
AUTHOR = "The slingshot-web developers"
LICENSE = "MIT"
COPYRIGHT = "Copyright (c) 2026 The slingshot-web developers"
LICENSE_TEXT = f"""MIT License

{COPYRIGHT}

Permission is hereby granted, free of charge, to any person obtaining a copy of this software
and associated documentation files (the "Software"), to deal in the Software without
restriction, including without limitation the rights to use, copy, modify, merge, publish,
distribute, sublicense, and/or sell copies of the Software, and to permit persons to whom the
Software is furnished to do so, subject to the following conditions:

The above copyright notice and this permission notice shall be included in all copies or
substantial portions of the Software.

THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED, INCLUDING
BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY, FITNESS FOR A PARTICULAR PURPOSE AND
NONINFRINGEMENT. IN NO EVENT SHALL THE AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM,
DAMAGES OR OTHER LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM,
OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE SOFTWARE.
"""


def _epoch() -> int:
    """Seconds since 1970 of the build: SOURCE_DATE_EPOCH, else HEAD's commit time, else 0
    (a source tree outside git without SOURCE_DATE_EPOCH)."""
    given = os.environ.get("SOURCE_DATE_EPOCH")
    if given:
        try:
            return int(given)
        except ValueError:
            raise ValueError(f"SOURCE_DATE_EPOCH must be an integer, not {given!r}") from None
    try:
        result = subprocess.run(["git", "log", "-1", "--format=%ct"], cwd=ROOT,
                                capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return 0
    text = result.stdout.strip()
    return int(text) if result.returncode == 0 and text.isdigit() else 0


def generation_time() -> str:
    """generationDateAndTime: the build's time in UTC, ISO 8601 (``2026-12-16T07:00:00Z``)."""
    return datetime.fromtimestamp(_epoch(), tz=timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def attributes() -> dict:
    """The fmiModelDescription attributes on authorship, license and generation time."""
    return {"author": AUTHOR, "license": LICENSE, "copyright": COPYRIGHT,
            "generationDateAndTime": generation_time()}


def write_licenses(documentation: Path) -> None:
    """The FMU's documentation/licenses/ folder with the license of everything in the FMU."""
    folder = documentation / "licenses"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "LICENSE.txt").write_text(LICENSE_TEXT)
