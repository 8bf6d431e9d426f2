"""Shape indices of a closed contour: elongation, roundness, roughness (seed 003, eqs 12-14).

Definitions implemented (the choice matters: it decides which targets of Table 2 the
Fourier generator can reach, see ``REFERENCE.md``):

EI (eq 12)
    L_minor / L_major with L_minor the minimum and L_major the maximum Feret
    (caliper) diameter. A circle gives 1, an ellipse its axis ratio, a square 0.707,
    an equilateral triangle 0.866. Both Feret diameters move by at most twice the
    distance the outline moves, so EI is a continuous function of the shape; the side
    ratio of the minimum-area bounding rectangle, which follows eq 22 more closely
    (targets 0.6 / 0.75 / 0.9 measure 0.667 / 0.751 / 0.889 at the regression
    amplitudes against 0.660 / 0.730 / 0.836 here), jumps when two rectangle
    orientations have nearly equal areas: meshing a particle at 1 mm changed it by up
    to 14 %. The inverse Monte Carlo loop corrects the regression bias either way.

Radial signal
    Eqs 13-14 are written on the radius r_theta about the centre O. The contour is
    sampled at M = 1024 equal polar angles about its area centroid, where each ray
    meets the contour exactly (not by interpolating r). This needs a contour that is
    star-shaped about its centroid (every ray from it crosses the outline once): every
    Fourier particle, every convex contour and their mesh boundaries are. Other
    contours raise ``ValueError``: an arc-length parametrisation was tried and gives a
    different index (Rd 0.17 instead of 0.70 on the same rough particle), not eq 13.

Rg (eq 14)
    RMS(r - r') / mean(r). The paper does not say what the outline r' is, and the choice
    decides what a roughness target looks like; it is a named reading
    (:data:`ROUGHNESS_READINGS`, default :data:`ROUGHNESS_READING`):

    ``"moving_average"``
        r' the 5-point circular moving average of the M samples (a window of 5/1024 of
        the outline). Its transfer function for harmonic n is
        H_n = (1 + 2 cos(2 pi n/M) + 2 cos(4 pi n/M)) / 5, so a ripple a R sin(n theta)
        on a circle of radius R gives Rg = a (1 - H_n) / sqrt(2). Under this light
        smoothing the regression F_16 = 90.86 Rg (eq 24) is nearly right for the printed
        tail of eq 20 (measured F_16 / Rg about 80-85), probably what the paper
        computed; Table 2's targets then make gear-like outlines (the n >= 16 band's
        RMS is 1.8 mm on a 50 mm particle at Rg 0.002).
    ``"lowpass"``
        r' the outline of the polar harmonics n <= 15 (the one Rd is measured on), so
        Rg is the RMS of the n >= 16 band of eq 20, the paper's own split of the
        spectrum; a ripple a R sin(n theta), n >= 16, gives Rg = a / sqrt(2). Eq 24 then
        overshoots about 39 times, and the library generator corrects F_16
        multiplicatively (:mod:`shapes.library`).

Rd (eq 13)
    On the low-pass outline (polar harmonics n <= 15, i.e. without the roughness band
    of eq 20, because asperities would otherwise count as corners): corners are the
    maximal arcs on which the curvature radius is positive and smaller than R_max,
    the radius of the largest inscribed circle (Wadell's definition). The radius of a
    corner is its arc length over its turning angle, R_i = L_i / int kappa ds, exact
    for circular arcs. Rd = mean(R_i) / R_max; a contour with no such arc (a circle)
    has Rd = 1 by convention.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path
from scipy.spatial import ConvexHull, Voronoi, cKDTree

from .errors import InvalidInputError
from .polygon import area_centroid, normalized_contour

#: Samples of the radial signal (eq 14: N_R).
N_SAMPLES = 1024
#: Width of the circular moving average that defines r' for Rg.
RG_WINDOW = 5
#: Highest polar harmonic kept in the outline on which corners are found (and, under the
#: "lowpass" roughness reading, in the outline r' of eq 14).
RD_HARMONICS = 15
#: The readings of the outline r' of eq 14 (module docstring).
ROUGHNESS_READINGS = {
    "moving_average": f"r' the {RG_WINDOW}-point circular moving average of r "
                      f"({N_SAMPLES} angles)",
    "lowpass": f"r' the outline of the polar harmonics n <= {RD_HARMONICS}",
}
#: The reading of :func:`measure`, :func:`shapes.generate_library` and the command line
#: when none is given.
ROUGHNESS_READING = "moving_average"


@dataclass(frozen=True)
class Indices:
    """Shape indices of one contour: elongation EI, roundness Rd, roughness Rg."""

    EI: float
    Rd: float
    Rg: float

    def as_array(self) -> np.ndarray:
        return np.array([self.EI, self.Rd, self.Rg])


def elongation(contour: np.ndarray) -> float:
    """EI = minimum Feret diameter / maximum Feret diameter (eq 12).

    Both come from the convex hull: the maximum is the largest vertex distance, the
    minimum the smallest width over the directions normal to hull edges (a minimum
    width is always attained with one side of the caliper flush with a hull edge).
    """
    hull = contour[ConvexHull(contour).vertices]
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.column_stack([-edges[:, 1], edges[:, 0]])
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    width = np.ptp(hull @ normals.T, axis=0).min()
    length = np.sqrt(((hull[:, None, :] - hull[None, :, :]) ** 2).sum(axis=2).max())
    return float(width / length)


@dataclass(frozen=True)
class RadialSignal:
    """The contour as M samples r(theta) about its centroid at equal angles theta."""

    centre: np.ndarray
    theta: np.ndarray
    r: np.ndarray


def radial_signal(contour: np.ndarray, n_samples: int = N_SAMPLES) -> RadialSignal:
    """Sample r(theta) about the centroid at ``n_samples`` equal polar angles.

    Raises ``ValueError`` if the contour is not star-shaped about its centroid.
    """
    _, centre = area_centroid(contour)
    d = contour - centre
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    ang = np.append(ang, ang[0] + 2 * np.pi)
    if not (np.all(np.diff(ang) > 0.0) and abs(ang[-2] - ang[0]) < 2 * np.pi):
        raise InvalidInputError(
            "the contour is not star-shaped about its centroid (a ray from the centroid "
            "crosses it more than once): Rd and Rg (eqs 13-14) are defined on the polar "
            "radius r(theta), which needs a star-shaped contour"
        )
    closed = np.vstack([contour, contour[:1]])
    phi = ang[0] + np.linspace(0.0, 2 * np.pi, n_samples, endpoint=False)
    j = np.clip(np.searchsorted(ang, phi, side="right") - 1, 0, len(contour) - 1)
    p0 = closed[j] - centre
    e = closed[j + 1] - closed[j]
    dirs = np.column_stack([np.cos(phi), np.sin(phi)])
    # the ray centre + r dirs meets the segment p0 + t e where cross(dirs, p0 + t e) = 0
    cross_de = dirs[:, 0] * e[:, 1] - dirs[:, 1] * e[:, 0]
    cross_dp = dirs[:, 0] * p0[:, 1] - dirs[:, 1] * p0[:, 0]
    t = -cross_dp / cross_de
    r = np.linalg.norm(p0 + t[:, None] * e, axis=1)
    return RadialSignal(centre=centre, theta=phi, r=r)


def check_reading(reading) -> str:
    """``reading`` if it names a roughness reading, else :class:`InvalidInputError`."""
    if not isinstance(reading, str) or reading not in ROUGHNESS_READINGS:
        raise InvalidInputError(f"roughness reading {reading!r} is not one of "
                                f"{sorted(ROUGHNESS_READINGS)} (shapes.ROUGHNESS_READINGS)")
    return reading


def reference_outline(signal: RadialSignal, reading: str = ROUGHNESS_READING) -> np.ndarray:
    """The outline r'(theta) of eq 14 under ``reading``, at the signal's angles."""
    r = signal.r
    if check_reading(reading) == "lowpass":
        k = np.fft.fftfreq(r.size, d=1.0 / r.size)
        spec = np.fft.fft(r)
        spec[np.abs(k) > RD_HARMONICS] = 0.0
        return np.fft.ifft(spec).real
    half = RG_WINDOW // 2
    return sum(np.roll(r, k) for k in range(-half, half + 1)) / RG_WINDOW


def roughness(signal: RadialSignal, reading: str = ROUGHNESS_READING) -> float:
    """Rg = sqrt(mean((r - r')^2)) / mean(r) (eq 14), r' of :func:`reference_outline`."""
    r = signal.r
    return float(np.sqrt(np.mean((r - reference_outline(signal, reading)) ** 2)) / r.mean())


def _lowpass_outline(signal: RadialSignal, n_keep: int):
    """Points, curvature and arc-length weights of the outline without harmonics > n_keep.

    r, r' and r'' of the band-limited r(theta) are exact spectral derivatives, and the
    curvature of a polar curve is (r^2 + 2 r'^2 - r r'') / (r^2 + r'^2)^(3/2).
    """
    m = signal.r.size
    k = np.fft.fftfreq(m, d=1.0 / m)
    spec = np.fft.fft(signal.r)
    spec[np.abs(k) > n_keep] = 0.0
    r = np.fft.ifft(spec).real
    r1 = np.fft.ifft(1j * k * spec).real
    r2 = np.fft.ifft(-(k**2) * spec).real
    theta = signal.theta
    pts = signal.centre + np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    speed = np.sqrt(r**2 + r1**2)
    kappa = (r**2 + 2 * r1**2 - r * r2) / speed**3
    ds = speed * (2 * np.pi / m)
    return pts, kappa, ds


def inscribed_radius(points: np.ndarray) -> float:
    """Radius of the largest circle inside a densely sampled closed outline.

    The centre of the largest inscribed circle is a vertex of the Voronoi diagram of the
    boundary samples (the medial axis); the radius is its distance to the nearest
    sample, an overestimate by at most h^2 / (8 R) for sample spacing h (relative
    error below 1e-4 for 512 samples of a smooth outline).
    """
    vor = Voronoi(points)
    v = vor.vertices
    inside = Path(points).contains_points(v)
    if not np.any(inside):
        raise InvalidInputError("no interior medial point found: the outline is degenerate")
    dist, _ = cKDTree(points).query(v[inside])
    return float(dist.max())


def roundness(signal: RadialSignal, n_keep: int = RD_HARMONICS) -> float:
    """Rd = sum(R_i) / (N_C R_max) over corners of the low-pass outline (eq 13)."""
    pts, kappa, ds = _lowpass_outline(signal, n_keep)
    # every second sample of the smooth outline is enough for R_max and 4x cheaper
    r_max = inscribed_radius(pts[::2])
    corner = kappa * r_max > 1.0 + 1e-6
    if not np.any(corner):
        return 1.0
    if np.all(corner):
        # a convex outline tighter than its inscribed circle everywhere is one corner
        return float(ds.sum() / (kappa * ds).sum() / r_max)
    # rotate so that index 0 is not a corner: runs then never wrap around
    shift = int(np.argmin(corner))
    corner = np.roll(corner, -shift)
    kappa = np.roll(kappa, -shift)
    ds = np.roll(ds, -shift)
    edges = np.diff(corner.astype(np.int8), append=np.int8(0))
    starts = np.nonzero(edges == 1)[0] + 1
    ends = np.nonzero(edges == -1)[0] + 1
    csum_ds = np.concatenate([[0.0], np.cumsum(ds)])
    csum_t = np.concatenate([[0.0], np.cumsum(kappa * ds)])
    length = csum_ds[ends] - csum_ds[starts]
    turning = csum_t[ends] - csum_t[starts]
    radii = length / turning
    return float(radii.mean() / r_max)


def measure(contour, reading: str = ROUGHNESS_READING) -> Indices:
    """Elongation, roundness and roughness of a closed simple contour (eqs 12-14).

    See the module docstring for the exact definitions; ``reading`` names the outline r'
    of eq 14 (:data:`ROUGHNESS_READINGS`). The contour is an (n, 2) array in any unit,
    either orientation, closed implicitly.
    """
    return measure_valid(normalized_contour(contour), check_reading(reading))


def measure_valid(contour: np.ndarray, reading: str = ROUGHNESS_READING) -> Indices:
    """:func:`measure` without validation, for contours already known to be simple."""
    # the indices are dimensionless: work on a centred unit-size copy so that far-off
    # or tiny coordinates do not cost precision in the centroid, Voronoi and inside tests
    contour = contour - contour.mean(axis=0)
    contour = contour / np.abs(contour).max()
    signal = radial_signal(contour)
    return Indices(EI=elongation(contour), Rd=roundness(signal),
                   Rg=roughness(signal, reading))
