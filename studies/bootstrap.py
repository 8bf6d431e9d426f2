"""Percentile-bootstrap pieces shared by the report (:mod:`studies.report`) and the
F_D-strength line (:mod:`studies.strength_fractal`): the checks of their inputs and the interval
read off the resampled statistic (Efron & Tibshirani 1993, ch. 13)."""

from __future__ import annotations

import numpy as np

from fdem.errors import InvalidInputError


def check_bootstrap(confidence, resamples) -> None:
    """Refuse a confidence outside (0, 1) or fewer than 100 bootstrap resamples."""
    if isinstance(confidence, bool) or not isinstance(confidence, int | float) or not (
            0.0 < confidence < 1.0):
        raise InvalidInputError(f"confidence must lie in (0, 1), got {confidence!r}")
    if isinstance(resamples, bool) or not isinstance(resamples, int) or resamples < 100:
        raise InvalidInputError(f"resamples must be an integer >= 100, got {resamples!r}")


def as_numbers(names: str, *values) -> tuple[np.ndarray, ...]:
    """Each of ``values`` as a flat float64 array; :class:`InvalidInputError` saying that
    ``names`` must be numbers if one is not."""
    try:
        return tuple(np.asarray(v, dtype=np.float64).ravel() for v in values)
    except (TypeError, ValueError) as error:
        raise InvalidInputError(f"{names} must be numbers: {error}") from None


def percentile_interval(statistics, confidence: float,
                        ignore_nan: bool = False) -> tuple[float, float]:
    """The central ``confidence`` interval of the resampled ``statistics`` (percentiles
    (1 - confidence) / 2 and (1 + confidence) / 2); NaN draws left out if ``ignore_nan``."""
    tail = 50 * (1 - confidence)
    percentile = np.nanpercentile if ignore_nan else np.percentile
    low, high = percentile(statistics, [tail, 100 - tail])
    return float(low), float(high)
