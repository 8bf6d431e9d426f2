"""Fragment contact between two triangles: the potential's integrals, the pair energy,
the forces as its exact gradient, the corner term, momentum, the work round a deforming
loop, and the candidate search against brute force."""


import naive
import numpy as np
import pytest
from contact_support import (
    CONTACTOR,
    TRIANGLE,
    assert_forces_are_minus_gradient,
    barycentric,
    central_difference,
    pair_energy,
    pair_forces,
    potential,
)

import fdem
from fdem.kernels.overlap import edge_in_triangle, overlap_energy, vertex_depth
from fdem.kernels.search import candidate_pairs


@pytest.mark.parametrize("ends", [
    [[-0.2e-3, 0.3e-3], [1.2e-3, 0.5e-3]],   # crosses the triangle
    [[0.3e-3, 0.2e-3], [0.5e-3, 0.4e-3]],    # inside
    [[0.4e-3, 0.3e-3], [1.5e-3, 0.2e-3]],    # leaves through one edge
    [[0.35e-3, -0.5e-3], [0.45e-3, 1.5e-3]],  # through two edges, past the centroid
    [[2e-3, 2e-3], [3e-3, 2.5e-3]],          # outside
])


def test_face_integrals_equal_dense_quadrature(ends):
    p1, p2 = np.array(ends)
    s = np.linspace(0.0, 1.0, 400_001)
    points = p1 + s[:, None] * (p2 - p1)
    phi = potential(points, TRIANGLE)
    lam = np.clip(barycentric(points, TRIANGLE), 0.0, None)
    expected = [np.trapezoid(phi * (1 - s), s), np.trapezoid(phi * s, s),
                *(np.trapezoid(phi * lam[:, j], s) for j in range(3))]
    inside = barycentric(points, TRIANGLE).min(axis=1) >= 0
    edges = np.roll(TRIANGLE, -1, axis=0) - TRIANGLE
    area2 = abs(edges[0, 0] * edges[1, 1] - edges[0, 1] * edges[1, 0])
    heights = area2 / np.linalg.norm(
        np.roll(edges, -1, axis=0), axis=1)
    depth = (barycentric(points, TRIANGLE) * heights).min(axis=1)
    expected_depth = depth[inside].max() if inside.any() else 0.0
    got = edge_in_triangle(*p1, *p2, *TRIANGLE.ravel())
    scale = max(abs(e) for e in expected) or 1.0
    np.testing.assert_allclose(got[:5], expected, atol=1e-8 * scale)
    assert got[5] == pytest.approx(expected_depth, rel=1e-4, abs=1e-12)


@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.3e-3, 0.1e-3), (-0.1e-3, 0.45e-3)])
def test_overlap_energy_equals_an_independent_clipping(shift):
    contactor = CONTACTOR + shift
    assert overlap_energy(contactor, TRIANGLE) == pytest.approx(
        naive.overlap_energy(contactor, TRIANGLE), rel=1e-12, abs=1e-30)


def test_pairs_an_edge_line_separates_have_no_overlap_and_the_others_are_not_skipped():
    """The separating-axis early-out of the contact loop: over random triangle pairs, a
    pair it calls separated has no overlap, no corner inside and no edge inside (the
    independent clipping of tests/naive/), and every pair that overlaps is not called
    separated; two triangles sharing a face are not (they touch), and a gap of 1e-12 h
    across it is."""
    from fdem.kernels.fragment_contact import _separated

    def counter_clockwise(corners):
        (x0, y0), (x1, y1), (x2, y2) = corners
        area2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        return corners[[0, 2, 1]] if area2 < 0 else corners, abs(area2)

    rng = np.random.default_rng(7)
    separated = overlapping = 0
    for _ in range(3000):
        c, area_c = counter_clockwise(rng.uniform(0.0, 2e-3, (3, 2)))
        t, area_t = counter_clockwise(rng.uniform(0.0, 2e-3, (3, 2)))
        if min(area_c, area_t) < 1e-9:
            continue
        overlap = naive.overlap_energy(c, t)
        if _separated(c, t):
            separated += 1
            assert overlap == 0.0 and naive.vertex_energy(c, t) == 0.0
            assert all(edge_in_triangle(*c[a], *c[(a + 1) % 3], *t.ravel())[5] == 0.0
                       for a in range(3))
        elif overlap > 0.0:
            overlapping += 1
    assert separated > 500 and overlapping > 500
    for _ in range(3000):
        c = counter_clockwise(rng.uniform(0.0, 2e-3, (3, 2)))[0]
        t = counter_clockwise(c + rng.uniform(-0.2e-3, 0.2e-3, (3, 2)))[0]
        if naive.overlap_energy(c, t) > 0.0:
            assert not _separated(c, t)
    a, b = np.array([0.0, 0.0]), np.array([1e-3, 0.0])
    upper = np.array([a, b, [0.5e-3, 0.8e-3]])
    lower = np.array([b, a, [0.4e-3, -0.7e-3]])
    assert not _separated(upper, lower)
    assert _separated(upper + [0.0, 1e-15], lower)


