"""Rank-regression Weibull fit (eqs 27-29) on exact-quantile samples and bad input."""

import numpy as np
import pytest

from studies.weibull import fit_rank_regression, survival_probabilities


@pytest.mark.parametrize("m, sigma0, n", [(4.4, 2.8e6, 20), (7.4, 3.3e6, 10), (2.0, 1.0, 3)])
def test_exact_quantile_samples_are_recovered(m, sigma0, n):
    """sigma_i = sigma0 (-ln P_s,i)^(1/m) with eq 29's P_s,i lies exactly on eq 28's line."""
    sample = sigma0 * (-np.log(survival_probabilities(n))) ** (1.0 / m)
    rng = np.random.default_rng(0)
    fit = fit_rank_regression(rng.permutation(sample))
    assert fit.m == pytest.approx(m, rel=1e-10)
    assert fit.sigma0 == pytest.approx(sigma0, rel=1e-10)
    assert fit.r2 == pytest.approx(1.0, abs=1e-12)


def test_noisy_sample_has_r2_below_one():
    rng = np.random.default_rng(1)
    fit = fit_rank_regression(2e6 * rng.weibull(5.0, 30))
    assert 0.8 < fit.r2 < 1.0 and 2.0 < fit.m < 10.0


@pytest.mark.parametrize("values, message", [
    ([1.0, 2.0], "at least 3"),
    ([1.0, np.nan, 2.0], "finite"),
    ([1.0, -2.0, 3.0], "positive"),
    ([2.0, 2.0, 2.0], "equal"),
])
def test_bad_input_is_refused(values, message):
    with pytest.raises(ValueError, match=message):
        fit_rank_regression(values)
