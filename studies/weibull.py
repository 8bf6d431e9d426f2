"""Weibull statistics of crushing strengths (seed 003 eqs 27-29).

``P_s(sigma) = exp(-(sigma / sigma0)^m)`` (eq 27); the paper's estimate sorts the N
strengths ascending, gives the i-th (1-based) the survival probability
``P_s,i = 1 - i / (N + 1)`` (eq 29) and fits the straight line
``ln ln(1 / P_s) = m ln sigma - m ln sigma0`` (eq 28) by least squares.

Beside it, the practice of ASTM C1239 / ISO 20501: maximum likelihood (location fixed at
0), the unbiased modulus and two-sided confidence bounds from the pivotal quantities of
Thoman, Bain and Antle (1969), ``m_hat / m`` and ``m_hat ln(sigma0_hat / sigma0)``, whose
distributions depend on N only. They are simulated once per N (20000 standard Weibull
samples from a fixed seed) and cached for the process; the unbiasing factor is
``1 / E[m_hat / m]`` (0.93 at N = 20).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from fdem.errors import InvalidInputError

__all__ = ["MaximumLikelihoodFit", "WeibullFit", "fit_mle", "fit_rank_regression",
           "mle_parameters", "survival_probabilities"]


class WeibullFit(NamedTuple):
    m: float  # Weibull modulus
    sigma0: float  # strength at a survival probability of 1/e
    r2: float  # coefficient of determination of the eq 28 line


def _strengths(values) -> np.ndarray:
    try:
        strengths = np.asarray(values, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise InvalidInputError("strengths must be numbers") from None
    if len(strengths) < 3:
        raise InvalidInputError(f"a Weibull fit needs at least 3 strengths, got {len(strengths)}")
    if not np.all(np.isfinite(strengths)):
        raise InvalidInputError(
            "strengths must be finite (a particle without a peak has no strength)")
    if np.any(strengths <= 0):
        raise InvalidInputError("strengths must be positive")
    if np.all(strengths == strengths[0]):
        raise InvalidInputError("all strengths are equal: the Weibull modulus is undefined")
    return np.sort(strengths)


def survival_probabilities(n: int) -> np.ndarray:
    """``P_s,i = 1 - i / (N + 1)`` for the ascending ranks ``i = 1..N`` (eq 29)."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise InvalidInputError(f"n must be an integer >= 1, got {n!r}")
    return 1.0 - np.arange(1, n + 1) / (n + 1.0)


def fit_rank_regression(strengths) -> WeibullFit:
    """m, sigma0 and R^2 of the least-squares line of eq 28 through eq 29's positions."""
    sigma = _strengths(strengths)
    x = np.log(sigma)
    y = np.log(np.log(1.0 / survival_probabilities(len(sigma))))
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    r2 = 1.0 - float(residual @ residual) / float(((y - y.mean()) ** 2).sum())
    return WeibullFit(m=float(slope), sigma0=float(math.exp(-intercept / slope)), r2=r2)


class MaximumLikelihoodFit(NamedTuple):
    m: float  # maximum-likelihood modulus (biased high for small N)
    sigma0: float  # maximum-likelihood characteristic strength
    m_unbiased: float  # m times the unbiasing factor of N
    m_bounds: tuple[float, float]  # two-sided bounds at the confidence level
    sigma0_bounds: tuple[float, float]
    confidence: float
    n: int


def mle_parameters(samples: np.ndarray, iterations: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Maximum-likelihood ``m, sigma0`` of each row of ``samples`` (location 0).

    Newton iterations on the profile equation
    ``sum x^m ln x / sum x^m - 1 / m - mean(ln x) = 0`` from Menon's estimate
    ``pi / (sqrt 6 std(ln x))``, then ``sigma0 = mean(x^m)^(1/m)``; ``x`` is scaled by its
    largest value so that ``x^m`` cannot overflow.
    """
    samples = np.atleast_2d(np.asarray(samples, dtype=np.float64))
    if (samples.ndim != 2 or samples.shape[1] < 2 or not np.isfinite(samples).all()
            or (samples <= 0.0).any()):
        raise InvalidInputError(f"samples must be rows of at least 2 finite positive values, "
                                f"got shape {samples.shape}")
    if (samples.min(axis=1) == samples.max(axis=1)).any():
        raise InvalidInputError("a row of samples has all values equal: its modulus is "
                                "undefined")
    if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 1:
        raise InvalidInputError(f"iterations must be an integer >= 1, got {iterations!r}")
    logs = np.log(samples)
    top = logs.max(axis=1, keepdims=True)
    z = logs - top  # <= 0
    mean_z = z.mean(axis=1)
    m = math.pi / (math.sqrt(6.0) * logs.std(axis=1))
    for _ in range(iterations):
        w = np.exp(m[:, None] * z)
        s0 = w.sum(axis=1)
        s1 = (w * z).sum(axis=1)
        s2 = (w * z * z).sum(axis=1)
        g = s1 / s0 - 1.0 / m - mean_z
        dg = (s2 * s0 - s1 * s1) / (s0 * s0) + 1.0 / (m * m)
        step = g / dg
        m = np.maximum(m - step, 0.5 * m)
        if np.all(np.abs(step) < 1e-13 * m):
            break
    w = np.exp(m[:, None] * z)
    sigma0 = np.exp(top[:, 0]) * w.mean(axis=1) ** (1.0 / m)
    return m, sigma0


@lru_cache(maxsize=64)
def _pivotal(n: int, replicates: int = 20000) -> tuple[np.ndarray, np.ndarray, float]:
    """Sorted samples of ``m_hat / m`` and ``m_hat ln(sigma0_hat / sigma0)`` for size n."""
    rng = np.random.default_rng(np.random.SeedSequence([20501, n]))
    m_hat, s_hat = mle_parameters(rng.weibull(1.0, (replicates, n)))
    ratio = np.sort(m_hat)
    shift = np.sort(m_hat * np.log(s_hat))
    return ratio, shift, float(1.0 / m_hat.mean())


def fit_mle(strengths, confidence: float = 0.90) -> MaximumLikelihoodFit:
    """Maximum likelihood, unbiased modulus and two-sided bounds (ASTM C1239 practice)."""
    sigma = _strengths(strengths)
    if not 0.0 < confidence < 1.0:
        raise InvalidInputError(f"confidence must lie in (0, 1), got {confidence}")
    m_values, s_values = mle_parameters(sigma[None, :])
    m, sigma0 = float(m_values[0]), float(s_values[0])
    ratio, shift, unbiasing = _pivotal(len(sigma))
    tail = 0.5 * (1.0 - confidence)
    r_low, r_high = np.quantile(ratio, [tail, 1.0 - tail])
    t_low, t_high = np.quantile(shift, [tail, 1.0 - tail])
    return MaximumLikelihoodFit(
        m=m, sigma0=sigma0, m_unbiased=m * unbiasing,
        m_bounds=(m / r_high, m / r_low),
        sigma0_bounds=(sigma0 * math.exp(-t_high / m), sigma0 * math.exp(-t_low / m)),
        confidence=confidence, n=len(sigma))
