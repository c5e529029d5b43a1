"""Which candidate the recording supports, by how much, and what it cannot pin down.

The rule: the smallest BIC (`CRITERION`) of the noise-weighted likelihood with autocorrelated
errors (`likelihood.ar1_information`, evaluated at each candidate's least-squares optimum)
selects; its AIC and both criteria with independent errors (`likelihood.information`) are
reported beside it, each with its weights exp(-Δ/2)/sum.
A parameter counts as not identified by a fit when it ends on the edge of its range, when its
standard error is not finite, or when its correlation with another parameter (under the
autocorrelated errors) exceeds `CORRELATION_LIMIT` in magnitude (the pair is named).
"""

from __future__ import annotations

import math
from typing import Mapping

from .jointfit import CandidateFit
from .likelihood import weights

CRITERION = "bic"
CORRELATION_LIMIT = 0.95


def ranking(fits: Mapping[str, CandidateFit]) -> list[dict]:
    """One row per candidate, best `CRITERION` first: x/y RMS, the log-likelihood, AIC and BIC
    with autocorrelated errors (``rho_x``, ``rho_y``, ``scale``) and with independent ones
    (``*_iid``), their differences from the best and their weights."""
    keys = list(fits)
    columns = {"aic": [fits[k].likelihood.aic for k in keys],
               "bic": [fits[k].likelihood.bic for k in keys],
               "aic_iid": [fits[k].independent.aic for k in keys],
               "bic_iid": [fits[k].independent.bic for k in keys]}
    rows = []
    for i, key in enumerate(keys):
        f = fits[key]
        row = {"key": key, "label": f.candidate.label, "fitted_parameters": len(f.result.names),
               "x_rms": f.x_rms, "y_rms": f.y_rms,
               "log_likelihood": f.likelihood.log_likelihood, "scale": f.likelihood.scale,
               "rho_x": f.likelihood.rho[0], "rho_y": f.likelihood.rho[1],
               "log_likelihood_iid": f.independent.log_likelihood,
               "scale_iid": f.independent.scale, "chi2": f.independent.chi2}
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
    r, correlation = fitted.result, fitted.correlation
    names = list(r.names)
    at_bound = [n for n, b in zip(names, r.at_bound) if b]
    no_sigma = [n for n, s in zip(names, fitted.sigma) if not math.isfinite(s)]
    correlated = [{"pair": [names[i], names[j]], "correlation": float(correlation[i, j])}
                  for i in range(len(names)) for j in range(i + 1, len(names))
                  if math.isfinite(correlation[i, j])
                  and abs(correlation[i, j]) > CORRELATION_LIMIT]
    unidentified = sorted(set(at_bound) | set(no_sigma) |
                          {n for c in correlated for n in c["pair"]}, key=names.index)
    return {"at_bound": at_bound, "no_sigma": no_sigma, "correlated": correlated,
            "unidentified": unidentified}
