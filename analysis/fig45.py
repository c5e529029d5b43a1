"""Paper Fig. 4/5: Simulations 1 and 2 against the field launch (y, x, x-y path, forces).

Usage: python analysis/fig45.py [--out DIR] [--quick] [--help]
"""

import sys

from _common import main

if __name__ == "__main__":
    sys.exit(main("fig45"))
