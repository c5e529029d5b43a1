"""The README's commands that write a figure into docs/ run as written in a checkout.

slingctl replaces an existing file only if slingctl wrote it (slingctl.ownership), so a figure
committed without slingctl's mark (made before figures carried one, or edited elsewhere) makes
its README command refuse: "docs/bode.png exists and was not written by slingctl". Every such
figure must exist and carry the mark.
"""

import re
from pathlib import Path

import pytest

from slingctl.ownership import written_by

ROOT = Path(__file__).resolve().parents[1]
#: A figure path given to a command's option, inside a README code block.
FIGURE = re.compile(r"--[a-z-]+ (docs/[\w./-]+\.(?:png|svg|pdf))")


def _code_blocks(text: str) -> str:
    """The lines inside the fenced code blocks of `text`."""
    inside, lines = False, []
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            inside = not inside
        elif inside:
            lines.append(line)
    return "\n".join(lines)


def _readme_figures() -> list[str]:
    return sorted(set(FIGURE.findall(_code_blocks((ROOT / "README.md").read_text()))))


def test_the_readme_writes_figures_into_docs():
    assert len(_readme_figures()) >= 10, _readme_figures()


@pytest.mark.parametrize("figure", _readme_figures())
def test_a_figure_a_readme_command_writes_is_slingctls(figure):
    path = ROOT / figure
    assert path.exists(), f"the README's command writes {figure}, which is not in the checkout"
    assert written_by(path), (f"{figure} has no slingctl mark: its README command would refuse "
                              "to replace it (regenerate it once with --overwrite)")
