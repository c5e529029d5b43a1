"""Paper Fig. 6/7: sweeps of Kr, Kt, Cw (0.01x-100x), both formulations, the paper's claims checked.

Usage: python analysis/fig67.py [--out DIR] [--quick] [--help]
"""

import sys

from _common import main

if __name__ == "__main__":
    sys.exit(main("fig67"))
