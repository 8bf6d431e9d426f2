"""shapes.closed_form: each particle has the index its parameter names and the
area-equivalent diameter asked for, centred on its area centroid."""

import math

import numpy as np
import pytest

import shapes
from shapes.polygon import area_centroid


def _checked(contour: np.ndarray, diameter: float) -> None:
    area, centroid = area_centroid(contour)
    assert area > 0  # counter-clockwise
    assert math.sqrt(4.0 * area / math.pi) == pytest.approx(diameter, rel=1e-12)
    assert np.abs(centroid).max() < 1e-12 * diameter


@pytest.mark.parametrize("elongation", [0.3, 0.6, 1.0])
def test_an_ellipse_has_the_elongation_index_of_its_axis_ratio(elongation):
    """Its Feret extents lie at vertices (n a multiple of 4), except for the circle, whose
    2048-gon has the Feret ratio of a regular polygon, cos(pi / n)."""
    n = 2048
    contour = shapes.ellipse(0.05, elongation, n)
    _checked(contour, 0.05)
    expected = elongation if elongation < 1.0 else math.cos(math.pi / n)
    # the measure samples the calipers: within 3e-7 of the polygon's exact ratio
    assert shapes.measure(contour).EI == pytest.approx(expected, abs=5e-7)


@pytest.mark.parametrize("corner", [0.1, 0.2, 0.3, 0.4])
def test_a_rounded_triangle_has_the_roundness_of_its_corners(corner):
    """Its three corners have the radius ``corner`` x the inscribed radius, and Wadell's
    roundness (eq 13) is their mean radius over the inscribed one (the measure's corner
    circles read 0.51 at 0.5 and 0.62 at 0.6, as the arcs grow into the sides)."""
    contour = shapes.rounded_triangle(0.05, corner)
    _checked(contour, 0.05)
    assert shapes.measure(contour).Rd == pytest.approx(corner, abs=2e-3)


def test_a_sharp_triangle_has_its_apex_angle():
    contour = shapes.sharp_triangle(0.05, 30.0)
    _checked(contour, 0.05)
    apex = contour[np.argmax(contour[:, 1])]
    base = contour[np.argsort(contour[:, 1])[:2]]
    u, v = base[0] - apex, base[1] - apex
    angle = math.degrees(math.acos(u @ v / (np.linalg.norm(u) * np.linalg.norm(v))))
    assert angle == pytest.approx(30.0, abs=1e-9)


def test_a_rippled_disc_has_the_roughness_asked_for():
    contour = shapes.rippled_disc(0.05, 0.01, harmonic=196)
    _checked(contour, 0.05)
    assert shapes.measure(contour).Rg == pytest.approx(0.01, rel=1e-9)
