"""`slingctl dashboard`: serve the step-response dashboard on this machine."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import SlingctlError
from ..fielddata import default_field_data_path, load_field_data
from ..simulator import Simulator


def run(args: argparse.Namespace) -> int:
    # imported here: the other commands do not need Dash installed
    from ..dashboard.app import Dashboard, create_app, serve

    field = _field(args.field) if args.field else None
    app = create_app(Dashboard(Simulator(fmu=args.fmu), field=field))

    def announce(url: str) -> None:
        print(f"slingctl dashboard: serving {url} (Ctrl-C stops)", flush=True)

    serve(app, port=args.port, announce=announce)  # a taken port: werkzeug says so, exits 1
    return 0


def _field(path: Path):
    try:
        return load_field_data(path)
    except (FileNotFoundError, ValueError) as exc:
        raise SlingctlError(str(exc)) from None


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "dashboard", help="serve the interactive step-response dashboard locally",
        description="Start the dashboard on 127.0.0.1 and print its address. Every change in "
        "the page re-runs the launch through the FMU.",
        epilog="example: slingctl dashboard --port 8050 --field",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--port", type=int, default=0,
                        help="TCP port (default 0: pick a free one)")
    parser.add_argument("--field", type=Path, nargs="?", const=default_field_data_path(),
                        help="overlay a measured launch (.csv or .mat); without a path, the "
                             "shared recording")
    parser.add_argument("--fmu", type=Path, help="FMU to run (default: build/SlingshotWeb.fmu)")
    parser.set_defaults(run=run)
