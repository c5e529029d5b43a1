"""Plain-text table renderers shared by the reports and the CLI."""

from __future__ import annotations

from typing import Sequence


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]],
                   align: str | None = None) -> str:
    """A Markdown pipe table.

    Parameters
    ----------
    header : sequence of str
    rows : sequence of sequences of str
    align : str, optional
        One letter per column, ``"l"`` (left) or ``"r"`` (right); default the first column left
        and the others right.
    """
    align = align or "l" + "r" * (len(header) - 1)

    def line(cells):
        return "| " + " | ".join(str(c).replace("|", "\\|").replace("\n", " ") for c in cells) + " |"
    rule = "|" + "|".join(":---" if a == "l" else "---:" for a in align) + "|"
    return "\n".join([line(header), rule] + [line(r) for r in rows]) + "\n"
