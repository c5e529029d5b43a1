"""Structure of a regime's linear model: which modes each input reaches and each output sees,
the zeros, and the minimal realisation of each input/output pair.

The web's state is ``(x, vx, y, vy)``; on the launch axis (x = 0) its Jacobian is block
diagonal, and the tension line pulls along y only: the x-mode cannot be controlled from
``input.tensionRestLengthChange`` nor seen in ``position.y``. A transfer function taken from
the whole 4-state model then carries the x-mode as a pole/zero pair that should cancel but,
in floating point, does not quite: at the rest point (a switching point) the numerator of
``control.tf`` of the full line-to-height model has a ``1.4e-14 s^3`` term, and
python-control's margins of ``K = 1`` on it report a gain margin of 0.88 (-1.07 dB) where the
loop has none. So every loop number of slingctl is taken on the **minimal realisation** of
its pair (:func:`minimal_realisation`), never on the naive conversion.

Method (all decisions on a balanced, scaled copy of the matrices, so that metres, m/s and
their 2e4 s^-2 stiffness terms weigh alike):

- **per mode** (:func:`modes`): the Popov-Belevitch-Hautus test. A mode with eigenvalue
  ``lam`` is controllable from input ``b`` when ``[lam I - A, b]`` has full rank, observable
  in output ``c`` when ``[lam I - A; c]`` has; the measure reported is the smallest singular
  value of that matrix over its norm, and the mode counts as not controllable (observable)
  below :data:`RANK_TOLERANCE`;
- **minimal realisation** (:func:`minimal_realisation`): the Kalman decomposition with
  python-control's ``ctrb`` and ``obsv``: the controllable subspace (the range of the
  controllability matrix), then within it the observable one, each from an SVD with the same
  rank tolerance; the model projected on what remains. When that subspace is spanned by some
  of the states themselves (the y-states ``position.y``, ``velocity.y`` on the launch axis)
  the realisation keeps those states in their SI units, so it is the submatrix of (A, B, C, D).
  python-control's own ``minreal`` needs slycot, which slingctl does not depend on;
- **zeros** (:func:`pair_zeros`): python-control's ``zeros`` (the QZ algorithm on the
  Rosenbrock matrix) of the minimal realisation (the transmission zeros) and of the whole
  model (invariant zeros: the transmission zeros and the decoupling zeros, the modes the pair
  does not reach).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import control
import numpy as np
from scipy.linalg import matrix_balance

from .errors import SlingctlError
from .iomodel import IOModel, signal_name
from .linearise import STATES, classify_modes, pole_damping

#: A mode counts as not controllable (not observable) when the PBH matrix's smallest singular
#: value is below this fraction of its norm; the same relative tolerance decides the ranks of
#: the Kalman decomposition.
RANK_TOLERANCE = 1e-8


def _scaled(model: IOModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(T, A_s, B_s, C_s, radius): the diagonal balancing similarity T (``x = T x_s``), the
    model in balanced coordinates, A over its spectral radius (returned too), input columns and
    output rows of unit norm (none of which changes a rank)."""
    A = np.asarray(model.A, dtype=float)
    _, (scale, _) = matrix_balance(A, permute=False, separate=True)
    T = np.diag(scale)
    As = A * (1.0 / scale)[:, None] * scale[None, :]
    radius = float(np.abs(np.linalg.eigvals(A)).max()) if A.size else 0.0
    As = As / radius if radius > 0.0 else As   # time in units of the fastest mode's
    Bs = model.B / scale[:, None]
    Cs = model.C * scale[None, :]
    return T, As, _unit(Bs, axis=0), _unit(Cs, axis=1), radius


def _unit(M: np.ndarray, axis: int) -> np.ndarray:
    norms = np.linalg.norm(M, axis=axis, keepdims=True)
    return M / np.where(norms > 0.0, norms, 1.0)


