"""Weibull statistics of crushing strengths (seed 003 eqs 27-29).

``P_s(sigma) = exp(-(sigma / sigma0)^m)`` (eq 27); the paper's estimate sorts the N
strengths ascending, gives the i-th (1-based) the survival probability
``P_s,i = 1 - i / (N + 1)`` (eq 29) and fits the straight line
``ln ln(1 / P_s) = m ln sigma - m ln sigma0`` (eq 28) by least squares.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["WeibullFit", "fit_rank_regression", "survival_probabilities"]


class WeibullFit(NamedTuple):
    m: float  # Weibull modulus
    sigma0: float  # strength at a survival probability of 1/e
    r2: float  # coefficient of determination of the eq 28 line


def _strengths(values) -> np.ndarray:
    try:
        strengths = np.asarray(values, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ValueError("strengths must be numbers") from None
    if len(strengths) < 3:
        raise ValueError(f"a Weibull fit needs at least 3 strengths, got {len(strengths)}")
    if not np.all(np.isfinite(strengths)):
        raise ValueError("strengths must be finite (a particle without a peak has no strength)")
    if np.any(strengths <= 0):
        raise ValueError("strengths must be positive")
    if np.all(strengths == strengths[0]):
        raise ValueError("all strengths are equal: the Weibull modulus is undefined")
    return np.sort(strengths)


def survival_probabilities(n: int) -> np.ndarray:
    """``P_s,i = 1 - i / (N + 1)`` for the ascending ranks ``i = 1..N`` (eq 29)."""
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
