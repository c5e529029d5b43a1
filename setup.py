"""The package's metadata is in pyproject.toml; this only adds buildtools/wheel.py's commands,
which build the FMUs and native loops of all five platforms into the wheel."""

import sys
from pathlib import Path

from setuptools import setup

sys.path.insert(0, str(Path(__file__).resolve().parent))
from buildtools.wheel import COMMANDS  # noqa: E402

setup(cmdclass=COMMANDS)