@pytest.mark.parametrize("kv", [0.0, 1e9])
@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.3e-3, 0.1e-3), (-0.1e-3, 0.45e-3)])
def test_pair_forces_are_the_gradient_of_the_overlap_energy(shift, kv):
    """On every node of both triangles (the target deforming too): f = -dE/dx, with
    ``E = k U + k_v V`` from the independent clipping and projections in tests/naive/,
    by central differences."""
    k = 1e9
    contactor = CONTACTOR + shift
    force, depth = pair_forces(contactor, TRIANGLE, k, kv=kv)
    assert depth > 0
    x = np.vstack([contactor, TRIANGLE])
    assert naive.vertex_energy(contactor, TRIANGLE) > 0  # a corner is inside
    assert_forces_are_minus_gradient(force, lambda y: pair_energy(y, k, kv), x, 1e-10)


def test_vertex_depth_is_the_harmonic_sum_of_the_edge_distances():
    rng = np.random.default_rng(11)
    inside = 0
    for point in rng.uniform(-0.2e-3, 1.1e-3, (200, 2)):
        depth = vertex_depth(*point, TRIANGLE)
        distances = naive.vertex_distances(point, TRIANGLE)
        if distances is None:
            assert depth == 0.0
        else:
            inside += 1
            assert depth == pytest.approx(1.0 / (1.0 / distances).sum(), rel=1e-12)
            assert depth < distances.min()
    assert 20 < inside < 180


def test_a_corner_in_a_face_meets_the_vertex_force_kv_d():
    """A thin contactor whose corner pierces the target's lowest edge by ``d``: with the
    vertex term the corner node carries ``-k_v d`` (2.7 % less here: the depth, the
    harmonic sum of the distances, is 0.9 % below ``d``, and its slope ``(d_h / d)^2``
    1.8 % below 1) along the edge's inward normal on top
    of the area term's force, which is of order ``k d^2 / h``; the edge's ends carry the
    reaction in proportion to the foot's position."""
    k = kv = 1e9
    d = 2e-6
    # the edge (0, 0) -> (1 mm, 0.1 mm) and a corner d inside it, at s = 0.5
    e = TRIANGLE[1] - TRIANGLE[0]
    normal = np.array([-e[1], e[0]]) / np.hypot(*e)
    tip = TRIANGLE[0] + 0.5 * e + d * normal
    contactor = np.array([tip, tip - 0.4e-3 * normal + [0.05e-3, 0.0],
                          tip - 0.4e-3 * normal - [0.05e-3, 0.0]])
    side = contactor[1:] - contactor[0]
    if side[0, 0] * side[1, 1] - side[0, 1] * side[1, 0] < 0:
        contactor = contactor[[0, 2, 1]]
    area_only, _ = pair_forces(contactor, TRIANGLE, k)
    both, depth = pair_forces(contactor, TRIANGLE, k, kv=kv)
    vertex = both - area_only
    assert depth == pytest.approx(d, rel=1e-9)
    distances = naive.vertex_distances(tip, TRIANGLE)
    harmonic = 1.0 / (1.0 / distances).sum()
    normals = [np.array([-(q - p)[1], (q - p)[0]]) / np.hypot(*(q - p))
               for p, q in zip(TRIANGLE, np.roll(TRIANGLE, -1, axis=0), strict=True)]
    expected = -kv * harmonic * sum((harmonic / dj) ** 2 * n
                                    for dj, n in zip(distances, normals, strict=True))
    np.testing.assert_allclose(vertex[0], expected, rtol=1e-9)
    np.testing.assert_allclose(vertex[0], -kv * d * normal, rtol=0.03)
    np.testing.assert_allclose(vertex[3] + vertex[4], kv * d * normal, rtol=0.03)
    np.testing.assert_allclose(vertex[3], vertex[4], rtol=0.03)
    assert np.hypot(*area_only[0]) < 0.1 * kv * d


@pytest.mark.parametrize("target", [
    TRIANGLE, np.array([[0.0, 0.0], [1e-3, 0.0], [0.5e-3, 0.866e-3]]),
    np.array([[0.0, 0.0], [1e-3, 0.0], [0.2e-3, 0.4e-3]])], ids=["skew", "equilateral", "flat"])


