"""The roughness reading (the outline r' of eq 14) as a named option of ``shapes``."""

import numpy as np
import pytest

import shapes
from shapes.indices import N_SAMPLES, RG_WINDOW

THETA = np.linspace(0.0, 2.0 * np.pi, 4096, endpoint=False)


def _rippled(n, a=0.002):
    return np.column_stack([np.cos(THETA), np.sin(THETA)]) * (1 + a * np.sin(n * THETA))[:, None]


@pytest.mark.parametrize("n", [16, 20, 40, 64])
def test_a_ripple_of_the_roughness_band_reads_its_rms_under_the_lowpass_reading(n):
    """r' the n <= 15 outline: a ripple a sin(n theta), n >= 16, on a unit circle is
    wholly roughness, Rg = a / sqrt(2); the moving average keeps (1 - H_n) of it."""
    a = 0.002
    c = _rippled(n, a)
    assert shapes.measure(c, reading="lowpass").Rg == pytest.approx(a / np.sqrt(2), rel=0.01)
    k = np.arange(-(RG_WINDOW // 2), RG_WINDOW // 2 + 1)
    h = np.cos(2 * np.pi * n * k / N_SAMPLES).mean()
    assert shapes.measure(c, reading="moving_average").Rg == pytest.approx(
        a * (1 - h) / np.sqrt(2), rel=0.02)
    assert shapes.measure(c).Rg == shapes.measure(c, reading=shapes.ROUGHNESS_READING).Rg


def test_a_ripple_below_the_band_is_not_roughness_under_the_lowpass_reading():
    c = _rippled(15, 0.01)
    assert shapes.measure(c, reading="lowpass").Rg < 1e-4 * 0.01
    # EI and Rd do not depend on the reading
    a, b = shapes.measure(c, reading="lowpass"), shapes.measure(c, reading="moving_average")
    assert (a.EI, a.Rd) == (b.EI, b.Rd)


@pytest.mark.parametrize("reading", [None, "lowpas", 3])
def test_an_unknown_reading_is_refused_with_the_allowed_ones(reading):
    with pytest.raises(shapes.InvalidInputError, match="lowpass.*moving_average"):
        shapes.measure(_rippled(20), reading=reading)
    with pytest.raises(shapes.InvalidInputError, match="lowpass.*moving_average"):
        shapes.generate_library(0.75, 0.7, 0.002, 1, reading=reading)


@pytest.mark.parametrize("group", shapes.TABLE2_GROUPS[::2], ids=lambda g: g.name)
def test_the_lowpass_reading_hits_table2_targets_with_a_multiplicative_f16(group, tmp_path):
    """Eq 24 overshoots about 39 times under the lowpass reading; the multiplicative
    correction of F_16 finds the amplitude in a few attempts (the additive one would
    contract by 1 - 1/39 per step), and every index lies within eq 25's tolerance."""
    lib = shapes.generate_library(group.EI, group.Rd, group.Rg, 3, seed=4, reading="lowpass",
                                  max_attempts=60)
    assert lib.reading == "lowpass"
    assert np.all(lib.relative_errors <= 0.05)
    ratio = lib.controls[:, 2] / group.Rg
    assert np.all((1.5 < ratio) & (ratio < 4.0)), ratio  # eq 24: 90.86
    assert lib.attempts.sum() <= 10 * len(lib)
    # the reading is stored and the particles re-measure to the stored indices
    loaded = shapes.load_library(lib.save(tmp_path / "lib.npz"))
    assert loaded.reading == "lowpass"
    again = np.array([shapes.measure(c, reading=loaded.reading).as_array()
                      for c in loaded.contours])
    np.testing.assert_allclose(again, loaded.measured, rtol=1e-9)


def test_the_moving_average_reading_is_the_default_and_unchanged():
    """The default library is the one written before readings were named, bit for bit
    (its phases, controls and corrections do not depend on the option)."""
    a = shapes.generate_library(0.75, 0.7, 0.002, 2, seed=3)
    b = shapes.generate_library(0.75, 0.7, 0.002, 2, seed=3, reading="moving_average")
    assert a.reading == b.reading == "moving_average"
    np.testing.assert_array_equal(a.contours, b.contours)
    # a library whose metadata predates the option reads as the moving average
    old = shapes.ParticleLibrary(a.targets, a.contours, a.controls, a.phase_seeds, a.measured,
                                 a.fractal_dimension, a.attempts, parameters={})
    assert old.reading == "moving_average"


def test_the_lowpass_reading_makes_a_continuous_spectrum_and_a_smoother_outline():
    """At Rg 0.002 the n >= 16 band's RMS on a 50 mm particle: 1.8 mm under the moving
    average, under 0.1 mm under the lowpass reading; F_16 / F_15 well above 10 against
    about 1."""
    rms = {}
    for reading in ("moving_average", "lowpass"):
        lib = shapes.generate_library(0.75, 0.7, 0.002, 2, seed=5, reading=reading)
        f = shapes.amplitudes_from_controls(*lib.controls[0])
        rms[reading] = shapes.measure(lib.contours[0], reading="lowpass").Rg * 25e-3
        ratio = f[16] / f[15]
        assert (ratio > 10) if reading == "moving_average" else (0.2 < ratio < 2), ratio
    assert rms["moving_average"] > 1e-3 and rms["lowpass"] < 1e-4
