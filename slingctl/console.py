"""Text for terminals that cannot show every character: ASCII fallbacks instead of a crash.

slingctl writes µ, ±, ζ, σ, ω, ×, ≤ ... A terminal whose encoding lacks one (``ascii`` under
``PYTHONIOENCODING=ascii`` or a C locale, ``cp1252`` on Windows, which has µ and ± but not ζ or
σ) would end the command in a UnicodeEncodeError, after its files were written.
:func:`use_fallbacks` makes the standard streams write a fallback for each character their
encoding lacks (``zeta``, ``sigma``, ``+-``, ``u`` for micro) and keep every character it has.
Files are always written as UTF-8 and keep the real characters.
"""

from __future__ import annotations

import codecs
import sys
import unicodedata

#: The error handler's name, for ``str.encode(..., errors=ERRORS)``.
ERRORS = "slingctl-fallback"

#: Fallbacks of the characters slingctl writes that have no ASCII decomposition.
_FALLBACKS = {
    "\u00b5": "u", "\u03bc": "u",  # micro sign, Greek mu (as a unit prefix)
    "\u00b1": "+-", "\u00d7": "x", "\u00b7": ".", "\u22c5": ".", "\u2212": "-",
    "\u2264": "<=", "\u2265": ">=", "\u2260": "!=", "\u2248": "~", "\u221e": "inf",
    "\u2192": "->", "\u2190": "<-", "\u2194": "<->", "\u21d2": "=>",
    "\u2013": "-", "\u2014": "--", "\u2018": "'", "\u2019": "'", "\u201c": '"', "\u201d": '"',
    "\u2026": "...", "\u00b0": "deg", "\u00b2": "^2", "\u00b3": "^3", "\u221a": "sqrt",
    "\u2713": "ok", "\u2717": "x", "\u2022": "*", "\u00a0": " ", "\u2009": " ", "\u202f": " ",
    "\u2502": "|", "\u2500": "-", "\u2588": "#", "\u258f": "|",
}


def fallback(character: str) -> str:
    """An ASCII stand-in for `character`.

    Parameters
    ----------
    character : str
        One character.

    Returns
    -------
    str
        From the table of slingctl's characters, else the Greek letter's name (``zeta``,
        ``Delta``), else the ASCII part of its decomposition (``é`` -> ``e``), else ``?``.

    Examples
    --------
    >>> fallback("ζ"), fallback("±"), fallback("µ"), fallback("é")
    ('zeta', '+-', 'u', 'e')
    """
    if character in _FALLBACKS:
        return _FALLBACKS[character]
    name = unicodedata.name(character, "")
    for prefix, capital in (("GREEK SMALL LETTER ", False), ("GREEK CAPITAL LETTER ", True)):
        if name.startswith(prefix) and " " not in name[len(prefix):]:
            letter = name[len(prefix):].lower()
            return letter.capitalize() if capital else letter
    plain = unicodedata.normalize("NFKD", character).encode("ascii", "ignore").decode()
    return plain or "?"


def _handler(error: UnicodeError):
    if not isinstance(error, UnicodeEncodeError):
        raise error
    text = error.object[error.start:error.end]
    return "".join(fallback(c) for c in text), error.end


codecs.register_error(ERRORS, _handler)


def ascii_text(text: str, encoding: str = "ascii") -> str:
    """`text` with the characters `encoding` lacks replaced by their fallbacks."""
    return text.encode(encoding, ERRORS).decode(encoding)


def use_fallbacks() -> None:
    """Make ``sys.stdout`` and ``sys.stderr`` write fallbacks for characters their encoding
    lacks (streams that cannot be reconfigured, or are closed, are left alone)."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is None or getattr(stream, "closed", False):
            continue
        if codecs.lookup(stream.encoding or "ascii").name == "utf-8":
            continue  # every character has a UTF-8 form: nothing to fall back from
        try:
            reconfigure(errors=ERRORS)
        except (ValueError, OSError):  # e.g. a stream detached by its owner
            continue
