"""Input/output linear models of the web: ``(A, B, C, D)`` at each operating point.

:func:`slingctl.linearise.linearise` gives the state matrix A of each regime. This module adds
the input and output matrices, all from the FMU's directional derivatives (Model Exchange):

- inputs (columns of B and D), any of :data:`INPUTS`: ``input.force.x``, ``input.force.y`` (N)
  and ``input.tensionRestLengthChange`` (m, positive pays line out);
- outputs (rows of C and D), any Real output of the FMU by name; default :data:`OUTPUTS`,
  ``position.x`` and ``position.y`` (m). Which outputs have directional derivatives is the FMU's
  business: an output it refuses is reported as such, not guessed.

B, C and D are checked against central differences, as A is: the inputs are stepped through
the FMU's input variables, the outputs read back with ``getReal``. The error measure is
:func:`slingctl.linearise.relative_difference` over the rows of the augmented Jacobian
``[[A, B], [C, D]]``, with the columns weighted by the typical sizes :data:`INPUT_SCALES`.

An operating point may carry constant inputs (a pre-load): put them in the parameter values
(``{"input.force.y": 2e-3}``); the FMU holds them from initialisation on.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from . import parameters as params
from .errors import SlingctlError
from .linearise import (ONE_SIDED, STATE_SCALES, STATES, SWITCHING, OperatingPoint, _fd_steps,
                        _fmu_path, _instance, _ModelExchange, _checked_state, kind_note,
                        linearise, point_kind, regime_label, relative_difference)
from .modeldesc import variables

if TYPE_CHECKING:  # imported on use: python-control takes seconds to import
    import control

#: The FMU's inputs, in the order of B's columns.
INPUTS = ("input.force.x", "input.force.y", "input.tensionRestLengthChange")
#: Default outputs, in the order of C's rows.
OUTPUTS = ("position.x", "position.y")
#: Typical sizes of the inputs (1 mN, 1 mm): column weights of the finite-difference check.
INPUT_SCALES = {"input.force.x": 1e-3, "input.force.y": 1e-3,
                "input.tensionRestLengthChange": 1e-3}
#: Central-difference step of a force input, N (the equations are affine in the forces).
FD_FORCE_STEP = 1e-8
#: Distance of :func:`one_sided_models`' states from their switching point along y, m.
SIDE_OFFSET = 1e-6


@dataclass(frozen=True, eq=False)
class IOModel:
    """The linear input/output model at one operating point.

    Attributes
    ----------
    name, regime : str
        The operating point's name and regime label (as :class:`~slingctl.linearise.OperatingPoint`).
    kind : str
        As :attr:`slingctl.linearise.OperatingPoint.kind` (snapshot, equilibrium, switching
        point), or ``"one-sided"`` for a model of :func:`one_sided_models`.
    note : str
        Where the model holds, when not for small deviations at a steady state: a snapshot's
        or a switching point's note, or the side a one-sided model applies to.
    state : numpy.ndarray
        ``(x, vx, y, vy)`` in m and m/s.
    inputs, outputs : tuple of str
        FMU variable names of B's columns and C's rows.
    A, B, C, D : numpy.ndarray
        The matrices of ``dx/dt = A x + B u``, ``y = C x + D u`` (deviations, SI units).
    fd_max_rel_error : dict
        ``{"A", "B", "C", "D"}``: the largest relative difference of each block from central
        differences (see the module docstring).
    """

    name: str
    regime: str
    kind: str
    note: str
    state: np.ndarray
    inputs: tuple
    outputs: tuple
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    fd_max_rel_error: dict

    @cached_property
    def system(self) -> control.StateSpace:
        """The same model as a python-control StateSpace, with the FMU names as signal names
        (dots as underscores, see :func:`signal_name`); built on first use, as python-control
        takes seconds to import and only the frequency-domain commands need it."""
        import control
        return control.ss(self.A, self.B, self.C, self.D,
                          inputs=[signal_name(n) for n in self.inputs],
                          outputs=[signal_name(n) for n in self.outputs],
                          states=[signal_name(n) for n in STATES], name=signal_name(self.name))

    def pair(self, input_name: str, output_name: str) -> control.StateSpace:
        """The single-input single-output system from `input_name` to `output_name`."""
        import control
        i, o = _index(self.inputs, input_name, "input"), _index(self.outputs, output_name, "output")
        return control.ss(self.A, self.B[:, [i]], self.C[[o], :], self.D[[o]][:, [i]],
                          inputs=[signal_name(input_name)], outputs=[signal_name(output_name)],
                          name=f"{signal_name(self.name)}: {signal_name(input_name)} to "
                               f"{signal_name(output_name)}")

    def to_dict(self) -> dict:
        """Plain JSON-able data (without the StateSpace object)."""
        return {"name": self.name, "regime": self.regime, "kind": self.kind, "note": self.note,
                "state": self.state.tolist(),
                "inputs": list(self.inputs), "outputs": list(self.outputs),
                "states": list(STATES), "A": self.A.tolist(), "B": self.B.tolist(),
                "C": self.C.tolist(), "D": self.D.tolist(),
                "fd_max_rel_error": dict(self.fd_max_rel_error)}


def signal_name(name: str) -> str:
    """An FMU variable name as a python-control signal name (which allows no dots).

    Parameters
    ----------
    name : str
        E.g. ``"position.y"``.

    Returns
    -------
    str
        The name python-control's systems carry for it.
    """
    return name.replace(".", "_")


def _index(names: Sequence[str], name: str, kind: str) -> int:
    if name not in names:
        raise SlingctlError(f"unknown {kind} '{name}' (this model's {kind}s: {', '.join(names)})")
    return list(names).index(name)


def check_names(fmu, inputs: Sequence[str], outputs: Sequence[str]) -> tuple[tuple, tuple]:
    """`inputs` and `outputs` as tuples, or a SlingctlError naming the unknown ones.

    Inputs must be among :data:`INPUTS`; outputs Real outputs of the FMU.

    Parameters
    ----------
    fmu : path
        The FMU whose outputs are known.
    inputs, outputs : sequence of str
        FMU variable names.

    Returns
    -------
    tuple of (tuple, tuple)
        The inputs and the outputs.
    """
    real_outputs = [v.name for v in variables(_fmu_path(fmu)).values()
                    if v.causality == "output" and v.type == "Real"]  # no FMU instance needed
    for kind, names, known in (("input", inputs, INPUTS), ("output", outputs, real_outputs)):
        if not names:
            raise SlingctlError(f"give at least one {kind}")
        unknown = [n for n in names if n not in known]
        if unknown:
            raise SlingctlError(f"unknown {kind}{'s' if len(unknown) > 1 else ''} "
                                f"{', '.join(unknown)} (the {kind}s are: {', '.join(known)})")
        if len(set(names)) != len(names):
            raise SlingctlError(f"an {kind} is named twice in {', '.join(names)}")
    return tuple(inputs), tuple(outputs)


class _Probe:
    """Directional derivatives and finite differences of one prepared Model Exchange instance."""

    def __init__(self, me: _ModelExchange, inputs: Sequence[str], outputs: Sequence[str]):
        known = me.sim.variables
        inst = me.sim.instance
        self.me = me
        self.inputs, self.outputs = tuple(inputs), tuple(outputs)
        self.input_vrs = [known[n].vr for n in inputs]
        self.output_vrs = [known[n].vr for n in outputs]
        self.get = inst.getFloat64 if me.fmi3 else inst.getReal
        self.set = inst.setFloat64 if me.fmi3 else inst.setReal
        self.operating_inputs = np.array(
            me.sim.call(lambda: self.get(self.input_vrs), "reading the inputs"), dtype=float)

    def set_inputs(self, u: np.ndarray) -> None:
        self.me.sim.call(lambda: self.set(self.input_vrs, [float(v) for v in u]),
                         "setting the inputs")

    def read_outputs(self) -> np.ndarray:
        return np.array(self.me.sim.call(lambda: self.get(self.output_vrs),
                                         "reading the outputs"), dtype=float)

    def analytic(self) -> tuple[np.ndarray, ...]:
        me, inst = self.me, self.me.sim.instance
        A = me.directional(me.state_vrs)
        B = me.directional(self.input_vrs)

        def output_rows(known_vrs):
            what = f"directional derivatives of the outputs {', '.join(self.outputs)}"
            columns = [me.sim.call(lambda seed=seed: inst.getDirectionalDerivative(
                self.output_vrs, known_vrs, list(seed)), what) for seed in np.eye(len(known_vrs))]
            return np.array(columns, dtype=float).T

        return A, B, output_rows(me.state_vrs), output_rows(self.input_vrs)

    def _steps(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Steps for the states (as linearise's A check) and the inputs: a force input
        FD_FORCE_STEP, the rest-length change the position step (it moves the tension stretch
        one for one, so it too stays in the regime)."""
        self.me.set_state(state)
        state_steps = _fd_steps(self.me.stretches(), None)
        input_steps = np.array([state_steps[0] if n == "input.tensionRestLengthChange"
                                else FD_FORCE_STEP for n in self.inputs])
        return state_steps, input_steps

    def numeric(self, state: np.ndarray) -> np.ndarray:
        """Central differences of (derivatives, outputs) w.r.t. (states, inputs)."""
        me, u0 = self.me, self.operating_inputs
        state_steps, input_steps = self._steps(state)

        def evaluate(s, u):
            self.set_inputs(u)
            me.set_state(s)
            return np.concatenate([me.derivatives(), self.read_outputs()])

        n, m = len(STATES), len(self.inputs)
        columns = []
        try:
            for j in range(n + m):
                ds, du = np.zeros(n), np.zeros(m)
                if j < n:
                    ds[j] = h = state_steps[j]
                else:
                    du[j - n] = h = input_steps[j - n]
                columns.append((evaluate(state + ds, u0 + du) - evaluate(state - ds, u0 - du))
                               / (2.0 * h))
        finally:
            self.set_inputs(u0)
            me.set_state(state)
        return np.column_stack(columns)


