"""Equilibria of the web under constant inputs (trim points): where a linear model holds still.

The operating points of a launch (:mod:`slingctl.linearise`) are snapshots of a moving web,
except the rest point, where every line is at its rest length and the dynamics switch. A
transfer function's DC gain, bandwidth and margins assume a steady state; the web has one under
constant inputs: a force on the spider (``input.force.x``, ``input.force.y``, N) or a change of
the tension line's rest length (``input.tensionRestLengthChange``, m). :func:`trim` finds it
with the FMU's own derivatives (Model Exchange): velocities zero, both accelerations zero.

The search: along the launch axis first (x = 0, where the symmetric web's x-acceleration
vanishes), bracketing ``ay(y)`` by doubling steps from the rest point and Brent's method; then
Newton's method in (x, y) on the FMU's Jacobian from there, which moves x when a sideways force
acts. The result is checked: a state whose accelerations are not zero to
:data:`slingctl.linearise.EQUILIBRIUM_TOLERANCE` is an error, not an answer.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from scipy.optimize import brentq, root

from .errors import SlingctlError
from .iomodel import INPUTS
from .linearise import EQUILIBRIUM_TOLERANCE, STATE_SCALES, _fmu_path, _instance

#: First bracketing step from the rest point, m, and the farthest the search looks, m.
FIRST_STEP = 1e-6
FARTHEST = 1.0


def check_inputs(inputs: Mapping[str, float]) -> dict[str, float]:
    """`inputs` as floats, or a SlingctlError naming the unknown input or the bad value.

    Parameters
    ----------
    inputs : mapping of str to float
        Constant input values by FMU name (N for forces, m for the line).

    Returns
    -------
    dict
    """
    if not inputs:
        raise SlingctlError(f"a trim needs at least one constant input ({', '.join(INPUTS)})")
    checked = {}
    for name, value in inputs.items():
        if name not in INPUTS:
            raise SlingctlError(f"unknown input '{name}' for a trim (the inputs are: "
                                f"{', '.join(INPUTS)})")
        if not math.isfinite(float(value)):
            raise SlingctlError(f"the trim input {name} must be a finite number, not {value!r}")
        checked[name] = float(value)
    return checked


def trim(values: Mapping | None, inputs: Mapping[str, float], *,
         fmu=None) -> tuple[dict, np.ndarray]:
    """The web's equilibrium with `inputs` held constant.

    Parameters
    ----------
    values : mapping, optional
        Parameter values (default the FMU's defaults).
    inputs : mapping of str to float
        Constant inputs by FMU name, e.g. ``{"input.force.y": 2e-4}`` (N, or m for
        ``input.tensionRestLengthChange``).
    fmu : path, optional
        The web FMU.

    Returns
    -------
    values : dict
        `values` with the inputs, ``release.x0`` and ``release.y0`` at the equilibrium and
        ``release.time = 0``: a co-simulation started with them sits at the equilibrium.
    state : numpy.ndarray
        ``(x, 0, y, 0)`` in m and m/s.

    Raises
    ------
    SlingctlError
        For an unknown input, or when no equilibrium lies within FARTHEST of the rest point.
    """
    held = {**dict(values or {}), **check_inputs(inputs), "release.time": 0.0}
    me = _instance(_fmu_path(fmu))
    with me.lock:
        me.prepare(held)

        def derivatives(x: float, y: float) -> np.ndarray:
            me.set_state(np.array([x, 0.0, y, 0.0]))
            return me.derivatives()

        y = _axis_root(lambda y: float(derivatives(0.0, y)[3]), inputs)
        x = 0.0
        if derivatives(0.0, y)[1] != 0.0:   # a sideways force: Newton in (x, y) from the axis
            def residual(position):
                state = np.array([position[0], 0.0, position[1], 0.0])
                me.set_state(state)
                jacobian = me.directional(me.state_vrs)
                return me.derivatives()[[1, 3]], jacobian[np.ix_([1, 3], [0, 2])]
            solved = root(residual, [0.0, y], jac=True, method="hybr", options={"xtol": 1e-14})
            x, y = (float(v) for v in solved.x)
        state = np.array([x, 0.0, y, 0.0])
        me.set_state(state)
        a = me.derivatives()[[1, 3]]
        typical = np.abs(me.directional(me.state_vrs) * STATE_SCALES).max(axis=1)[[1, 3]]
    if not np.all(np.abs(a) <= EQUILIBRIUM_TOLERANCE * typical):
        raise SlingctlError(f"no equilibrium found for {_inputs_text(inputs)}: the search ended "
                            f"at x = {x:.4g} m, y = {y:.4g} m with accelerations "
                            f"({a[0]:.3g}, {a[1]:.3g}) m/s^2")
    held.update({"release.x0": x, "release.y0": y})
    return held, state


def _inputs_text(inputs: Mapping[str, float]) -> str:
    return ", ".join(f"{name} = {value:g}" for name, value in inputs.items())


def _axis_root(ay, inputs: Mapping[str, float]) -> float:
    """The height on the launch axis where ``ay`` vanishes (it falls with y: every line pulls
    back towards the rest point)."""
    at_rest = ay(0.0)
    if at_rest == 0.0:
        return 0.0
    direction = 1.0 if at_rest > 0.0 else -1.0
    near, far = 0.0, direction * FIRST_STEP
    while (ay(far) > 0.0) == (at_rest > 0.0):
        near, far = far, 2.0 * far
        if abs(far) > FARTHEST:
            raise SlingctlError(f"no equilibrium within {FARTHEST:g} m of the rest point for "
                                f"{_inputs_text(inputs)}")
    return float(brentq(ay, min(near, far), max(near, far), xtol=1e-16, rtol=1e-14))


def trim_name(inputs: Mapping[str, float]) -> str:
    """The operating point's name, e.g. ``"trim input.force.y=0.0002"``.

    Parameters
    ----------
    inputs : mapping of str to float

    Returns
    -------
    str
    """
    return "trim " + ",".join(f"{name}={value:g}" for name, value in inputs.items())
