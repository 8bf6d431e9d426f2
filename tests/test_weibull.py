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


def test_mle_equals_scipy_with_location_zero():
    from scipy.stats import weibull_min

    from studies.weibull import mle_parameters

    rng = np.random.default_rng(5)
    sample = 3e6 * rng.weibull(4.5, 20)
    m, sigma0 = mle_parameters(sample)
    shape, _, scale = weibull_min.fit(sample, floc=0)
    assert m[0] == pytest.approx(shape, rel=1e-6)
    assert sigma0[0] == pytest.approx(scale, rel=1e-6)


def test_unbiasing_factor_matches_the_standards():
    from studies.weibull import _pivotal

    # ASTM C1239 / ISO 20501 unbiasing factors (REFERENCE.md): 0.855, 0.93, 0.953
    for n, expected in ((10, 0.855), (20, 0.93), (30, 0.953)):
        assert _pivotal(n)[2] == pytest.approx(expected, abs=0.006)


def test_ninety_percent_bounds_cover_the_true_modulus():
    """1000 simulated samples of N = 20: the 90 % bounds contain the true m and sigma0 in
    85-95 % of them (the pivotal quantiles come from another seed, cached once)."""
    from studies.weibull import fit_mle

    rng = np.random.default_rng(2026)
    m_true, s_true = 5.0, 2.0e6
    hits_m = hits_s = 0
    unbiased = []
    for _ in range(1000):
        fit = fit_mle(s_true * rng.weibull(m_true, 20), confidence=0.90)
        hits_m += fit.m_bounds[0] <= m_true <= fit.m_bounds[1]
        hits_s += fit.sigma0_bounds[0] <= s_true <= fit.sigma0_bounds[1]
        unbiased.append(fit.m_unbiased)
    assert 0.85 <= hits_m / 1000 <= 0.95
    assert 0.85 <= hits_s / 1000 <= 0.95
    assert np.mean(unbiased) == pytest.approx(m_true, rel=0.03)


def test_mle_refuses_bad_input():
    from studies.weibull import fit_mle

    with pytest.raises(ValueError, match="at least 3"):
        fit_mle([1.0, 2.0])
    with pytest.raises(ValueError, match="confidence"):
        fit_mle([1.0, 2.0, 3.0], confidence=1.5)