def _block_errors(analytic: np.ndarray, numeric: np.ndarray, n: int, scales: np.ndarray) -> dict:
    """Largest relative difference in each of the blocks A, B, C, D of augmented Jacobians."""
    errors = {}
    for rows, block_names in ((slice(0, n), "AB"), (slice(n, None), "CD")):
        a, b = analytic[rows], numeric[rows]
        for cols, block in ((slice(0, n), block_names[0]), (slice(n, None), block_names[1])):
            masked_a, masked_b = np.zeros_like(a), np.zeros_like(b)
            masked_a[:, cols], masked_b[:, cols] = a[:, cols], b[:, cols]
            # the row scale is the whole row's (so a block's zero entries divide by its row)
            error = np.abs(masked_a - masked_b) * scales
            scale = np.abs(a * scales).max(axis=1, keepdims=True)
            scale[scale == 0.0] = 1.0
            errors[block] = float((error / scale).max()) if error.size else 0.0
    return errors


def io_model_at(state, values: Mapping | None = None, *, fmu=None, inputs=INPUTS,
                outputs=OUTPUTS, name: str = "operating point") -> IOModel:
    """The input/output model at a state, with the inputs at their values in `values`.

    Parameters
    ----------
    state : array_like
        ``(x, vx, y, vy)`` in m and m/s.
    values : mapping, optional
        Parameter values, and constant inputs (e.g. ``{"input.force.y": 2e-3}``) that hold
        the operating point; default the FMU's defaults.
    fmu : path, optional
        The FMU; default ``build/SlingshotWeb.fmu``.
    inputs, outputs : sequence of str
        B's columns (from :data:`INPUTS`) and C's rows (Real outputs of the FMU).
    name : str
        The model's name.

    Returns
    -------
    IOModel
    """
    path = _fmu_path(fmu)
    inputs, outputs = check_names(path, inputs, outputs)
    me, s = _instance(path), _checked_state(state)
    with me.lock:
        me.prepare(dict(values or {}))
        return _model(me, s, inputs, outputs, name)


