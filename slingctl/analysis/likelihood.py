"""Gaussian likelihoods of a fit's residuals and the information criteria built on them.

The residuals r_i of a fit (data minus model, m) have, per axis, the measurement noise sigma_a
of that axis (`noise`) times one common factor s: the noise fixes how the two axes are weighted,
and s (fitted by maximum likelihood) admits that a model's error is larger than the tracking's.
Two error models:

independent (`information`)
    r_i ~ N(0, (s sigma_i)²) independently; with chi² = sum (r_i / sigma_i)², s² = chi² / N and
    log L = -N/2 (log 2 pi + 1) - sum log sigma_i - N log s;  k = (model parameters) + 1.
autocorrelated (`ar1_information`)
    each axis's residuals a stationary first-order autoregressive process with standard
    deviation s sigma_a and lag-one correlation rho_a: w_t = r_t / sigma_a,
    w_t = rho_a w_(t-1) + e_t, e_t ~ N(0, s² (1 - rho_a²)), the first value from the stationary
    distribution.  With Q_a = (1 - rho_a²) w_1² + sum (w_t - rho_a w_(t-1))², s² =
    sum_a Q_a / (1 - rho_a²) / N and log L = sum_a [-n_a/2 log(2 pi s² (1 - rho_a²)) +
    1/2 log(1 - rho_a²)] - N/2 - sum log sigma_i, maximised over the rho_a;  k = (model
    parameters) + 1 + (axes).  rho = 0 is the independent model, so the two compare by their
    likelihoods: model error is smooth in time, and where it dominates the autocorrelated
    model is far more likely.

AIC = 2 k - 2 log L,  BIC = k log N - 2 log L.  Differences between models fitted to the same
data do not depend on the sigma_i.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import minimize

#: Largest |rho| of the autocorrelated model.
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
        Fitted parameters, the scale s (and the rho) included.
    rho : tuple of float
        Lag-one correlation of each axis (empty for independent errors).
    """

    log_likelihood: float
    aic: float
    bic: float
    chi2: float
    scale: float
    n: int
    k: int
    rho: tuple = ()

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


def ar1_information(residuals_by_axis, noise_by_axis, parameters: int) -> Information:
    """The `Information` of residuals (one array per axis) with each axis's noise, as
    autocorrelated errors (see the module docstring); its ``rho`` holds each axis's rho."""
    weighted = [np.asarray(r, dtype=float) / float(s)
                for r, s in zip(residuals_by_axis, noise_by_axis)]
    n = sum(w.size for w in weighted)
    log_sigma = sum(w.size * math.log(float(s)) for w, s in zip(weighted, noise_by_axis))

    def scale2(rhos):
        return sum(_innovations(w, rho) / (1.0 - rho * rho) for w, rho in zip(weighted, rhos)) / n

    def negative(z):
        rhos = MAX_RHO * np.tanh(z)
        s2 = scale2(rhos)
        return -(sum(-0.5 * w.size * math.log(2.0 * math.pi * s2 * (1.0 - rho * rho))
                     + 0.5 * math.log(1.0 - rho * rho) for w, rho in zip(weighted, rhos))
                 - 0.5 * n)

    best = minimize(negative, np.zeros(len(weighted)), method="Nelder-Mead",
                    options={"xatol": 1e-9, "fatol": 1e-10, "maxiter": 4000})
    rhos = MAX_RHO * np.tanh(best.x)
    log_likelihood = -float(best.fun) - log_sigma
    k = parameters + 1 + len(weighted)
    return Information(log_likelihood, 2.0 * k - 2.0 * log_likelihood,
                       k * math.log(n) - 2.0 * log_likelihood,
                       float(sum(w @ w for w in weighted)), math.sqrt(scale2(rhos)), n, k,
                       tuple(float(r) for r in rhos))


def ar1_covariance(lengths, rho, scale: float) -> np.ndarray:
    """Covariance of the weighted residuals (r / sigma, axes one after the other, `lengths`
    values each) under autocorrelated errors: s² rho_a^|i - j| within an axis, 0 across."""
    total = int(sum(lengths))
    result = np.zeros((total, total))
    start = 0
    for n, r in zip(lengths, rho):
        lag = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
        result[start:start + n, start:start + n] = scale * scale * float(r) ** lag
        start += n
    return result


def _innovations(w: np.ndarray, rho: float) -> float:
    """Q = (1 - rho²) w_1² + sum (w_t - rho w_(t-1))²."""
    e = w[1:] - rho * w[:-1]
    return float((1.0 - rho * rho) * w[0] * w[0] + e @ e)
