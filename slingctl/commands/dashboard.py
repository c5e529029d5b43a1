"""`slingctl dashboard`: serve the step-response dashboard on this machine."""

from __future__ import annotations

import argparse
import socket
from pathlib import Path

from ..errors import SlingctlError
from ..fielddata import default_field_data_path, shared_recording_text
from ..simulator import Simulator
from . import COMMANDS, _common


def port_number(text: str) -> int:
    """An argparse ``type=`` for a TCP port: a whole number 0-65535 (0: pick a free one)."""
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"'{text}' is not a TCP port: give a whole number "
                                         "from 1 to 65535, or 0 to pick a free one")
    return port


def check_port_free(port: int, host: str = "127.0.0.1") -> None:
    """Refuse a port another program listens on (werkzeug would print and exit 1)."""
    if port == 0:
        return
    with socket.socket() as probe:
        try:
            probe.bind((host, port))
        except OSError as exc:
            raise SlingctlError(f"cannot listen on port {port}: {exc.strerror}: choose "
                                "another --port, or --port 0 for a free one") from None


def run(args: argparse.Namespace) -> int:
    check_port_free(args.port)  # the inputs first: Dash takes a second to import
    field = _common.load_field(args.field) if args.field else None
    # imported here: the other commands do not need Dash installed
    from ..dashboard.app import Dashboard, create_app, serve

    app = create_app(Dashboard(Simulator(fmu=args.fmu), field=field))

    def announce(url: str) -> None:
        print(f"slingctl dashboard: serving {url} (Ctrl-C stops)", flush=True)

    serve(app, port=args.port, announce=announce)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "dashboard", help=COMMANDS["dashboard"],
        description="Start the dashboard on 127.0.0.1 and print its address. Every change in "
        "the page re-runs the launch through the FMU. Needs the dashboard extra: "
        "pip install \"slingctl[dashboard]\".",
        epilog="example: slingctl dashboard --port 8050 --field",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--port", type=port_number, default=0,
                        help="TCP port (default 0: pick a free one)")
    parser.add_argument("--field", type=Path, nargs="?", const=default_field_data_path(),
                        metavar="PATH", help="overlay a measured launch (.csv or .mat); "
                        f"without a path, {shared_recording_text()}")
    _common.add_fmu_options(parser, fmi_version=False)
    parser.set_defaults(run=run)
