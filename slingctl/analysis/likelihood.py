"""Gaussian likelihood of a fit's residuals and the information criteria built on it.

The residuals r_i of a fit (data minus model, m) are taken as independent Gaussian errors whose
standard deviations are the measurement noise sigma_i of their axis times one common factor s:
the noise fixes how the two axes are weighted, and s (fitted by maximum likelihood,
s² = chi² / N with chi² = sum (r_i / sigma_i)²) admits that a model's error is larger than the
tracking's.  The maximised log-likelihood is

    log L = -N/2 (log 2 pi + 1) - sum log sigma_i - N log s,

with k = (fitted parameters) + 1 (for s):  AIC = 2 k - 2 log L,  BIC = k log N - 2 log L.
Differences between models fitted to the same data do not depend on the sigma_i.

A fit's residuals are model error more than noise, and model error is smooth in time: the
independence above overstates how much N values say.  `ar1_information` is the check: each
axis's residuals as a stationary first-order autoregressive process, r_t = rho r_(t-1) + e_t
with e_t ~ N(0, v), rho and v of each axis fitted by maximum likelihood (4 more parameters), the
exact Gaussian likelihood of that process (the first value with the stationary variance
v / (1 - rho²)).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import minimize_scalar

#: Largest |rho| of the autoregressive check.
MAX_RHO = 0.999


@dataclass(frozen=True)
class Information:
    """Log-likelihood and information criteria of one fit.

    Attributes
    ----------
    log_likelihood : float
    aic, bic : float
    chi2 : float
        Sum of squared residuals in units of their noise.
    scale : float
        The fitted factor s on the noise (1 where the model is as good as the tracking).
    n : int
        Data values.
    k : int
        Fitted parameters, the scale s included.
    """

    log_likelihood: float
    aic: float
    bic: float
    chi2: float
    scale: float
    n: int
    k: int

    def to_dict(self) -> dict:
        return asdict(self)


def information(residuals, noise, parameters: int) -> Information:
    """The `Information` of residuals (data minus model) with their noise and the number of
    model parameters fitted (the scale s is added to it here)."""
    residuals = np.asarray(residuals, dtype=float)
    noise = np.broadcast_to(np.asarray(noise, dtype=float), residuals.shape)
    n, k = residuals.size, parameters + 1
    chi2 = float(np.sum((residuals / noise) ** 2))
    scale = math.sqrt(chi2 / n)
    log_likelihood = (-0.5 * n * (math.log(2.0 * math.pi) + 1.0) - float(np.sum(np.log(noise)))
                      - n * math.log(scale))
    return Information(log_likelihood, 2.0 * k - 2.0 * log_likelihood,
                       k * math.log(n) - 2.0 * log_likelihood, chi2, scale, n, k)


def weights(criteria) -> np.ndarray:
    """Akaike-type weights exp(-Δ/2) / sum of a list of AIC (or BIC) values."""
    delta = np.asarray(criteria, dtype=float) - np.min(criteria)
    w = np.exp(-0.5 * delta)
    return w / w.sum()


def ar1_log_likelihood(residuals) -> tuple[float, float]:
    """The maximised exact log-likelihood of residuals as an AR(1) process, and its rho."""
    r = np.asarray(residuals, dtype=float)
    n = r.size

    def negative(rho):
        innovations = np.append(r[0] * math.sqrt(1.0 - rho * rho), r[1:] - rho * r[:-1])
        v = float(innovations @ innovations) / n
        return -(-0.5 * n * (math.log(2.0 * math.pi * v) + 1.0) + 0.5 * math.log(1.0 - rho * rho))

    best = minimize_scalar(negative, bounds=(-MAX_RHO, MAX_RHO), method="bounded",
                           options={"xatol": 1e-6})
    return -float(best.fun), float(best.x)


def ar1_information(residuals_by_axis, parameters: int) -> dict:
    """AIC and BIC of residuals (one array per axis) as independent AR(1) processes per axis,
    with `parameters` model parameters plus rho and v of each axis."""
    arrays = [np.asarray(r, dtype=float) for r in residuals_by_axis]
    results = [ar1_log_likelihood(r) for r in arrays]
    log_likelihood = sum(ll for ll, _ in results)
    n, k = sum(r.size for r in arrays), parameters + 2 * len(arrays)
    return {"log_likelihood": log_likelihood, "aic": 2.0 * k - 2.0 * log_likelihood,
            "bic": k * math.log(n) - 2.0 * log_likelihood, "rho": [rho for _, rho in results],
            "k": k, "n": n}
