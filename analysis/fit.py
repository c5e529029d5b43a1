"""Least-squares fit of Kr, Kt, Cw, x0 (any subset) to the field launch, with uncertainties.

Usage: python analysis/fit.py [--out DIR] [--quick] [--help]
"""

import sys

from _common import main

if __name__ == "__main__":
    sys.exit(main("fit"))