def _model(me: _ModelExchange, state: np.ndarray, inputs, outputs, name: str,
           side: str = "") -> IOModel:
    probe = _Probe(me, inputs, outputs)
    me.set_state(state)
    stretches = me.stretches()
    derivatives = me.derivatives()
    A, B, C, D = probe.analytic()
    numeric = probe.numeric(state)
    analytic = np.block([[A, B], [C, D]])
    scales = np.concatenate([STATE_SCALES, [INPUT_SCALES[n] for n in inputs]])
    errors = _block_errors(analytic, numeric, len(STATES), scales)
    errors["all"] = relative_difference(analytic, numeric, scales)
    kind = ONE_SIDED if side else point_kind(state, derivatives, A, stretches)
    return IOModel(name=name, regime=regime_label(stretches), kind=kind,
                   note=side or kind_note(kind, state, derivatives), state=state, inputs=inputs,
                   outputs=outputs, A=A, B=B, C=C, D=D, fd_max_rel_error=errors)


def one_sided_models(model: IOModel, values: Mapping, *, fmu=None) -> list[IOModel]:
    """The models on either side of a switching point along the launch axis, at rest.

    A switching point's Jacobian is the mean of its sides' (each Heaviside term on its switch
    takes the value 1/2) and holds on neither: the web there follows one side's dynamics or
    the other's, whichever its motion is in. For the rest point the sides are the arrest
    regime (y > 0, the tension line taut) and the launch regime (y < 0, the tension line slack,
    no y-stiffness to first order); along x one radial is slack on either side.

    Parameters
    ----------
    model : IOModel
        A model whose ``kind`` is ``"switching point"``; any other model is returned alone.
    values : mapping
        The parameter values (and constant inputs) `model` was made with.
    fmu : path, optional
        The web FMU.

    Returns
    -------
    list of IOModel
        One model per distinct side: at the state moved by SIDE_OFFSET along +y and -y (at
        rest, with the same inputs), named ``"<name>, y > 0"`` and ``"<name>, y < 0"``, whose
        ``note`` says where it applies; both sides in one model when they are the same regime.
    """
    if model.kind != SWITCHING:
        return [model]
    path = _fmu_path(fmu)
    me = _instance(path)
    sides = []
    with me.lock:
        me.prepare(dict(values))
        for sign, text in ((1.0, "y > 0"), (-1.0, "y < 0")):
            state = model.state + np.array([0.0, 0.0, sign * SIDE_OFFSET, 0.0])
            me.set_state(state)
            regime = regime_label(me.stretches())
            if sides and sides[-1][2] == regime:
                sides[-1] = (sides[-1][0], "y != 0", regime)
                continue
            sides.append((state, text, regime))
        return [_model(me, state, model.inputs, model.outputs, f"{model.name}, {text}",
                       side=f"one side of the switching point '{model.name}': holds while "
                            f"the motion stays at {text} ({regime}), not across the switch")
                for state, text, regime in sides]


