"""Reference versus consistent formulation: each artefact on its own and all together.

Usage: python analysis/formulations.py [--out DIR] [--quick] [--help]
"""

import sys

from _common import main

if __name__ == "__main__":
    sys.exit(main("formulations"))
