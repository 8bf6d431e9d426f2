"""Fourier synthesis of star-shaped particle contours (seed 003, eqs 17-24).

The contour is the polar curve

    r(theta) = AF (1 + sum_{n=2}^{N} F_n sin(n theta + phi_n))            (eq 21)

with F_0 = 1, F_1 = 0, F_2, F_3 and F_16 from the target shape indices by the
regressions of eqs 22-24 and the other amplitudes from the decay laws of eqs 19-20.
The phases phi_n are uniform in [-pi, pi].
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidInputError
from .polygon import area_centroid, principal_angle

N_HARMONICS = 64
#: Area of a disc of 50 mm diameter (m^2): the paper's particle size (section 3.1).
DEFAULT_AREA = math.pi * 0.025**2

#: Domains of the regressions: eq 22 is monotone only for EI >= 0.18 (its vertex is at
#: EI = 0.177), eq 23 is positive and monotone for Rd < 1 (its roots are 1 and 1.857),
#: and eq 24 is linear; above Rg = 0.01 the printed tail makes r(theta) go negative.
EI_RANGE = (0.18, 1.0)
RD_RANGE = (0.0, 1.0)
RG_RANGE = (0.0, 0.01)
TAILS = ("printed", "continuous")


def _check_range(name: str, value: float, bounds: tuple[float, float]) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(f"{name} must be a number, got {value!r}")
    value = float(value)
    lo, hi = bounds
    if not (math.isfinite(value) and lo <= value <= hi):
        raise InvalidInputError(
            f"{name} = {value!r} is outside the domain of the regressions of seed 003 "
            f"(eqs 22-24): allowed {lo} <= {name} <= {hi}"
        )
    return value


def control_amplitudes(EI: float, Rd: float, Rg: float) -> tuple[float, float, float]:
    """Control amplitudes (F_2, F_3, F_16) from target indices, eqs 22-24.

    F_2 = -0.48 EI^2 + 0.17 EI + 0.33, F_3 = 0.14 Rd^2 - 0.40 Rd + 0.26 and
    F_16 = 90.8634 Rg + 0.0002.
    """
    EI = _check_range("EI", EI, EI_RANGE)
    Rd = _check_range("Rd", Rd, RD_RANGE)
    Rg = _check_range("Rg", Rg, RG_RANGE)
    f2 = -0.48 * EI**2 + 0.17 * EI + 0.33
    f3 = 0.14 * Rd**2 - 0.40 * Rd + 0.26
    f16 = 90.8634 * Rg + 0.0002
    return f2, f3, f16


def amplitudes_from_controls(
    f2: float, f3: float, f16: float, n_harmonics: int = N_HARMONICS, tail: str = "printed"
) -> np.ndarray:
    """Full amplitude spectrum F_0..F_N from the three control amplitudes.

    F_n = F_3 (3/n)^2 for 3 < n < 16 (eq 19, written without log2 so that F_3 = 0 is
    allowed). For 16 <= n <= N, ``tail="printed"`` is eq 20 as printed,
    F_n = F_16 (8/n)^2, so the amplitude at n = 16 is F_16/4; ``tail="continuous"``
    anchors at n/16, F_n = F_16 (16/n)^2.
    """
    n_harmonics = int(n_harmonics)
    if n_harmonics < 16:
        raise InvalidInputError(f"n_harmonics = {n_harmonics}: at least 16 are needed (eqs 19-20)")
    if tail not in TAILS:
        raise InvalidInputError(f"tail = {tail!r}: allowed {TAILS}")
    for name, value in (("F2", f2), ("F3", f3), ("F16", f16)):
        if not (math.isfinite(value) and value >= 0.0):
            raise InvalidInputError(
                f"{name} = {value!r}: control amplitudes must be finite and >= 0")
    n = np.arange(n_harmonics + 1, dtype=np.float64)
    F = np.zeros(n_harmonics + 1)
    F[0] = 1.0
    F[2] = f2
    F[3] = f3
    mid = slice(4, 16)
    F[mid] = f3 * (3.0 / n[mid]) ** 2
    anchor = 8.0 if tail == "printed" else 16.0
    F[16:] = f16 * (anchor / n[16:]) ** 2
    return F


def spectrum(
    EI: float, Rd: float, Rg: float, n_harmonics: int = N_HARMONICS, tail: str = "printed"
) -> np.ndarray:
    """Fourier amplitudes F_0..F_N for target indices (eqs 19-24).

    Returns an array ``F`` of length ``n_harmonics + 1`` with ``F[n]`` the amplitude of
    harmonic n; ``F[0] = 1`` and ``F[1] = 0`` (eq 21).
    """
    return amplitudes_from_controls(*control_amplitudes(EI, Rd, Rg), n_harmonics, tail)


def random_phases(seed_or_rng, n_harmonics: int) -> np.ndarray:
    """Phases phi_0..phi_N: uniform in [-pi, pi], phi_0 = pi/2 so that f_0 = 1 (eq 21)."""
    try:
        rng = np.random.default_rng(seed_or_rng)
    except (TypeError, ValueError) as error:
        raise InvalidInputError(f"seed must be an integer >= 0, a numpy Generator or a "
                                f"SeedSequence, got {seed_or_rng!r} ({error})") from None
    phases = rng.uniform(-np.pi, np.pi, n_harmonics + 1)
    phases[0] = 0.5 * np.pi
    return phases


def synthesize(
    amplitudes,
    seed_or_rng,
    n_points: int = 2048,
    area: float = DEFAULT_AREA,
) -> np.ndarray:
    """Contour of eq 21 for given amplitudes and random phases.

    The polar curve r(theta) = 1 + sum_n F_n sin(n theta + phi_n) is sampled at
    ``n_points`` equal angles, recentred on its polygon centroid, rotated so that its
    major principal axis of inertia lies along x (the minimum-potential-energy
    orientation of section 3.2) and scaled to ``area`` (the amplification factor AF).

    Parameters
    ----------
    amplitudes : array_like
        F_0..F_N, e.g. from :func:`spectrum`.
    seed_or_rng : int, numpy.random.Generator or SeedSequence
        Source of the phases, uniform in [-pi, pi].
    n_points : int
        Number of contour points (at least 8 per wavelength of harmonic N).
    area : float
        Area of the particle in m^2; the default is a 50 mm area-equivalent diameter.

    Returns
    -------
    numpy.ndarray
        (n_points, 2) float64, counter-clockwise, centroid at the origin.
    """
    F = np.asarray(amplitudes, dtype=np.float64)
    if F.ndim != 1 or F.size < 3 or not np.all(np.isfinite(F)) or np.any(F < 0):
        raise InvalidInputError("amplitudes must be a 1D array of finite non-negative F_0..F_N")
    n_harm = F.size - 1
    n_points = int(n_points)
    if n_points < 8 * n_harm:
        raise InvalidInputError(
            f"n_points = {n_points}: need at least 8 per wavelength, >= {8 * n_harm}")
    area = float(area)
    if not (math.isfinite(area) and area > 0):
        raise InvalidInputError(f"area = {area!r}: must be finite and > 0")
    phases = random_phases(seed_or_rng, n_harm)
    return _polar_contour(F, phases, n_points, area)


def _polar_contour(F: np.ndarray, phases: np.ndarray, n_points: int, area: float) -> np.ndarray:
    theta = np.linspace(0.0, 2.0 * np.pi, n_points, endpoint=False)
    n = np.arange(2, F.size)
    r = F[0] + np.sin(np.outer(theta, n) + phases[n]) @ F[n]
    if r.min() <= 0.0:
        raise InvalidInputError(
            f"the amplitudes give r(theta) <= 0 (min {r.min():.3g}): the contour is not "
            "star-shaped; lower F_2, F_3 or F_16"
        )
    contour = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    a, c = area_centroid(contour)
    contour -= c
    angle = principal_angle(contour)
    cos_a, sin_a = math.cos(-angle), math.sin(-angle)
    contour = contour @ np.array([[cos_a, sin_a], [-sin_a, cos_a]])
    contour *= math.sqrt(area / a)
    # The principal rotation leaves the start point anywhere; start at the +x axis so
    # that the output does not depend on the phase of the first sample.
    start = int(np.argmin(np.abs(np.arctan2(contour[:, 1], contour[:, 0]))))
    return np.ascontiguousarray(np.roll(contour, -start, axis=0))