def _pbh(matrix: np.ndarray) -> float:
    """Smallest singular value of a PBH matrix over its largest (0: rank deficient)."""
    s = np.linalg.svd(matrix, compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0.0 else 0.0


@dataclass(frozen=True)
class ModeStructure:
    """Who reaches and who sees one mode (a complex pair, or a real pole) of a model.

    Attributes
    ----------
    poles : tuple of complex
        The mode's poles, s^-1 (two for a complex pair, one for a real pole).
    wn, zeta : float
        Natural frequency (rad/s) and damping ratio of the first pole (as ``control.damp``).
    axis : str
        ``"x"`` or ``"y"``: which way the mode moves (:func:`slingctl.linearise.classify_modes`).
    controllability : dict
        Input name -> PBH measure (0 to 1; below :data:`RANK_TOLERANCE`: not controllable).
    observability : dict
        Output name -> PBH measure.
    """

    poles: tuple
    wn: float
    zeta: float
    axis: str
    controllability: dict
    observability: dict

    def controllable(self, input_name: str) -> bool:
        """Whether `input_name` reaches this mode."""
        return self.controllability[input_name] > RANK_TOLERANCE

    def observable(self, output_name: str) -> bool:
        """Whether `output_name` sees this mode."""
        return self.observability[output_name] > RANK_TOLERANCE

    def name(self) -> str:
        """E.g. ``"y-mode -37.8 +- 160.8j"`` or ``"x-mode -0.0133 +- 204.1j"``."""
        p = self.poles[0]
        text = f"{p.real:.3g} +- {abs(p.imag):.4g}j" if p.imag else f"{p.real:.4g}"
        return f"{self.axis}-mode {text}"

    def to_dict(self) -> dict:
        return {"axis": self.axis, "poles": [{"re": p.real, "im": p.imag} for p in self.poles],
                "wn": self.wn, "zeta": self.zeta,
                "controllability": dict(self.controllability),
                "controllable": {n: self.controllable(n) for n in self.controllability},
                "observability": dict(self.observability),
                "observable": {n: self.observable(n) for n in self.observability}}


def _mode_axis(pole: complex, A: np.ndarray) -> str:
    """The axis of the mode of `pole` as :func:`classify_modes` names it (4-state models)."""
    if A.shape != (len(STATES), len(STATES)):
        return "?"
    best = min(classify_modes(A), key=lambda m: min(abs(np.asarray(m.poles) - pole)))
    return best.axis


def modes(model: IOModel) -> list[ModeStructure]:
    """Each mode of `model` with its controllability from every input and observability in
    every output (PBH tests, module docstring).

    Parameters
    ----------
    model : IOModel
        The operating point's model.

    Returns
    -------
    list of ModeStructure
        One per complex pair or real pole, slowest first.
    """
    _, As, Bs, Cs, radius = _scaled(model)
    eigenvalues = np.linalg.eigvals(np.asarray(model.A, dtype=float))
    chosen = [p for p in eigenvalues if p.imag >= 0.0]
    chosen.sort(key=lambda p: abs(p))
    n = len(eigenvalues)
    eye = np.eye(n)
    found = []
    for p in chosen:
        lam = complex(p)
        # the PBH test on the scaled matrices, whose eigenvalues are those of A over radius
        shifted = (lam / (radius or 1.0)) * eye - As
        controllability = {name: _pbh(np.hstack([shifted, Bs[:, [j]]]))
                           for j, name in enumerate(model.inputs)}
        observability = {name: _pbh(np.vstack([shifted, Cs[[i], :]]))
                         for i, name in enumerate(model.outputs)}
        poles = (lam, lam.conjugate()) if lam.imag else (lam,)
        wn, zeta = pole_damping(lam)
        found.append(ModeStructure(poles, wn, zeta, _mode_axis(lam, model.A), controllability,
                                   observability))
    return found


def _basis(M: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the range of `M` (rank by :data:`RANK_TOLERANCE`)."""
    if not M.size:
        return np.zeros((M.shape[0], 0))
    U, s, _ = np.linalg.svd(M)
    rank = int(np.sum(s > RANK_TOLERANCE * s[0])) if s.size and s[0] > 0.0 else 0
    return U[:, :rank]


def _krylov(A: np.ndarray, B: np.ndarray, kind: str) -> np.ndarray:
    """python-control's controllability matrix of (A, B) with each block scaled to unit norm
    (the same range, without the spread of ``|A|^k``)."""
    matrix = control.ctrb(A, B) if kind == "ctrb" else control.obsv(A, B).T
    blocks = np.split(matrix, A.shape[0], axis=1)
    return np.hstack([_unit(b, axis=None) if np.any(b) else b for b in blocks])


@dataclass(frozen=True)
class MinimalRealisation:
    """The minimal realisation of one model from some inputs to some outputs.

    Attributes
    ----------
    system : control.StateSpace
        The realisation (SI units; signal names as :func:`slingctl.iomodel.signal_name`).
    states : tuple of str
        The FMU states it keeps, when its state space is spanned by some of the model's states
        (then A, B, C are submatrices of the model's); empty when it is a projection.
    removed : tuple of complex
        Poles of the whole model that the pair does not have (modes it does not reach or see).
    """

    system: control.StateSpace
    states: tuple
    removed: tuple

    @property
    def order(self) -> int:
        return int(self.system.nstates)

    def to_dict(self) -> dict:
        s = self.system
        return {"order": self.order, "states": list(self.states),
                "A": np.asarray(s.A).tolist(), "B": np.asarray(s.B).tolist(),
                "C": np.asarray(s.C).tolist(), "D": np.asarray(s.D).tolist(),
                "poles": [{"re": p.real, "im": p.imag} for p in _poles(s)],
                "removed_poles": [{"re": p.real, "im": p.imag} for p in self.removed]}


def _poles(system) -> np.ndarray:
    return np.linalg.eigvals(np.asarray(system.A, dtype=float)) if system.nstates else \
        np.zeros(0, complex)


def _aligned(Q: np.ndarray) -> list[int] | None:
    """The states spanning the columns of `Q` (orthonormal), if they span exactly those."""
    r = Q.shape[1]
    weights = np.linalg.norm(Q, axis=1)
    chosen = sorted(np.argsort(-weights)[:r].tolist())
    others = [k for k in range(Q.shape[0]) if k not in chosen]
    return chosen if not others or weights[others].max() <= RANK_TOLERANCE else None


def minimal_realisation(model: IOModel, inputs: Sequence[str],
                        outputs: Sequence[str]) -> MinimalRealisation:
    """The minimal realisation of `model` from `inputs` to `outputs` (module docstring).

    Parameters
    ----------
    model : IOModel
        The operating point's model.
    inputs, outputs : sequence of str
        FMU names among the model's inputs and outputs.

    Returns
    -------
    MinimalRealisation
    """
    for kind, names, known in (("input", inputs, model.inputs),
                               ("output", outputs, model.outputs)):
        unknown = [n for n in names if n not in known]
        if unknown or not names:
            raise SlingctlError(f"the model at {model.name} has no {kind} "
                                f"{', '.join(unknown) or '(none given)'} (its {kind}s: "
                                f"{', '.join(known)})")
    cols = [model.inputs.index(n) for n in inputs]
    rows = [model.outputs.index(n) for n in outputs]
    sub = replace(model, inputs=tuple(inputs), outputs=tuple(outputs), B=model.B[:, cols],
                  C=model.C[rows, :], D=model.D[np.ix_(rows, cols)])
    T, As, Bs, Cs, radius = _scaled(sub)
    Qc = _basis(_krylov(As, Bs, "ctrb"))
    Ac, Cc = Qc.T @ As @ Qc, Cs @ Qc
    Q = Qc @ _basis(_krylov(Ac, Cc, "obsv")) if Qc.shape[1] else Qc   # the kept subspace
    names = dict(inputs=[signal_name(n) for n in inputs],
                 outputs=[signal_name(n) for n in outputs])
    kept = _aligned(Q) if Q.shape[1] else []   # T is diagonal: alignment is T's too
    if kept is not None:
        A, B, C = (sub.A[np.ix_(kept, kept)], sub.B[kept, :], sub.C[:, kept])
        states = tuple(STATES[k] for k in kept)
    else:   # a projection: x = T Q z
        Tinv = np.linalg.inv(T)
        A, B, C = Q.T @ Tinv @ sub.A @ T @ Q, Q.T @ Tinv @ sub.B, sub.C @ T @ Q
        states = ()
    system = control.ss(A, B, C, sub.D, **names,
                        states=[signal_name(s) for s in states] or None)
    removed = _unmatched(np.linalg.eigvals(sub.A), _poles(system))
    return MinimalRealisation(system, states, tuple(removed))


def _unmatched(every: np.ndarray, kept: np.ndarray) -> list[complex]:
    """The members of `every` left when each of `kept` takes away its nearest one."""
    left = list(np.asarray(every, dtype=complex))
    for p in np.asarray(kept, dtype=complex):
        left.pop(int(np.argmin([abs(q - p) for q in left])))
    return sorted(left, key=lambda p: (abs(p), -p.imag))


def pair_zeros(model: IOModel, input_name: str, output_name: str) -> dict:
    """Transmission zeros (of the minimal realisation) and invariant zeros (of the whole
    model) of one pair, s^-1.

    Parameters
    ----------
    model : IOModel
    input_name, output_name : str

    Returns
    -------
    dict
        ``{"transmission": array, "invariant": array}`` of complex zeros (finite ones).
    """
    minimal = minimal_realisation(model, [input_name], [output_name]).system
    whole = model.pair(input_name, output_name)
    return {"transmission": _finite(control.zeros(minimal) if minimal.nstates else []),
            "invariant": _finite(control.zeros(whole))}


def _finite(zeros) -> np.ndarray:
    z = np.asarray(zeros, dtype=complex).reshape(-1)
    return np.sort_complex(z[np.isfinite(z)])


@dataclass(frozen=True)
class PairStructure:
    """One input/output pair of a model: its minimal realisation, zeros and unit-step response.

    Attributes
    ----------
    input, output : str
    minimal : MinimalRealisation
    transmission_zeros, invariant_zeros : numpy.ndarray
        s^-1 (see :func:`pair_zeros`).
    step : dict
        python-control's ``step_info`` of the unit-step response of the minimal realisation
        (SI: s, output units per input unit), empty when the response does not settle
        (a pole on or right of the imaginary axis) or the input does not act.
    """

    input: str
    output: str
    minimal: MinimalRealisation
    transmission_zeros: np.ndarray
    invariant_zeros: np.ndarray
    step: dict

    def to_dict(self) -> dict:
        return {"input": self.input, "output": self.output, "minimal": self.minimal.to_dict(),
                "transmission_zeros": [{"re": z.real, "im": z.imag}
                                       for z in self.transmission_zeros],
                "invariant_zeros": [{"re": z.real, "im": z.imag} for z in self.invariant_zeros],
                "step_info": dict(self.step)}


def step_info(system: control.StateSpace) -> dict:
    """python-control's ``step_info`` of a SISO system's unit step, or ``{}`` when it does not
    settle (a pole at Re >= 0 within :func:`slingctl.stability.axis_tolerance`) or is zero."""
    from .stability import stability
    if not system.nstates or not stability(_poles(system)).stable:
        return {}
    info = control.step_info(system)
    return {k: float(v) for k, v in info.items()}


def pair_structure(model: IOModel, input_name: str, output_name: str) -> PairStructure:
    """:class:`PairStructure` of one pair of `model`."""
    minimal = minimal_realisation(model, [input_name], [output_name])
    zeros = pair_zeros(model, input_name, output_name)
    return PairStructure(input_name, output_name, minimal, zeros["transmission"],
                         zeros["invariant"], step_info(minimal.system))
