"""Sphinx directives that generate documentation from the project's own sources.

``.. slingctl-cli::`` renders the help of ``slingctl`` and of every subcommand, exactly as
``--help`` prints it (from ``slingctl.cli.build_parser``), one section per command.

``.. fmu-variables::`` renders the FMU's variables from ``fmu_src/variables.h`` (through
``buildtools.variable_table``, the reader ``build_fmu.py`` uses for both modelDescription.xml
files), so the documented table cannot drift from the FMU.  Options:

``:causality:``
    Comma-separated causalities to include (``parameter, calculated, input, output, local,
    independent``); default all.
"""

from __future__ import annotations

import argparse
import os
from contextlib import contextmanager
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util.docutils import SphinxDirective

from buildtools.variable_table import read_variables

VARIABLES_H = Path(__file__).resolve().parents[2] / "fmu_src" / "variables.h"
COLUMNS = ("name", "unit", "start", "range", "variability", "vr", "description")
WIDTHS = (22, 6, 8, 12, 8, 4, 40)


def _cell(text: str, literal: bool = False) -> nodes.entry:
    entry = nodes.entry()
    paragraph = nodes.paragraph()
    paragraph += nodes.literal(text=text) if literal else nodes.Text(text)
    entry += paragraph
    return entry


def _row(cells) -> nodes.row:
    row = nodes.row()
    for cell in cells:
        row += cell
    return row


def _range(variable) -> str:
    if not variable.has_range:
        return ""
    return f"[{variable.min}, {variable.max}]"


def variable_rows(path: Path = VARIABLES_H, causalities: set[str] | None = None):
    """The table's rows as strings, in the order of ``variables.h``."""
    for v in read_variables(path):
        if causalities and v.causality.lower() not in causalities:
            continue
        start = "" if v.causality in ("OUTPUT", "LOCAL", "CALCULATED", "INDEPENDENT") else v.start
        yield (v.name, v.unit or "–", start, _range(v), v.variability.lower(), str(v.vr),
               v.description)


class FmuVariables(SphinxDirective):
    """The ``fmu-variables`` directive (see the module docstring)."""

    has_content = False
    option_spec = {"causality": directives.unchanged}

    def run(self):
        self.env.note_dependency(str(VARIABLES_H))
        wanted = self.options.get("causality")
        causalities = {c.strip().lower() for c in wanted.split(",")} if wanted else None
        table = nodes.table(classes=["fmu-variables"])
        group = nodes.tgroup(cols=len(COLUMNS))
        table += group
        for width in WIDTHS:
            group += nodes.colspec(colwidth=width)
        head = nodes.thead()
        head += _row(_cell(c) for c in COLUMNS)
        group += head
        body = nodes.tbody()
        rows = list(variable_rows(VARIABLES_H, causalities))
        if not rows:
            raise self.error(f"no variable of causality {wanted!r} in {VARIABLES_H.name}")
        for row in rows:
            body += _row([_cell(row[0], literal=True), *(_cell(text) for text in row[1:])])
        group += body
        return [table]


HELP_WIDTH = "88"  # columns argparse wraps the help to, whatever the terminal


@contextmanager
def _help_width():
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_WIDTH
    try:
        yield
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:  # argparse offers no public accessor for subparsers
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


class SlingctlCli(SphinxDirective):
    """The ``slingctl-cli`` directive (see the module docstring)."""

    has_content = False

    def _section(self, title: str, summary: str, help_text: str) -> nodes.section:
        section = nodes.section(ids=[nodes.make_id(title)], names=[nodes.fully_normalize_name(title)])
        section += nodes.title(text=title)
        if summary:
            section += nodes.paragraph(text=summary)
        section += nodes.literal_block(help_text, help_text, language="none")
        return section

    def run(self):
        from slingctl.cli import build_parser

        with _help_width():
            parser = build_parser()
            top = parser.format_help()
            commands = {name: (sub.description or "", sub.format_help())
                        for name, sub in sorted(_subcommands(parser).items())}
        if not commands:
            raise self.error("slingctl's parser has no subcommands")
        sections = [self._section("slingctl", "", top)]
        sections += [self._section(f"slingctl {name}", summary, text)
                     for name, (summary, text) in commands.items()]
        return sections


def setup(app):
    """Register the directives."""
    app.add_directive("fmu-variables", FmuVariables)
    app.add_directive("slingctl-cli", SlingctlCli)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
