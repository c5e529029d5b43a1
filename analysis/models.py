"""Candidate models fitted to both axes of the field launch, model selection and its checks.

Usage: python analysis/models.py [--out DIR] [--quick] [--candidates KEYS] [--help]
"""

import sys

from _common import main

if __name__ == "__main__":
    sys.exit(main("models"))
