import math

import numpy as np
import pytest

import shapes
from shapes.polygon import area_centroid, second_moments


def test_spectrum_follows_eqs_19_to_24():
    F = shapes.spectrum(0.75, 0.7, 0.002)
    assert F.shape == (65,)
    assert F[0] == 1.0 and F[1] == 0.0
    assert F[2] == pytest.approx(-0.48 * 0.75**2 + 0.17 * 0.75 + 0.33, rel=1e-15)
    f3 = 0.14 * 0.7**2 - 0.40 * 0.7 + 0.26
    assert F[3] == pytest.approx(f3, rel=1e-15)
    # eq 19: 2^(-2 log2(n/3) + log2 F3) = F3 (3/n)^2
    for n in range(4, 16):
        assert F[n] == pytest.approx(2 ** (-2 * math.log2(n / 3) + math.log2(f3)), rel=1e-12)
    f16 = 90.8634 * 0.002 + 0.0002
    # eq 20 as printed anchors at n/8: F_16 = F16 / 4
    for n in range(16, 65):
        assert F[n] == pytest.approx(2 ** (-2 * math.log2(n / 8) + math.log2(f16)), rel=1e-12)
    assert F[16] == pytest.approx(f16 / 4)
    G = shapes.spectrum(0.75, 0.7, 0.002, tail="continuous")
    assert G[16] == pytest.approx(f16)
    np.testing.assert_array_equal(G[:16], F[:16])


def test_rd_one_gives_zero_f3_without_log_of_zero():
    F = shapes.spectrum(0.75, 1.0, 0.002)
    assert np.all(F[3:16] == 0.0)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0.1, 0.7, 0.002), "EI"),
        ((1.2, 0.7, 0.002), "EI"),
        ((0.75, -0.1, 0.002), "Rd"),
        ((0.75, 1.5, 0.002), "Rd"),
        ((0.75, 0.7, -1e-3), "Rg"),
        ((0.75, 0.7, 0.5), "Rg"),
        ((float("nan"), 0.7, 0.002), "EI"),
    ],
)
def test_targets_outside_domain_name_the_allowed_range(args, match):
    with pytest.raises(ValueError, match=rf"{match}.*allowed"):
        shapes.spectrum(*args)


def test_synthesized_contour_is_normalised():
    F = shapes.spectrum(0.6, 0.5, 0.003)
    c = shapes.synthesize(F, 7)
    assert c.shape == (2048, 2) and c.dtype == np.float64 and c.flags.c_contiguous
    area, centroid = area_centroid(c)
    assert area == pytest.approx(shapes.DEFAULT_AREA, rel=1e-12)  # counter-clockwise: > 0
    assert np.abs(centroid).max() < 1e-12 * math.sqrt(area)
    sxx, syy, sxy = second_moments(c)
    assert abs(sxy) < 1e-10 * sxx
    assert sxx > syy  # major principal axis along x


def test_unscaled_area_matches_closed_form():
    # area of r = 1 + sum F_n sin(n theta + phi_n) is pi (1 + sum F_n^2 / 2)
    F = shapes.spectrum(0.75, 0.7, 0.002)
    rng = np.random.default_rng(3)
    phases = rng.uniform(-np.pi, np.pi, F.size)
    theta = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    n = np.arange(2, F.size)
    r = 1 + np.sin(np.outer(theta, n) + phases[n]) @ F[n]
    a, _ = area_centroid(np.column_stack([r * np.cos(theta), r * np.sin(theta)]))
    assert a == pytest.approx(np.pi * (1 + 0.5 * (F[2:] ** 2).sum()), rel=1e-6)


def test_same_seed_same_contour_and_generators_accepted():
    F = shapes.spectrum(0.75, 0.7, 0.002)
    a = shapes.synthesize(F, 11)
    np.testing.assert_array_equal(a, shapes.synthesize(F, 11))
    np.testing.assert_array_equal(a, shapes.synthesize(F, np.random.default_rng(11)))
    assert not np.array_equal(a, shapes.synthesize(F, 12))


def test_synthesize_rejects_non_star_shaped_and_bad_arguments():
    F = np.zeros(65)
    F[0] = 1.0
    F[2] = 1.5  # r(theta) = 1 + 1.5 sin(...) goes negative
    with pytest.raises(ValueError, match="star-shaped"):
        shapes.synthesize(F, 0)
    with pytest.raises(ValueError, match="n_points"):
        shapes.synthesize(shapes.spectrum(0.75, 0.7, 0.002), 0, n_points=100)
    with pytest.raises(ValueError, match="area"):
        shapes.synthesize(shapes.spectrum(0.75, 0.7, 0.002), 0, area=-1.0)
    with pytest.raises(ValueError, match="tail"):
        shapes.spectrum(0.75, 0.7, 0.002, tail="other")
