"""Checks of the Python API's arguments: a ValueError that names the argument and what it got.

A number is a real number (Python or numpy, not ``bool``: ``True`` is no band width) and, unless
said otherwise, finite; an array is one of real numbers. Strings are refused as numbers, not
converted (``"1e-3"`` is a ValueError, not a TypeError from deep inside numpy).
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def real(name: str, value, *, finite: bool = True, low: float | None = None,
         high: float | None = None, low_open: bool = False, high_open: bool = False) -> float:
    """`value` as a float, refused unless it is a real number in the given range.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value
        What the caller gave.
    finite : bool
        Refuse NaN and infinities (NaN is always refused when a range is given).
    low, high : float, optional
        Bounds of the range.
    low_open, high_open : bool
        Whether the bounds themselves are excluded.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Naming `name`, the value, and what is wanted.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a real number, got {_shown(value)}")
    try:
        number = float(value)
    except OverflowError:  # an int beyond the float range
        raise ValueError(f"{name} must be finite, got {_shown(value)}") from None
    if finite and not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {_shown(value)}")
    below = low is not None and not (number > low if low_open else number >= low)
    above = high is not None and not (number < high if high_open else number <= high)
    if below or above or (math.isnan(number) and (low is not None or high is not None)):
        interval = (("(" if low_open else "[") + ("-inf" if low is None else f"{low:g}") + ", "
                    + ("inf" if high is None else f"{high:g}") + (")" if high_open else "]"))
        raise ValueError(f"{name} must lie in {interval}, got {_shown(value)}")
    return number


def optional_real(name: str, value, **bounds) -> float | None:
    """:func:`real`, or None for None."""
    return None if value is None else real(name, value, **bounds)


def real_array(name: str, value, *, finite: bool = True) -> np.ndarray:
    """`value` as a float array, refused unless every element is a real number (and finite).

    Raises
    ------
    ValueError
        For strings, booleans, objects or complex numbers, or non-finite elements.
    """
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be an array of real numbers, got {_shown(value)}")
    try:
        array = np.asarray(value)
    except ValueError:  # ragged nested sequences
        raise ValueError(f"{name} must be an array of real numbers, got {_shown(value)}") \
            from None
    if array.dtype.kind not in "iuf":
        if array.dtype.kind == "O" and array.size and all(
                isinstance(v, Real) and not isinstance(v, (bool, np.bool_)) for v in array.flat):
            pass  # e.g. Python ints beyond int64: converted below
        else:
            raise ValueError(f"{name} must be an array of real numbers (not {array.dtype.name}"
                             f"), got {_shown(value)}")
    try:
        array = array.astype(float)
    except OverflowError:
        raise ValueError(f"{name} must be finite: it holds a number beyond the float range") \
            from None
    if finite and not np.all(np.isfinite(array)):
        k = int(np.flatnonzero(~np.isfinite(array.ravel()))[0])
        raise ValueError(f"{name} must be finite (no NaN or inf): element {k} is "
                         f"{array.ravel()[k]!r}")
    return array


def flag(name: str, value) -> bool:
    """`value` as a bool, refused unless it is one (``"no"`` is not False)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {_shown(value)}")
    return bool(value)
