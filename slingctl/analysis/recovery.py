"""Synthetic check of the model selection: recordings simulated from each candidate, recovered?

For a "true" candidate, its fitted x and y at the field frames plus noise drawn from the error
model its field fit has (`likelihood.ar1_information`: on each axis a stationary first-order
autoregressive process with the standard deviation s sigma_a and the correlation rho_a of its
field residuals, so the synthetic recording is as far from its model, and as smoothly, as the
real one is from the fit) are fitted by
every competing candidate, each from its own field optimum (and from the truth's where the
truth is nested in it).  The selection rule is applied to the fits: the check passes where it
picks the true candidate.  The truth's own fit also says how far each recovered parameter is
from the value it was simulated with, in its reported standard errors.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from .jointfit import AXES, CandidateFit, FieldFitter, nested_in, start_from
from .selection import CRITERION


def simulate(best: CandidateFit, fitter: FieldFitter, rng: np.random.Generator) -> np.ndarray:
    """A synthetic recording (data vector, x then y) from a fitted candidate."""
    parts = []
    for axis, rho in zip(AXES, best.likelihood.rho):
        clean = best.displacements[axis]
        sd = best.likelihood.scale * fitter.data.noise[axis].sigma
        noise = np.empty(clean.size)
        noise[0] = rng.normal(0.0, sd)
        for t in range(1, clean.size):
            noise[t] = rho * noise[t - 1] + rng.normal(0.0, sd * np.sqrt(1.0 - rho * rho))
        parts.append(clean + noise)
    return np.concatenate(parts)


def recover(fitter: FieldFitter, fits: Mapping[str, CandidateFit], truths: Sequence[str],
            competitors: Sequence[str], seed: int) -> list[dict]:
    """Fit synthetic recordings of each truth with every competitor; one dict per truth.

    Returns
    -------
    list of dict
        ``truth``, ``selected`` (the competitor the rule picks), ``recovered`` (bool),
        ``criteria`` (competitor -> criterion value), ``parameter_errors`` (the truth's own
        fit: value minus truth in standard errors, per parameter), ``noise_scale``.
    """
    rng = np.random.default_rng(seed)
    report = []
    for truth_key in truths:
        truth = fits[truth_key]
        data = simulate(truth, fitter, rng)
        criteria, own = {}, None
        for key in competitors:
            best = fits[key]
            launcher = fitter.launcher(best.candidate)
            starts = [start_from(best.candidate, best.parameters, best.shift, launcher)]
            if nested_in(truth, best.candidate, launcher):
                starts.append(start_from(best.candidate, truth.parameters, truth.shift, launcher))
            fitted = fitter.fit(best.candidate, data=data, extra_starts=starts, search=False)
            criteria[key] = getattr(fitted.likelihood, CRITERION)
            if key == truth_key:
                own = fitted
        selected = min(criteria, key=criteria.get)
        errors = {}
        if own is not None:
            for name, value, sigma in zip(own.result.names, own.result.values, own.result.sigma):
                errors[name] = float((value - truth.values[name]) / sigma)
        report.append({"truth": truth_key, "selected": selected,
                       "recovered": selected == truth_key, "criteria": criteria,
                       "parameter_errors": errors, "noise_scale": truth.likelihood.scale,
                       "noise_rho": list(truth.likelihood.rho)})
    return report
