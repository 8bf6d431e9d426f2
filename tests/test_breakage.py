"""Breakage measures (fdem.post.breakage) against closed forms and exact synthetic sets."""

import math

import numpy as np
import pytest

import fdem
from fdem.post import breakage as bk


def test_a_kwh_per_tonne_is_3600_j_per_kg_and_doubling_the_density_halves_it():
    assert bk.J_PER_KG_PER_KWH_PER_T == pytest.approx(3.6e6 / 1000.0, rel=0, abs=0)
    area = math.pi * 0.025**2
    once = bk.specific_energy(10.0, 2650.0, area)
    assert once == pytest.approx(10.0 / (2650.0 * area), rel=1e-15)
    assert bk.specific_energy(10.0, 5300.0, area) == pytest.approx(once / 2, rel=1e-15)
    history = {"time": np.array([0.0, 1.0]), "external_work": np.array([0.0, 8.0]),
               "strain": np.array([0.0, 2.0]), "cohesive_elastic": np.array([0.0, 1.0]),
               "fracture_I": np.array([0.0, 3.0]), "fracture_II": np.array([0.0, 0.5]),
               "damping": np.array([0.0, 0.25]), "friction": np.array([0.0, 0.75]),
               "fragment_friction": np.array([0.0, 0.5])}
    e = bk.specific_energies(history, 2000.0, 1e-3)  # over rho A = 2 kg/m
    assert e == {"platen_work": 4.0, "elastic": 1.5, "fracture": 1.75, "damping": 0.125,
                 "friction": 0.625}
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(fdem.InvalidInputError, match="density"):
            bk.specific_energy(1.0, bad, 1.0)
    with pytest.raises(fdem.InvalidInputError, match="sample"):
        bk.specific_energies(history, 2000.0, 1e-3, sample=2)


def test_t_n_of_exact_sets_with_the_sieve_convention_and_the_mesh_floor():
    d0 = 0.05
    sizes = np.array([0.03, 0.005, 0.0049, 0.002, 0.001])
    areas = np.array([6.0, 1.0, 1.5, 0.5, 1.0])
    # passing 5 mm: the piece of exactly 5 mm is retained, the three below pass
    assert bk.t_n(sizes, areas, d0, 10) == pytest.approx(3.0 / 10.0, rel=1e-15)
    assert bk.passing(sizes, areas, 0.0050000001) == pytest.approx(4.0 / 10.0, rel=1e-15)
    assert bk.t_n(sizes, areas, d0, 2) == pytest.approx(4.0 / 10.0, rel=1e-15)
    np.testing.assert_allclose(bk.passing(sizes, areas, [0.001, 0.0011, 1.0]),
                               [0.0, 0.1, 1.0], rtol=1e-15)
    # at 50 mm and 1 mm the floor is 3 mm: t25 (2 mm), t50, t75 are not resolved
    family = bk.t_family(sizes, areas, d0, floor=bk.MESH_FLOOR * 1e-3)
    assert list(family) == ["t2", "t4", "t10", "t25", "t50", "t75"]
    assert family["t10"] == pytest.approx(0.3) and family["t4"] == pytest.approx(0.4)
    assert all(math.isnan(family[k]) for k in ("t25", "t50", "t75"))
    # a size of exactly three elements across is resolved
    assert bk.t_n(sizes, areas, 0.03, 10, floor=0.003) == pytest.approx(0.15)
    # an intact particle: nothing passes
    assert bk.t_family([d0], [1.0], d0) == {k: 0.0 for k in family}


