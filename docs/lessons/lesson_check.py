"""Checked answers for the lessons: each check prints whether the student's answer is right.

A lesson imports this module (it sits beside the lesson files) and calls one of the checks after
an answer cell. A check prints one line that starts with ``RIGHT``, ``WRONG`` or ``NO ANSWER YET``
and names the tolerance it uses; a wrong answer never shows the expected value. Each check also
returns a :class:`Verdict`, so a solution cell can ``assert`` it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real


@dataclass(frozen=True)
class Verdict:
    """The outcome of a check.

    Attributes
    ----------
    right : bool or None
        True for a right answer, False for a wrong one, None when no answer was given.
    message : str
        The line printed for the student.
    """

    right: bool | None
    message: str

    def __bool__(self) -> bool:
        return self.right is True

    def _ipython_display_(self) -> None:
        """Show nothing in a notebook: the check has printed its line already."""


def _tolerance(expected: float, rtol: float | None, atol: float | None) -> tuple[float, str]:
    if rtol is None and atol is None:
        raise ValueError("give rtol (a fraction) or atol (in the answer's unit)")
    allowed, words = 0.0, []
    if rtol is not None:
        allowed = max(allowed, rtol * abs(expected))
        words.append(f"{rtol:.3g} relative ({rtol:.1%})")
    if atol is not None:
        allowed = max(allowed, atol)
        words.append(f"{atol:.3g} absolute")
    return allowed, " or ".join(words)


def _report(verdict: Verdict) -> Verdict:
    print(verdict.message)
    return verdict


def check(name: str, answer, expected: float, *, rtol: float | None = None,
          atol: float | None = None, unit: str = "") -> Verdict:
    """Check a numerical answer against the expected value.

    Parameters
    ----------
    name : str
        What the answer is, as the exercise calls it.
    answer : float or None
        The student's value (None: not answered yet).
    expected : float
        The right value, in the same unit as `answer`.
    rtol, atol : float, optional
        Accepted error, relative (a fraction of `expected`) or absolute (in `unit`); with both,
        the larger one.
    unit : str
        Unit of the answer, for the message.

    Returns
    -------
    Verdict
        Printed as one line: RIGHT, WRONG or NO ANSWER YET, with the tolerance used.

    Examples
    --------
    >>> check("overshoot", 25.3, 25.5, atol=0.5, unit="%").right
    RIGHT: overshoot = 25.3 % (expected 25.5 %, accepted within 0.5 absolute)
    True
    >>> check("overshoot", 30.0, 25.5, atol=0.5, unit="%").right
    WRONG: overshoot = 30 % is not within 0.5 absolute of the answer; try again
    False
    """
    allowed, tolerance = _tolerance(float(expected), rtol, atol)
    suffix = f" {unit}" if unit else ""
    if answer is None:
        return _report(Verdict(None, f"NO ANSWER YET: replace None with your {name}{suffix} "
                                     f"(accepted within {tolerance})"))
    if isinstance(answer, bool) or not isinstance(answer, Real) or not math.isfinite(answer):
        return _report(Verdict(False, f"WRONG: {name} must be a finite number, not {answer!r}"))
    if abs(float(answer) - float(expected)) <= allowed:
        return _report(Verdict(True, f"RIGHT: {name} = {answer:.4g}{suffix} (expected "
                                     f"{expected:.4g}{suffix}, accepted within {tolerance})"))
    return _report(Verdict(False, f"WRONG: {name} = {answer:.4g}{suffix} is not within "
                                  f"{tolerance} of the answer; try again"))


def check_choice(name: str, answer, expected: str, choices: tuple[str, ...]) -> Verdict:
    """Check a multiple-choice answer (case and surrounding spaces ignored).

    Parameters
    ----------
    name : str
        The question, briefly.
    answer : str or None
        The student's choice (None: not answered yet).
    expected : str
        The right choice; one of `choices`.
    choices : tuple of str
        Every accepted spelling of an answer.

    Returns
    -------
    Verdict
        Printed as one line: RIGHT, WRONG or NO ANSWER YET.

    Examples
    --------
    >>> check_choice("anti-damped regime", "arrest", "launch", ("launch", "arrest")).right
    WRONG: anti-damped regime = 'arrest'; try again (choices: launch, arrest)
    False
    """
    if expected not in choices:
        raise ValueError(f"expected {expected!r} is not one of the choices {choices}")
    listed = ", ".join(choices)
    if answer is None:
        return _report(Verdict(None, f"NO ANSWER YET: replace None with one of: {listed}"))
    chosen = str(answer).strip().lower()
    if chosen not in (c.lower() for c in choices):
        return _report(Verdict(False, f"WRONG: {answer!r} is not one of the choices ({listed})"))
    if chosen == expected.lower():
        return _report(Verdict(True, f"RIGHT: {name} = {expected!r}"))
    return _report(Verdict(False, f"WRONG: {name} = {answer!r}; try again (choices: {listed})"))
