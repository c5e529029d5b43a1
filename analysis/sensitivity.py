"""Sobol first-order and total indices of the launch metrics, with a convergence check.

Usage: python analysis/sensitivity.py [--out DIR] [--quick] [--help]
"""

import sys

from _common import main

if __name__ == "__main__":
    sys.exit(main("sensitivity"))
