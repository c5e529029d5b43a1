"""Which candidate the recording supports, by how much, and what it cannot pin down.

The rule: the smallest BIC (`CRITERION`) of the noise-weighted Gaussian likelihood
(`likelihood.information`) selects; AIC and the autoregressive check
(`likelihood.ar1_information`) are reported beside it, with the weights exp(-Δ/2)/sum of each.
A parameter counts as not identified by a fit when it ends on the edge of its range, when its
standard error is not finite, or when its correlation with another parameter exceeds
`CORRELATION_LIMIT` in magnitude (the pair is named).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from .jointfit import AXES, CandidateFit
from .likelihood import ar1_information, weights

CRITERION = "bic"
CORRELATION_LIMIT = 0.95


def residuals_by_axis(fitted: CandidateFit, trajectory) -> list[np.ndarray]:
    """Data minus model of each axis (x, y) over the fitted frames."""
    return [getattr(trajectory, a) - fitted.displacements[a] for a in AXES]


def ranking(fits: Mapping[str, CandidateFit], trajectory) -> list[dict]:
    """One row per candidate, best `CRITERION` first: x/y RMS, log-likelihood, AIC, BIC, their
    differences from the best and weights, and the autoregressive check's AIC and BIC."""
    keys = list(fits)
    ar1 = {k: ar1_information(residuals_by_axis(fits[k], trajectory),
                              len(fits[k].result.names)) for k in keys}
    columns = {"aic": [fits[k].information.aic for k in keys],
               "bic": [fits[k].information.bic for k in keys],
               "aic_ar1": [ar1[k]["aic"] for k in keys], "bic_ar1": [ar1[k]["bic"] for k in keys]}
    rows = []
    for i, key in enumerate(keys):
        f = fits[key]
        row = {"key": key, "label": f.candidate.label, "free": len(f.result.names),
               "x_rms": f.x_rms, "y_rms": f.y_rms,
               "log_likelihood": f.information.log_likelihood, "chi2": f.information.chi2,
               "scale": f.information.scale, "rho_x": ar1[key]["rho"][0],
               "rho_y": ar1[key]["rho"][1]}
        for name, values in columns.items():
            row[name] = values[i]
            row[f"delta_{name}"] = values[i] - min(values)
            row[f"weight_{name}"] = float(weights(values)[i])
        rows.append(row)
    return sorted(rows, key=lambda r: r[CRITERION])


def identifiability(fitted: CandidateFit) -> dict:
    """What a fit cannot pin down: ``at_bound`` and ``no_sigma`` (parameter names),
    ``correlated`` (pairs with |correlation| above the limit, with it) and ``unidentified``
    (every parameter named in any of them)."""
    r = fitted.result
    names = list(r.names)
    at_bound = [n for n, b in zip(names, r.at_bound) if b]
    no_sigma = [n for n, s in zip(names, r.sigma) if not math.isfinite(s)]
    correlated = [{"pair": [names[i], names[j]], "correlation": float(r.correlation[i, j])}
                  for i in range(len(names)) for j in range(i + 1, len(names))
                  if math.isfinite(r.correlation[i, j])
                  and abs(r.correlation[i, j]) > CORRELATION_LIMIT]
    unidentified = sorted(set(at_bound) | set(no_sigma) |
                          {n for c in correlated for n in c["pair"]}, key=names.index)
    return {"at_bound": at_bound, "no_sigma": no_sigma, "correlated": correlated,
            "unidentified": unidentified}
