"""Seeds: every random draw of slingctl comes from a seed the user gave or the output records.

A seed is a whole number from 0 to 2**32 - 1; 0 is a seed like any other. SALib reads a seed of
0 as "no seed" (``if seed:``) and then draws its bootstrap from numpy's global generator, so
its intervals change from run to run: :func:`salib_seed` hands it the same stream in a form it
cannot mistake for none.
"""

from __future__ import annotations

import argparse
import numbers

from .errors import SlingctlError

#: Seeds are below this (numpy takes larger ones, but a seed the sidecars record stays small).
SEED_LIMIT = 2**32


def check_seed(seed, what: str = "seed") -> int:
    """`seed` if it is a whole number from 0 to 2**32 - 1.

    Raises
    ------
    SlingctlError
        For anything else (a negative number, a float, True), naming `what`.
    """
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not (
            0 <= seed < SEED_LIMIT):
        raise SlingctlError(f"the {what} must be a whole number from 0 to {SEED_LIMIT - 1}, "
                            f"not {seed!r}")
    return int(seed)


def seed_type(text: str) -> int:
    """An argparse ``type=`` for ``--seed``: a whole number from 0 to 2**32 - 1."""
    try:
        return check_seed(int(text.strip()) if text.strip().isascii() else None)
    except (ValueError, SlingctlError):
        raise argparse.ArgumentTypeError(f"'{text}' is not a seed: give a whole number from 0 "
                                         f"to {SEED_LIMIT - 1}") from None


def salib_seed(seed: int):
    """The seed to give SALib for `seed`: a ``numpy.random.SeedSequence``, the same random
    stream as ``default_rng(seed)``, never taken for "no seed" (as SALib takes 0)."""
    import numpy as np  # not at start-up: the commands' parsers import this module
    return np.random.SeedSequence(check_seed(seed))
