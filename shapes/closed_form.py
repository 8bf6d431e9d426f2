"""Particles of closed form, for verification: an ellipse, a rounded and a sharp triangle,
a rippled disc, each centred on its area centroid at a given area-equivalent diameter."""

from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import InvalidInputError
from .indices import N_SAMPLES, measure
from .polygon import scaled_to_diameter

__all__ = ["ellipse", "rippled_disc", "rounded_triangle", "sharp_triangle"]


def _length(name: str, value) -> None:
    if (isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not (math.isfinite(value) and value > 0)):
        raise InvalidInputError(f"{name} must be a positive finite length (m), got {value!r}")


def _fraction(name: str, value) -> None:
    if (isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not 0.0 < value <= 1.0):
        raise InvalidInputError(f"{name} must lie in (0, 1], got {value!r}")


def _count(name: str, value, least: int) -> None:
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral)
            or not least <= value <= 1_000_000):
        raise InvalidInputError(f"{name} must be an integer from {least} to 1,000,000, got "
                                f"{value!r}")


def ellipse(diameter: float, elongation: float, n: int = 2048) -> np.ndarray:
    """Ellipse of axis ratio ``elongation`` (its EI, min over max Feret diameter), major
    axis along x (lying between the platens), area-equivalent ``diameter``."""
    _length("diameter", diameter)
    _fraction("elongation", elongation)
    _count("n", n, 8)
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return scaled_to_diameter(np.column_stack([np.cos(theta), elongation * np.sin(theta)]),
                               diameter)


def rounded_triangle(diameter: float, corner: float, n: int = 2048) -> np.ndarray:
    """Equilateral triangle, one side on the bottom platen, corners rounded to
    ``corner`` x its inscribed radius (a true Wadell roundness of ``corner``)."""
    _length("diameter", diameter)
    _fraction("corner", corner)
    _count("n", n, 24)
    inradius = 1.0
    radius = corner * inradius
    # corner arcs are centred on the lines to the vertices, ``inradius - radius`` in from
    # the sides; each spans the 120 degrees of the exterior angle
    centres = (2.0 * (inradius - radius)) * np.array(
        [[math.cos(a), math.sin(a)] for a in np.radians([90.0, 210.0, 330.0])])
    # the three straight sides and arcs are sampled in proportion to their lengths
    side = 2.0 * math.sqrt(3.0) * (inradius - radius)
    arc = radius * 2.0 * math.pi / 3.0
    per_arc = max(2, round(n * arc / (3 * (arc + side))))
    per_side = max(1, round(n * side / (3 * (arc + side))))
    points = []
    for k, centre in enumerate(centres):
        middle = math.radians(90.0 + 120.0 * k)
        angles = np.linspace(middle - math.pi / 3.0, middle + math.pi / 3.0, per_arc)
        points.append(centre + radius * np.column_stack([np.cos(angles), np.sin(angles)]))
        start = points[-1][-1]
        end_centre = centres[(k + 1) % 3]
        end_angle = middle + math.pi / 3.0
        end = end_centre + radius * np.array([math.cos(end_angle), math.sin(end_angle)])
        t = np.linspace(0.0, 1.0, per_side + 2)[1:-1, None]
        points.append(start + t * (end - start))
    return scaled_to_diameter(np.concatenate(points), diameter)


def sharp_triangle(diameter: float, apex_degrees: float = 30.0) -> np.ndarray:
    """Isosceles triangle standing on its base with a sharp apex of ``apex_degrees``
    that touches the top platen at a single node."""
    _length("diameter", diameter)
    if not (isinstance(apex_degrees, numbers.Real) and 0.0 < apex_degrees < 180.0):
        raise InvalidInputError(f"apex_degrees must lie in (0, 180), got {apex_degrees!r}")
    half = math.tan(math.radians(0.5 * apex_degrees))
    corners = np.array([[-half, 0.0], [half, 0.0], [0.0, 1.0]])
    return scaled_to_diameter(corners, diameter)


def rippled_disc(diameter: float, roughness: float, harmonic: int,
                 n: int = 8192) -> np.ndarray:
    """Disc with the ripple ``a sin(harmonic theta)`` whose Rg (eq 14) is ``roughness``.

    On a circle the 5-point moving average of Rg passes ``H_n`` of harmonic n, so
    ``Rg = a (1 - H_n) / sqrt(2)`` (``docs/theory.md``, *Shape indices*); the amplitude is
    taken from that and corrected once by the measured Rg (the ripple is not small on a polar grid).
    """
    _length("diameter", diameter)
    if not (isinstance(roughness, numbers.Real) and 0.0 < roughness < 0.1):
        raise InvalidInputError(f"roughness must lie in (0, 0.1) (an Rg, eq 14), got "
                                f"{roughness!r}")
    _count("n", n, 64)
    if (isinstance(harmonic, bool) or not isinstance(harmonic, numbers.Integral)
            or not 2 <= harmonic <= n // 4):
        raise InvalidInputError(f"harmonic must be an integer from 2 to n / 4 = {n // 4}, "
                                f"got {harmonic!r}")
    m = N_SAMPLES
    angle = 2.0 * math.pi * harmonic / m
    transfer = (1.0 + 2.0 * math.cos(angle) + 2.0 * math.cos(2.0 * angle)) / 5.0
    amplitude = roughness * math.sqrt(2.0) / (1.0 - transfer)
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)

    def contour(a: float) -> np.ndarray:
        r = 1.0 + a * np.sin(harmonic * theta)
        return scaled_to_diameter(np.column_stack([r * np.cos(theta), r * np.sin(theta)]),
                                   diameter)

    amplitude *= roughness / measure(contour(amplitude)).Rg
    return contour(amplitude)