def test_the_vertex_hessian_rows_stay_within_the_time_step_bound(target):
    """``fdem.timestep`` takes ``(1 + sqrt 2) k_v`` as the largest row sum of the corner
    term's Hessian (the corner and the target's three nodes): the finite-difference
    Hessian of ``k_v V`` for corners anywhere inside the target, most of them near an edge
    or a corner, stays within it (2.40 k_v at most, measured over 900 corners)."""
    def energy(y):
        return naive.vertex_energy(y[:2].reshape(1, 2), y[2:].reshape(3, 2))

    def gradient(y):
        return central_difference(energy, y, 1e-9)

    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(100):
        point = rng.dirichlet([0.3, 0.3, 0.3]) @ target
        x = np.vstack([point, target]).ravel()
        hessian = central_difference(gradient, x, 1e-9)
        worst = max(worst, np.abs(hessian).sum(axis=1).max())
    assert 1.0 < worst <= (1 + np.sqrt(2)) * (1 + 1e-3)


def test_contact_conserves_linear_and_angular_momentum():
    force, _ = pair_forces(CONTACTOR, TRIANGLE, 1e9, kv=1e9)
    x = np.vstack([CONTACTOR, TRIANGLE])
    assert abs(force.sum(axis=0)).max() < 1e-12 * abs(force).max()
    r = x - x.mean(axis=0)
    torque = (r[:, 0] * force[:, 1] - r[:, 1] * force[:, 0]).sum()
    assert abs(torque) < 1e-12 * abs(force).max() * 1e-3


def test_a_deforming_pair_returns_its_work():
    """Both triangles deform and move along a closed loop through contact: the work of the
    contact forces is -Delta U at every point and zero round the loop."""
    k = 1e9
    rng = np.random.default_rng(2)
    modes = rng.normal(0.0, 0.1e-3, (6, 2))
    start = np.vstack([CONTACTOR, TRIANGLE])
    path = np.linspace(0.0, 2 * np.pi, 2001)
    work = 0.0
    energies = []
    for s0, s1 in zip(path[:-1], path[1:], strict=True):
        x0 = start + np.sin(s0) * modes + (1 - np.cos(s0)) * modes[::-1]
        x1 = start + np.sin(s1) * modes + (1 - np.cos(s1)) * modes[::-1]
        f0 = pair_forces(x0[:3], x0[3:], k, kv=k)[0]
        f1 = pair_forces(x1[:3], x1[3:], k, kv=k)[0]
        work += 0.5 * np.sum((f0 + f1) * (x1 - x0))
        energies.append(pair_energy(x1, k, k))
        if len(energies) == 700:
            assert work == pytest.approx(-(energies[-1] - pair_energy(start, k, k)),
                                         rel=1e-4)
    assert max(energies) > 0
    assert abs(work) < 1e-5 * max(energies)


def test_candidates_equal_a_brute_force_search():
    """The cell grid finds every pair of triangles whose boxes (grown by half the skin
    each) meet and of which at least one is free, both ways."""
    rng = np.random.default_rng(5)
    theta = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    scene = fdem.compression_scene(2e-3 * np.column_stack([np.cos(theta), np.sin(theta)]),
                                   mesh_size=0.5e-3, loading=fdem.Loading(speed=0.1))
    x = scene.points + rng.normal(0.0, 2e-5, scene.points.shape)
    # the upper half slides over the lower one
    x[scene.points[:, 1] > 0] += [0.4e-3, -0.6e-3]
    free = rng.random(scene.n_triangles) < 0.3
    tri = scene.triangles
    skin = scene.contact_skin
    expected = []
    for c in range(scene.n_triangles):
        for t in range(scene.n_triangles):
            if c == t or not (free[c] or free[t]):
                continue
            lo_c, hi_c = x[tri[c]].min(axis=0) - skin / 2, x[tri[c]].max(axis=0) + skin / 2
            lo_t, hi_t = x[tri[t]].min(axis=0) - skin / 2, x[tri[t]].max(axis=0) + skin / 2
            if np.all(lo_t <= hi_c) and np.all(hi_t >= lo_c):
                expected.append((int(c), int(t)))
    got = candidate_pairs(x, free, tri, skin)
    assert len(expected) > 50
    # both kinds of pair are there: free with free and free with not free
    assert {free[c] and free[t] for c, t in expected} == {True, False}
    assert list(map(tuple, got.tolist())) == sorted(expected)