def io_models(points: Sequence[OperatingPoint], values: Mapping, *, fmu=None, inputs=INPUTS,
              outputs=OUTPUTS) -> list[IOModel]:
    """The input/output model at each of `points` (from :func:`~slingctl.linearise.linearise`).

    Parameters
    ----------
    points : sequence of OperatingPoint
        Operating points of a launch with parameter values `values`.
    values : mapping
        The launch's parameter values.
    fmu, inputs, outputs
        As for :func:`io_model_at`.
    """
    path = _fmu_path(fmu)
    inputs, outputs = check_names(path, inputs, outputs)
    me = _instance(path)
    with me.lock:
        me.prepare(dict(values))
        return [_model(me, p.state, inputs, outputs, p.name) for p in points]


def linearise_io(values: Mapping | None = None, trajectory=None, *, fmu=None,
                 preset: str = "sim1", inputs=INPUTS, outputs=OUTPUTS) -> list[IOModel]:
    """:func:`~slingctl.linearise.linearise`, then the input/output model at each point.

    Parameters
    ----------
    values : mapping, optional
        Parameter values (SI); default the trajectory's, or the preset's.
    trajectory : Trajectory, optional
        The launch; default: run it.
    fmu : path, optional
        The web FMU.
    preset : str
        Used when neither `values` nor `trajectory` is given.
    inputs : sequence of str
        Columns of B and D, among :data:`INPUTS` (N for forces, m for the line).
    outputs : sequence of str
        Rows of C and D: Real outputs of the FMU by name.

    Returns
    -------
    list of IOModel
        One per operating point of :func:`~slingctl.linearise.linearise`, in its order.
    """
    path = _fmu_path(fmu)
    check_names(path, inputs, outputs)
    points = linearise(values, trajectory, fmu=path, preset=preset)
    if values is None:
        values = (dict(trajectory.parameters) if trajectory is not None
                  else params.resolve(path, preset))
    return io_models(points, values, fmu=path, inputs=inputs, outputs=outputs)

