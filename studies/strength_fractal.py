"""The linear relation of fractal dimension to crushing strength (seed 003 section 4.4).

``F_D = a sigma_f + b`` by least squares over the particles (the paper: a = -0.049 per
MPa, b = 1.952, R^2 = 0.99, fig 15), for the intact particle's F_D and for the broken
one's; with a bootstrap interval of the slope so that "F_D falls as strength rises" can be
held only where the interval excludes zero.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from fdem.errors import InvalidInputError

from .bootstrap import as_numbers, check_bootstrap, percentile_interval

__all__ = ["FractalRelation", "fractal_strength_relation"]


class FractalRelation(NamedTuple):
    slope: float          # per unit of strength (per Pa if strengths are in Pa)
    intercept: float
    r2: float
    n: int
    slope_interval: tuple[float, float]  # bootstrap interval at ``confidence``
    confidence: float


def fractal_strength_relation(strengths, dimensions, confidence: float = 0.90,
                              resamples: int = 2000, seed: int = 0) -> FractalRelation:
    """Least-squares line ``F_D = slope sigma + intercept`` and its R^2.

    Pairs with a non-finite value are left out; at least 3 are needed. The slope interval
    is the percentile bootstrap over particles (``resamples`` draws, ``seed``).
    """
    check_bootstrap(confidence, resamples)
    sigma, fd = as_numbers("strengths and dimensions", strengths, dimensions)
    if sigma.shape != fd.shape:
        raise InvalidInputError(f"strengths and dimensions differ in length ({sigma.size} and "
                         f"{fd.size})")
    keep = np.isfinite(sigma) & np.isfinite(fd)
    sigma, fd = sigma[keep], fd[keep]
    if len(sigma) < 3:
        raise InvalidInputError(
            f"a line needs at least 3 particles with both values, got {len(sigma)}")
    if np.ptp(sigma) == 0:
        raise InvalidInputError("all strengths are equal: the slope is undefined")
    slope, intercept = np.polyfit(sigma, fd, 1)
    residual = fd - (slope * sigma + intercept)
    total = ((fd - fd.mean()) ** 2).sum()
    r2 = 1.0 - (residual**2).sum() / total if total > 0 else 1.0
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, len(sigma), (resamples, len(sigma)))
    x, y = sigma[draws], fd[draws]
    xm, ym = x.mean(axis=1, keepdims=True), y.mean(axis=1, keepdims=True)
    sxx = ((x - xm) ** 2).sum(axis=1)
    slopes = np.where(sxx > 0, ((x - xm) * (y - ym)).sum(axis=1) / np.where(sxx > 0, sxx, 1),
                      np.nan)
    return FractalRelation(float(slope), float(intercept), float(r2), int(len(sigma)),
                           percentile_interval(slopes, confidence, ignore_nan=True),
                           confidence)