def test_min_feret_width_of_rotated_rectangles_triangles_and_polygons():
    angle = 0.52
    rotation = np.array([[math.cos(angle), -math.sin(angle)],
                         [math.sin(angle), math.cos(angle)]])
    rectangle = np.array([[0, 0], [3, 0], [3, 1], [0, 1], [1.5, 0.5]]) @ rotation.T
    assert bk.min_feret_width(rectangle) == pytest.approx(1.0, rel=1e-12)
    a = 2e-3
    triangle = np.array([[0, 0], [a, 0], [a / 2, a * math.sqrt(3) / 2]])
    assert bk.min_feret_width(triangle) == pytest.approx(a * math.sqrt(3) / 2, rel=1e-12)
    # a regular 2k-gon of circumradius R is 2 R cos(pi / 2k) wide across its flats
    theta = 2 * math.pi * np.arange(12) / 12
    hexagon12 = np.column_stack([np.cos(theta), np.sin(theta)])
    assert bk.min_feret_width(hexagon12) == pytest.approx(2 * math.cos(math.pi / 12))
    assert bk.min_feret_width([[0, 0], [1, 1], [2, 2]]) == 0.0
    with pytest.raises(fdem.InvalidInputError, match="points"):
        bk.min_feret_width([[0, 0], [1, 1]])


def _fan(n: int, radius: float) -> fdem.TriMesh:
    """A regular n-gon fanned from its centre: the spokes are its internal edges."""
    theta = 2 * math.pi * np.arange(n) / n
    points = np.vstack([[0.0, 0.0], radius * np.column_stack([np.cos(theta), np.sin(theta)])])
    triangles = np.column_stack([np.zeros(n, int), 1 + np.arange(n), 1 + (np.arange(n) + 1) % n])
    return fdem.TriMesh(points, triangles)


def test_a_disc_split_along_a_diameter_has_specific_surface_ratio_1_plus_2_over_pi():
    n, radius = 2048, 0.025
    cohesive = fdem.insert_cohesive(_fan(n, radius))
    # spoke j separates triangles j - 1 and j; spokes 0 and n/2 make one diameter
    pairs = np.sort(cohesive.cohesive_triangles, axis=1)
    spokes = [(0, n - 1), (n // 2 - 1, n // 2)]
    failed = np.array([tuple(p) in spokes for p in pairs.tolist()])
    assert failed.sum() == 2
    pieces = fdem.post.measures.fragments(cohesive, failed)
    assert pieces.n_pieces == 2
    np.testing.assert_allclose(pieces.areas, pieces.areas.sum() / 2, rtol=1e-12)
    p0 = bk.perimeter(cohesive.points, cohesive.triangles, cohesive.cohesive_lengths)
    assert p0 == pytest.approx(2 * n * radius * math.sin(math.pi / n), rel=1e-12)
    new = bk.new_surface(cohesive.cohesive_lengths, failed)
    assert new == pytest.approx(4 * radius, rel=1e-12)
    ratio = (bk.specific_surface(p0, new, 2650.0, 1e-3)
             / bk.specific_surface(p0, 0.0, 2650.0, 1e-3))
    assert ratio == pytest.approx(1 + 2 / math.pi, rel=1e-6)
    # each half of the disc: area-equivalent and min-Feret sizes
    sizes = bk.piece_sizes(cohesive.points, cohesive.triangles, pieces.labels, pieces.areas,
                           "min_feret")
    np.testing.assert_allclose(sizes, radius, rtol=1e-5)
    d0 = bk.parent_size(cohesive.points, cohesive.triangles)
    assert d0 == pytest.approx(2 * radius, rel=1e-6)
    with pytest.raises(fdem.InvalidInputError, match="measure"):
        bk.piece_sizes(cohesive.points, cohesive.triangles, pieces.labels, pieces.areas,
                       "sieve")


def test_loading_stiffness_is_the_secant_between_a_tenth_and_half_the_peak():
    u = np.linspace(0.0, 1e-3, 101)
    assert bk.loading_stiffness(u, 3e7 * u, 100) == pytest.approx(3e7, rel=1e-12)
    # F = c u^2: the secant between F = 0.1 and 0.5 of F(1 mm)
    c = 2e10
    f = c * u**2
    u10, u50 = math.sqrt(0.1) * 1e-3, math.sqrt(0.5) * 1e-3
    expected = 0.4 * c * 1e-6 / (u50 - u10)
    assert bk.loading_stiffness(u, f, 100) == pytest.approx(expected, rel=2e-3)
    with pytest.raises(fdem.InvalidInputError):
        bk.loading_stiffness(u, f, 101)
