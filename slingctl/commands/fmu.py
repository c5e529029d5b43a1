"""`slingctl fmu`: where the slingshot-web FMUs are, and copies of them for other tools."""

from __future__ import annotations

import argparse
import shutil
import zipfile
from pathlib import Path

from ..errors import SlingctlError
from ..fileio import new_folder, output_path
from ..locate import FMU_FILES, fmu_path
from ..outputs import Outputs, add_overwrite_option
from . import COMMANDS


def platforms(fmu: Path) -> list[str]:
    """The ``binaries/`` folders of an FMU (its platforms), sorted."""
    with zipfile.ZipFile(fmu) as archive:
        return sorted({n.split("/")[1] for n in archive.namelist()
                       if n.startswith("binaries/") and n.count("/") == 2 and not n.endswith("/")})


def run_path(args: argparse.Namespace) -> int:
    for version in FMU_FILES:
        print(fmu_path(version))
    return 0


def run_export(args: argparse.Namespace) -> int:
    sources = {version: fmu_path(version) for version in FMU_FILES}  # both found, or nothing done
    folder = Path(args.folder)
    if folder.exists() and not folder.is_dir():
        raise SlingctlError(f"cannot export into {folder}: it is not a folder")
    written = []
    with new_folder(folder), Outputs("slingctl fmu export", args.overwrite) as out:
        targets = {version: out.claim(folder / source.name, "FMU")
                   for version, source in sources.items()}
        for version, source in sources.items():
            with out.staged(targets[version]) as tmp:
                shutil.copyfile(source, tmp)
            written.append(f"{targets[version]} (FMI {version}.0: "
                           f"{', '.join(platforms(source))})")
    print("exported " + " and ".join(written))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("fmu", help=COMMANDS["fmu"],
                            description="The slingshot-web FMUs (FMI 2.0 and 3.0, Co-Simulation "
                            "and Model Exchange) that slingctl runs: from the installed package, "
                            "or build/ of a checkout.",
                            epilog="examples:\n  slingctl fmu path\n  slingctl fmu export fmus/",
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    path = actions.add_parser("path", help="print the paths of the FMI 2 and FMI 3 FMUs")
    path.set_defaults(run=run_path)
    export = actions.add_parser("export", help="copy both FMUs into a folder and list their "
                                "platforms")
    export.add_argument("folder", metavar="DIR", type=output_path,
                        help="folder to copy the FMUs into (created)")
    add_overwrite_option(export)
    export.set_defaults(run=run_export)
