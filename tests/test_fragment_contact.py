"""Fragment contact: the potential's integrals, the pair energy, forces as its exact
gradient, momentum, the candidate search, and two bodies in contact in a crushing scene."""

import math

import naive
import numpy as np
import pytest

import fdem
from fdem.kernels.columns import N_PAIR, OFFSET
from fdem.kernels.fragment_contact import fragment_contact, spring_energy
from fdem.kernels.overlap import edge_in_triangle, overlap_energy, vertex_depth
from fdem.kernels.search import candidate_pairs, shared_copies
from fdem.scene import CORNER_COMPRESSION

TRIANGLE = np.array([[0.0, 0.0], [1.0e-3, 0.1e-3], [0.3e-3, 0.9e-3]])


def barycentric(points, corners):
    """(n, 3) barycentric coordinates of points in the triangle ``corners``."""
    a, b, c = corners
    matrix = np.column_stack([b - a, c - a])
    l23 = np.linalg.solve(matrix, (points - a).T).T
    return np.column_stack([1.0 - l23.sum(axis=1), l23])


def potential(points, corners):
    """Munjiza's potential 3 min(lambda), 0 outside the triangle."""
    return 3.0 * np.maximum(barycentric(points, corners).min(axis=1), 0.0)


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


CONTACTOR = np.array([[0.2e-3, -0.3e-3], [0.9e-3, 0.25e-3], [0.25e-3, 0.3e-3]])


TWO = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int64)
PAIR = np.array([[0, 1]], dtype=np.int64)  # contactor 0 in target 1
APART = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int64)   # no shared corner
WINDOW = (0.1e-3, 0.4e-3)  # triangles sharing an edge
CORNER = (0.03e-3, 0.15e-3)  # triangles sharing one corner only
WINDOWS = np.array([*WINDOW, *CORNER])


def pair_state(springs=None, offset=math.inf):
    """One pair's state row: its face springs (tensions, stiffnesses) and its offset."""
    row = np.zeros((1, N_PAIR))
    if springs is not None:
        row[0, :6] = np.ravel(springs)
    row[0, OFFSET] = offset
    return row


def _pair_forces(contactor, target, k, corners=APART, v=None, dt=1e-8, mu=0.0, springs=None,
                 kv=0.0, offset=math.inf):
    """Forces of the pair (contactor 0, target 1) on the six nodes (and with ``mu > 0``
    their friction forces, the pair's updated springs and the energy they dissipated);
    ``k`` the area penalty ``k_t``, ``kv`` the corner penalty ``k_v``, ``offset`` the
    pair's ``Phi_0``."""
    x = np.vstack([contactor, target])
    force = np.zeros_like(x)
    friction = np.zeros_like(x)
    v = np.zeros_like(x) if v is None else v
    state = pair_state(springs, offset)
    depth, dissipated = fragment_contact(x, PAIR, TWO, shared_copies(PAIR, TWO, corners),
                                         np.array([[k, kv], [k, kv]]), WINDOWS, force, v, dt,
                                         mu, state, friction)
    if mu > 0.0:
        return force, depth, friction, state[0, :6], dissipated
    return force, depth


@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.3e-3, 0.1e-3), (-0.1e-3, 0.45e-3)])
def test_overlap_energy_equals_an_independent_clipping(shift):
    contactor = CONTACTOR + shift
    assert overlap_energy(contactor, TRIANGLE) == pytest.approx(
        naive.overlap_energy(contactor, TRIANGLE), rel=1e-12, abs=1e-30)


def test_pairs_an_edge_line_separates_have_no_overlap_and_the_others_are_not_skipped():
    """The separating-axis early-out of the contact loop: over random triangle pairs, a
    pair it calls separated has no overlap, no corner inside and no edge inside (the
    independent clipping of tests/naive.py), and every pair that overlaps is not called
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


def central_difference(function, x, step):
    """``d function / dx`` by central differences, shaped ``x.shape + function(x).shape``."""
    out = None
    for index in np.ndindex(x.shape):
        plus, minus = x.copy(), x.copy()
        plus[index] += step
        minus[index] -= step
        slope = (np.asarray(function(plus)) - np.asarray(function(minus))) / (2 * step)
        if out is None:
            out = np.empty(x.shape + slope.shape)
        out[index] = slope
    return out


def assert_forces_are_minus_gradient(force, energy, x, step):
    """``force == -d energy / dx`` on every coordinate, by central differences."""
    gradient = central_difference(energy, x, step)
    for index in np.ndindex(x.shape):
        assert force[index] == pytest.approx(-gradient[index], rel=1e-5,
                                             abs=1e-6 * abs(force).max())


def _pair_energy(y, k, kv):
    """``k U + kv V`` of the pair (contactor ``y[:3]``, target ``y[3:]``) from tests/naive.py."""
    return k * naive.overlap_energy(y[:3], y[3:]) + kv * naive.vertex_energy(y[:3], y[3:])


@pytest.mark.parametrize("kv", [0.0, 1e9])
@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.3e-3, 0.1e-3), (-0.1e-3, 0.45e-3)])
def test_pair_forces_are_the_gradient_of_the_overlap_energy(shift, kv):
    """On every node of both triangles (the target deforming too): f = -dE/dx, with
    ``E = k U + k_v V`` from the independent clipping and projections in tests/naive.py,
    by central differences."""
    k = 1e9
    contactor = CONTACTOR + shift
    force, depth = _pair_forces(contactor, TRIANGLE, k, kv=kv)
    assert depth > 0
    x = np.vstack([contactor, TRIANGLE])
    assert naive.vertex_energy(contactor, TRIANGLE) > 0  # a corner is inside
    assert_forces_are_minus_gradient(force, lambda y: _pair_energy(y, k, kv), x, 1e-10)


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
    area_only, _ = _pair_forces(contactor, TRIANGLE, k)
    both, depth = _pair_forces(contactor, TRIANGLE, k, kv=kv)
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
    force, _ = _pair_forces(CONTACTOR, TRIANGLE, 1e9, kv=1e9)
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
        f0 = _pair_forces(x0[:3], x0[3:], k, kv=k)[0]
        f1 = _pair_forces(x1[:3], x1[3:], k, kv=k)[0]
        work += 0.5 * np.sum((f0 + f1) * (x1 - x0))
        energies.append(_pair_energy(x1, k, k))
        if len(energies) == 700:
            assert work == pytest.approx(-(energies[-1] - _pair_energy(start, k, k)),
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


def _two_blocks(size):
    lower = fdem.mesh_contour(np.array([[0, 0], [4e-3, 0], [4e-3, 2e-3], [0, 2e-3]]), size)
    upper = fdem.mesh_contour(np.array([[0.5e-3, 2e-3], [3.5e-3, 2e-3], [3.5e-3, 4e-3],
                                        [0.5e-3, 4e-3]]), size)
    points = np.vstack([lower.points, upper.points])
    triangles = np.vstack([lower.triangles, upper.triangles + len(lower.points)])
    return fdem.insert_cohesive(fdem.TriMesh(points, triangles))


def test_a_piece_beyond_the_platens_edges_leaves_the_test_with_its_kinetic_energy():
    """A square between the platens and, clear of it, a smaller one wholly beyond the
    platens' edges (platens 6.4 mm wide about the area centroid at x = 3.1 mm): the second
    is ejected at the start. Its nodes stay where they are, the kinetic energy of its
    start in the platens' affine field (sum m v^2 / 2, computed here) is the history's
    ``ejected``, and the balance closes with it."""
    size = 0.5e-3
    kept = fdem.mesh_contour(np.array([[0, 0], [4e-3, 0], [4e-3, 4e-3], [0, 4e-3]]), size)
    away = fdem.mesh_contour(np.array([[6.5e-3, 1e-3], [8.5e-3, 1e-3], [8.5e-3, 3e-3],
                                       [6.5e-3, 3e-3]]), size)
    mesh = fdem.insert_cohesive(fdem.TriMesh(
        np.vstack([kept.points, away.points]),
        np.vstack([kept.triangles, away.triangles + len(kept.points)])))
    speed = 0.5
    result = fdem.crush(mesh, mesh_size=size, stop=fdem.Stop(strain=2e-3),
                        platens=fdem.Platens(width=6.4e-3), loading=fdem.Loading(speed=speed))
    scene = result.scene
    assert scene.x_centre == pytest.approx(3.1e-3, rel=1e-9)
    leaving = mesh.points[:, 0] > 6e-3
    velocity = speed * (mesh.points[leaving, 1] - scene.y_bottom) / scene.height
    expected = 0.5 * float(scene.masses[leaving] @ velocity**2)
    h = result.history
    assert h["n_ejected"][-1] == 1 and h["n_fragments"][-1] == 2
    assert h["ejected"][-1] == pytest.approx(expected, rel=1e-12)
    np.testing.assert_array_equal(result.state["final_positions"][leaving],
                                  mesh.points[leaving])
    assert h["force_top"][-1] > 0
    assert result.energy_balance_error < 1e-3


def test_two_bodies_in_contact_carry_the_platen_load():
    """A block pressed on another: the bottom platen touches only the lower block, so its
    force comes through fragment contact; without it the upper block passes through."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    result = fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                        contact=fdem.FragmentContact(on=True))
    assert result.scene.n_parts == 2
    h = result.history
    top, bottom = h["force_top"][-1], h["force_bottom"][-1]
    assert bottom > 0.3 * fdem.SANDSTONE.solid.plane_strain_modulus * 3e-3 * 1e-3 * 0.5
    assert bottom == pytest.approx(top, rel=0.05)
    assert h["fragment_contact"][-1] > 0
    assert h["fragment_penetration"].max() < 0.05 * size
    assert result.energy_balance_error < 1e-3
    loose = fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                       contact=fdem.FragmentContact(on=False))
    assert loose.history["force_bottom"][-1] < 0.05 * bottom


def _interface_overlap(mesh, positions):
    """Overlap of the upper block's bottom nodes into the lower block's top face, from
    the final positions."""
    reference = mesh.points
    centroids = reference[mesh.triangles].mean(axis=1)
    in_upper = np.zeros(len(reference), dtype=bool)
    in_upper[mesh.triangles[centroids[:, 1] > 2e-3]] = True
    on_face = np.abs(reference[:, 1] - 2e-3) < 1e-9
    lower = np.flatnonzero(on_face & ~in_upper)
    upper = np.flatnonzero(on_face & in_upper)
    lower = lower[np.argsort(positions[lower, 0])]
    surface = np.interp(positions[upper, 0], positions[lower, 0], positions[lower, 1])
    return surface - positions[upper, 1]


def test_corner_window_starts_above_the_elastic_parting_of_the_corners():
    """``corner_window`` is (0.02, 0.1) mean edge lengths with Table 1's kn at 1 mm; on a
    finer mesh at the same kn it starts at ``2 x 15 delta_n0``, the parting of a corner's
    copies under a compression of 15 tn0, and keeps its shape. The edge window stays."""
    theta = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    disc = np.column_stack([np.cos(theta), np.sin(theta)])
    coarse = fdem.compression_scene(5e-3 * disc, mesh_size=1e-3)
    fine = fdem.compression_scene(1e-3 * disc, mesh_size=0.25e-3)
    for scene in (coarse, fine):
        hbar = scene.edge_lengths.mean()
        s0, s1, c0, c1 = scene.handover
        assert (s0, s1) == pytest.approx((0.2 * hbar, 0.5 * hbar))
        assert c1 / c0 == pytest.approx(5.0)
        floor = 2 * CORNER_COMPRESSION * scene.law.delta_n0
        assert c0 == pytest.approx(max(0.02 * hbar, floor))
    assert coarse.handover[2] > 1.1 * 2 * CORNER_COMPRESSION * coarse.law.delta_n0
    assert fine.handover[2] > 1.5 * 0.02 * fine.edge_lengths.mean()


def test_fragment_penalty_scales_the_contact_and_its_time_step():
    """``fragment_penalty=f`` multiplies ``k_t``: the block pressed on another sinks into it
    less (with 4: 0.39 of the mean overlap along the face, 0.55 of the deepest; a
    uniformly pressed straight face would give 1/4, but the load concentrates at the
    upper block's corners), the load is carried, the energy balance stays closed, and the
    fragment term's own time-step limit (its row sums are linear in the penalty) falls as
    ``f^-1/2``."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    runs = [fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                       contact=fdem.FragmentContact(face_factor=f))
            for f in (1.0, 4.0)]
    soft, stiff = runs
    ratio = stiff.scene.fragment_contact_stiffness / soft.scene.fragment_contact_stiffness
    assert np.allclose(ratio, 4.0, rtol=1e-14)
    limits = [run.scene.time_step.fragment for run in runs]
    assert limits[1] == pytest.approx(0.5 * limits[0], rel=1e-12)
    assert stiff.dt <= soft.dt
    overlap = [_interface_overlap(mesh, run.state["final_positions"]) for run in runs]
    assert overlap[0].mean() > 0
    assert 0.2 < overlap[1].mean() / overlap[0].mean() < 0.5
    assert overlap[1].max() < 0.7 * overlap[0].max()
    assert stiff.history["force_bottom"][-1] == pytest.approx(
        soft.history["force_bottom"][-1], rel=0.1)
    assert stiff.energy_balance_error < 1e-3
    with pytest.raises(fdem.InvalidInputError, match="face_factor"):
        fdem.compression_scene(mesh, mesh_size=size, contact=fdem.FragmentContact(face_factor=0.0))


def test_corner_penalty_enters_the_time_step_and_keeps_the_balance():
    """``corner_penalty=gamma`` sets ``k_v = gamma k_t``; its rows ``(1 + sqrt 2) (max k_v +
    k_v)`` add to the fragment term's, so that term's limit shrinks, and the pressed
    blocks keep their energy balance; a negative gamma is refused."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    plain, corner = (fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                                contact=fdem.FragmentContact(corner_factor=gamma))
                     for gamma in (0.0, 2.0))
    np.testing.assert_array_equal(corner.scene.fragment_vertex_stiffness,
                                  2.0 * corner.scene.fragment_contact_stiffness)
    assert not plain.scene.fragment_vertex_stiffness.any()
    # the fragment rows: the faces' part plus the corner term's, on the critical node
    faces = fdem.timestep.row_sums(plain.scene)["fragment"]
    both = fdem.timestep.row_sums(corner.scene)["fragment"]
    vertex = corner.scene.fragment_vertex_stiffness
    added = np.broadcast_to((1 + np.sqrt(2)) * (vertex.max() + vertex[:, None]),
                            corner.scene.triangles.shape)
    rows = np.zeros_like(faces)
    np.add.at(rows, corner.scene.triangles, np.repeat(added[:, :, None], 2, axis=2))
    np.testing.assert_allclose(both, faces + rows, rtol=1e-12)
    assert corner.scene.time_step.fragment < plain.scene.time_step.fragment
    assert corner.dt <= plain.dt
    assert corner.energy_balance_error < 1e-3
    assert corner.history["force_bottom"][-1] == pytest.approx(
        plain.history["force_bottom"][-1], rel=0.1)
    with pytest.raises(fdem.InvalidInputError, match="corner_factor"):
        fdem.compression_scene(mesh, mesh_size=size,
                               contact=fdem.FragmentContact(corner_factor=-1.0))


def test_two_bodies_sliding_on_each_other_dissipate_by_friction():
    """The two blocks of different widths spread apart differently under the load, so
    their faces would slide: with friction 0.5 the interface holds (the work done against
    it goes to its springs, counted with the contact energy, and the little that slips is
    dissipated, a term that only grows), the balance stays closed, and the held interface
    stiffens the pair. Run with the face penalty alone (``fragment_penalty`` 1, no corner
    term): under the defaults the held pair's overlap energy falls by more than its
    springs store (its contact energy ends 9.9e-5 J/m below the free pair's), so the
    difference of the two would not read the springs."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    runs = [fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                       contact=fdem.FragmentContact(friction=mu, face_factor=1.0,
                                                    corner_factor=0.0))
            for mu in (0.0, 0.5)]
    free, held = (run.history for run in runs)
    assert free["fragment_friction"][-1] == 0.0
    dissipated = held["fragment_friction"]
    assert dissipated[-1] > 0.0
    assert np.diff(dissipated).min() >= 0.0
    # the contact energy friction adds (its springs' and any change of the normal
    # overlap's, 1.6e-4 J/m together) is far more than slips (3.7e-6 J/m)
    added = held["fragment_contact"][-1] - free["fragment_contact"][-1]
    assert added > 10 * dissipated[-1]
    assert runs[1].energy_balance_error < 1e-3
    assert held["force_top"][-1] > 1.005 * free["force_top"][-1]
    assert held["fragment_penetration"].max() < 0.05 * size


def _energy(x, k, corners):
    return naive.pair_weight(x, TWO, corners, 0, 1, *WINDOW, *CORNER) * _pair_energy(x, k, k)


@pytest.mark.parametrize("shared", [1, 2])
@pytest.mark.parametrize("gap", [0.02e-3, 0.05e-3, 0.1e-3, 0.2e-3, 0.3e-3, 0.5e-3])
def test_corner_sharing_pair_fades_in_with_the_corner_opening(gap, shared):
    """Two triangles sharing a corner (copies ``gap`` apart), or an edge (a second pair
    of copies 0.25 mm apart): the energy is W U, with W over the corner window for one
    shared corner and over the edge window for two, and the forces, fade included, are
    its exact gradient."""
    k = 1e9
    target = TRIANGLE.copy()
    # corner 2 of the contactor is the copy of the target's corner 2, moved by gap (and
    # corner 1 that of the target's corner 1, 0.25 mm away)
    contactor = np.array([[0.2e-3, 0.2e-3], target[1] + [-0.25e-3, 0.0],
                          target[2] + [gap, 0.0]])
    corners = np.array([[5, 6 if shared == 1 else 4, 7], [3, 4, 7]])
    x = np.vstack([contactor, target])
    force, _ = _pair_forces(contactor, target, k, corners, kv=k)
    window = CORNER if shared == 1 else WINDOW
    weight = naive.handover(gap if shared == 1 else max(gap, 0.25e-3), *window)[0]
    energy = fdem.kernels.fragment_contact.fragment_energy(
        x, PAIR, TWO, shared_copies(PAIR, TWO, corners), np.full((2, 2), k), WINDOWS,
        pair_state())
    assert energy == pytest.approx(_energy(x, k, corners), rel=1e-10, abs=1e-30)
    if weight == 0.0:
        assert not force.any()
        return
    assert energy > 0
    assert_forces_are_minus_gradient(force, lambda y: _energy(y, k, corners), x, 1e-10)


@pytest.mark.parametrize("angle", [-40.0, 15.0, 40.0])
@pytest.mark.parametrize("share", [0.0, 0.3, 0.7])
def test_a_pair_whose_fan_has_split_resists_a_fold_beyond_its_offset(angle, share):
    """The contactor is the target turned by ``angle`` (degrees, less than its 60 degree
    corner) about their shared corner (a chip folded over its neighbour, the copies of the
    corner closer than the corner window). Held by the fan, the window keeps their contact
    off. Once the fan has split, with the offset ``Phi_0 = share Phi`` (the potential when
    it split), the energy is ``B(Phi)`` (tests/naive.py: all of it for a zero offset,
    ramped in over one offset, then linear) and the forces are its exact gradient: the
    penalty against the fold; at or below the offset the pair is off."""
    k = 1e9
    turn = math.radians(angle)
    rotation = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    pivot = TRIANGLE[2]
    # the copies of the corner half the corner window's start apart (closed, not coincident)
    contactor = (TRIANGLE - pivot) @ rotation.T + pivot + [0.5 * CORNER[0], 0.0]
    corners = np.array([[5, 6, 7], [3, 4, 7]])
    x = np.vstack([contactor, TRIANGLE])
    potential = k * naive.overlap_energy(contactor, TRIANGLE)
    assert potential > 0.05 * k * naive.overlap_energy(TRIANGLE, TRIANGLE)
    assert naive.pair_weight(x, TWO, corners, 0, 1, *WINDOW, *CORNER) == 0.0
    force, _ = _pair_forces(contactor, TRIANGLE, k, corners)
    assert not force.any()
    offset = share * potential
    force, depth = _pair_forces(contactor, TRIANGLE, k, corners, offset=offset)
    energy = fdem.kernels.fragment_contact.fragment_energy(
        x, PAIR, TWO, shared_copies(PAIR, TWO, corners), np.full((2, 2), k), WINDOWS,
        pair_state(None, offset))
    expected = naive.beyond(potential, offset)
    assert expected > 0 and energy == pytest.approx(expected, rel=1e-10)
    assert depth > 0
    assert_forces_are_minus_gradient(
        force, lambda y: naive.beyond(k * naive.overlap_energy(y[:3], y[3:]), offset), x,
        1e-10)
    force, _ = _pair_forces(contactor, TRIANGLE, k, corners, offset=1.01 * potential)
    assert not force.any()


def test_the_ramp_beyond_an_offset_is_continuous_with_its_slope():
    """``B`` and ``dB/dPhi`` of the kernel equal tests/naive.py's and its central
    difference, and are continuous where the ramp starts and ends."""
    from fdem.kernels.fragment_contact import beyond

    offset = 2.5e-3
    for potential in (0.0, 0.5 * offset, offset, 1.3 * offset, 2 * offset, 5 * offset):
        value, slope = beyond(potential, offset)
        assert value == pytest.approx(naive.beyond(potential, offset), abs=1e-18)
        step = 1e-9 * offset
        difference = (naive.beyond(potential + step, offset)
                      - naive.beyond(potential - step, offset)) / (2 * step)
        assert slope == pytest.approx(difference, rel=1e-6, abs=1e-6)
    assert beyond(1.0, 0.0) == (1.0, 1.0) and beyond(1.0, math.inf) == (0.0, 0.0)


@pytest.mark.parametrize("gap", [0.05e-3, 0.1e-3, 0.13e-3])
def test_a_split_pair_fading_in_keeps_the_exact_gradient(gap):
    """The fold of the test above with the copies of the corner ``gap`` apart (the corner
    window half or fully open) and the offset half its potential: the energy is
    ``W Phi + (1 - W) B(Phi)`` (tests/naive.py) and the forces, the fade's included, are
    its exact gradient."""
    k = 1e9
    turn = math.radians(25.0)
    rotation = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    pivot = TRIANGLE[2]
    contactor = (TRIANGLE - pivot) @ rotation.T + pivot + [gap, 0.0]
    corners = np.array([[5, 6, 7], [3, 4, 7]])
    x = np.vstack([contactor, TRIANGLE])
    offset = 0.5 * k * naive.overlap_energy(contactor, TRIANGLE)
    law = np.zeros(20)
    from fdem.kernels.columns import CORNER0, CORNER1, FADE0, FADE1
    law[[FADE0, FADE1, CORNER0, CORNER1]] = WINDOWS

    def energy(y):
        return naive.pair_energy(y, TWO, corners, 0, 1, law, np.full((2, 2), [k, 0.0]), offset)

    weight = naive.pair_weight(x, TWO, corners, 0, 1, *WINDOW, *CORNER)
    assert 0.0 < weight < 1.0 or gap > CORNER[1]
    force, _ = _pair_forces(contactor, TRIANGLE, k, corners, offset=offset)
    assert fdem.kernels.fragment_contact.fragment_energy(
        x, PAIR, TWO, shared_copies(PAIR, TWO, corners), np.full((2, 2), [k, 0.0]), WINDOWS,
        pair_state(None, offset)) == pytest.approx(energy(x), rel=1e-10)
    assert_forces_are_minus_gradient(force, energy, x, 1e-10)


def _failed_element():
    """One failed cohesive element between node pairs (0, 1) and (2, 3), weight 0.5 mm."""
    from fdem.kernels.law import initial_state

    state = initial_state(1)
    state[0, 5] = 1.0   # damage
    state[0, 10] = 1.0  # failed
    return np.array([[0, 1]]), np.array([[2, 3]]), np.array([0.5e-3]), state


def _failed_element_forces(x, law, element):
    from fdem.kernels.cohesive import cohesive_element

    out = np.zeros((5, 2))
    cohesive_element(0, x, *element[:3], law, element[3], out, 0)
    return out[:4]


def _assert_failed_element_matches_naive(x, law, element):
    """The kernel's forces and energy equal the loop-by-loop reference, and the forces are
    minus the gradient of the energy by central differences; returns both."""
    from fdem.kernels.cohesive import cohesive_energy

    got = _failed_element_forces(x, law, element)
    expected, _, _ = naive.cohesive_element(x, *element[:3], law, element[3])
    np.testing.assert_allclose(got, expected[0], rtol=1e-11, atol=1e-12 * abs(got).max())
    energy = cohesive_energy(0, x, *element[:3], law, element[3])
    assert energy == pytest.approx(naive.cohesive_energy(x, *element[:3], law,
                                                         element[3])[0], rel=1e-12)
    assert_forces_are_minus_gradient(
        got, lambda y: cohesive_energy(0, y, *element[:3], law, element[3]), x, 1e-12)
    return got, energy


@pytest.mark.parametrize("slip", [0.05e-3, 0.2e-3, 0.3e-3])
def test_failed_pair_forces_are_the_exact_gradient_of_its_faded_penalty(slip):
    """A failed element in compression, its pairs slipped into the handover window: each
    pair stores (1 - W(|d|)) w kn dn^2 / 2, and the forces (fade and the rotation of the
    element's frame included) are minus its gradient by central differences; the kernel
    equals the loop-by-loop reference (matrix chain rule) in forces and energy."""
    from fdem.kernels.law import law_array

    faded = law_array(fdem.SANDSTONE.cohesive, WINDOW)
    x = np.array([[0.0, 0.0], [1e-3, 0.0], [0.0, 0.0], [1e-3, 0.0]])
    # side B (its normal n = (0, -1) points from A into B) pushed into A: dn < 0, and slid
    x[2:] += [slip, 3e-6]
    x[3, 1] += 1e-6
    _, energy = _assert_failed_element_matches_naive(x, faded, _failed_element())
    assert energy > 0


def test_failed_pair_of_crossing_faces_fades_out_with_its_midline():
    """A failed element whose face B has turned over face A (the midline, joining the
    midpoints of the two node pairs, 0.26 of the face's length): pair a, compressed inside
    its window, carries its penalty times the midline guard H (between 0 and 1 here),
    and the forces, H's own included, are minus the gradient of the stored energy; the
    kernel equals the naive reference. The same element with its faces further crossed
    (the midline below a quarter of the length) stores and exerts nothing."""
    from fdem.kernels.cohesive import cohesive_energy, midline_guard
    from fdem.kernels.law import law_array

    faded = law_array(fdem.SANDSTONE.cohesive, WINDOW)
    element = _failed_element()
    x = np.array([[0.0, 0.0], [1e-3, 0.0], [0.1e-3, 0.05e-3], [-0.4e-3, 0.2e-3]])
    midline = 0.5 * ((x[1] + x[3]) - (x[0] + x[2]))
    guard = midline_guard(float(np.hypot(*midline)), 1e-3)[0]
    assert 0.0 < guard < 1.0
    _, energy = _assert_failed_element_matches_naive(x, faded, element)
    assert energy > 0
    crossed = x.copy()
    crossed[3] = [-0.7e-3, 0.1e-3]
    assert not _failed_element_forces(crossed, faded, element).any()
    assert cohesive_energy(0, crossed, *element[:3], faded, element[3]) == 0.0


# --- friction between fragments -----------------------------------------------------------


def _face_integrals(p1, p2, corners):
    return edge_in_triangle(*p1, *p2, *corners.ravel())


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pair_friction_matches_naive_and_keeps_momentum(seed):
    """Random velocities and springs (one beyond the cone): the kernel equals the
    face-by-face reference in forces, springs and dissipation; momentum and angular
    momentum are kept, and the contact's normal forces are unchanged."""
    rng = np.random.default_rng(seed)
    k, mu, dt = 1e9, 0.6, 2e-8
    x = np.vstack([CONTACTOR, TRIANGLE])
    v = rng.normal(0.0, 10.0 ** rng.uniform(-3, 1), x.shape)
    springs = np.hstack([rng.normal(0.0, 1e3, (1, 3)), rng.uniform(1e11, 1e12, (1, 3))])
    # face 0 (cap mu F_n = 2.8e4 N/m) beyond the cone, the others inside it
    springs[0, 0] = rng.choice([-1.0, 1.0]) * 1e5
    force, depth, friction, new, dissipated = _pair_forces(CONTACTOR, TRIANGLE, k, v=v, dt=dt,
                                                           mu=mu, springs=springs)
    assert depth > 0
    expected, expected_springs, expected_loss = naive.pair_friction(
        x, v, dt, mu, k, [0, 1, 2], [3, 4, 5], springs[0], _face_integrals)
    assert abs(expected).max() > 0
    np.testing.assert_allclose(friction, expected, rtol=0, atol=1e-12 * abs(expected).max())
    np.testing.assert_allclose(new, expected_springs, rtol=1e-12, atol=0)
    assert expected_loss > 0
    assert dissipated == pytest.approx(expected_loss, rel=1e-10)
    np.testing.assert_array_equal(force, _pair_forces(CONTACTOR, TRIANGLE, k)[0])
    assert abs(friction.sum(axis=0)).max() < 1e-12 * abs(friction).max()
    torque = (x[:, 0] * friction[:, 1] - x[:, 1] * friction[:, 0]).sum()
    assert abs(torque) < 1e-12 * abs(friction).max() * 1e-3


@pytest.mark.parametrize("leaves", ["faded", "apart"])
def test_a_loaded_spring_leaving_contact_is_dissipated(leaves):
    """Loaded tangential springs of a pair whose weight has faded to 0 (a corner-sharing
    pair whose copies are closer than the corner window), or whose contactor has moved
    clear of its target, are dropped: the springs read 0, no friction force acts, and the
    energy they held, ``sum T^2 / (2 k_s)``, is counted as dissipated (no energy leaves
    the account)."""
    k, mu, dt = 1e9, 0.6, 2e-8
    springs = np.array([[3e3, -2e3, 1e3, 2e11, 5e11, 1e12]])
    held = spring_energy(springs)
    assert held > 0
    if leaves == "faded":
        gap = 0.5 * CORNER[0]
        contactor = np.array([[0.2e-3, 0.2e-3], TRIANGLE[1] + [-0.25e-3, 0.0],
                              TRIANGLE[2] + [gap, 0.0]])
        corners = np.array([[5, 6, 7], [3, 4, 7]])
        assert naive.handover(gap, *CORNER)[0] == 0.0
        assert overlap_energy(contactor, TRIANGLE) > 0  # overlapping, but faded out
    else:
        contactor, corners = CONTACTOR + [5e-3, 0.0], APART
        assert overlap_energy(contactor, TRIANGLE) == 0.0
    v = np.full((6, 2), 0.1)
    force, depth, friction, new, dissipated = _pair_forces(contactor, TRIANGLE, k, corners,
                                                           v=v, dt=dt, mu=mu, springs=springs)
    assert not force.any() and not friction.any()
    np.testing.assert_array_equal(new, 0.0)
    assert dissipated == pytest.approx(held, rel=1e-14)


def test_pair_friction_holds_below_the_cone_and_slides_at_mu_n():
    """A contactor whose one face crosses a resting target is moved along that face and
    back. Within the cone the face's spring returns what it took (zero work round the
    loop, no force left: static friction); moved further, the force is mu times the normal
    force at each turn, and the loop's work is what mu F_n does over the path less the
    elastic part of each leg."""
    # a small mu keeps the elastic slip mu depth, and so the path, short against the face
    k, mu, dt = 1e9, 0.05, 1e-9
    # counter-clockwise; only the face 2 -> 0 (along -x, at y = 0.3 mm) meets the target
    contactor = np.array([[-0.5e-3, 0.3e-3], [0.5e-3, -1.0e-3], [1.5e-3, 0.3e-3]])
    *_, depth = _face_integrals(contactor[2], contactor[0], TRIANGLE)
    elastic = mu * depth  # the slip the spring F_n / depth takes before sliding

    def loop(amplitude, steps=400):
        """Move the contactor by +amplitude along x and back. Returns the work done
        against the friction (trapezoid), the largest |friction| / (mu F_n) at the two
        turns, the integral of mu F_n |dx| and the force left at the end; checks that the
        work equals the kernel's dissipation plus the energy left in the spring."""
        springs = np.zeros((1, 6))
        work = 0.0
        dissipated = 0.0
        coulomb = 0.0
        turns = []
        previous = np.zeros((6, 2))
        offset = 0.0
        speed = amplitude / (steps * dt)
        for step in range(2 * steps):
            sign = 1.0 if step < steps else -1.0
            v = np.zeros((6, 2))
            v[:3, 0] = sign * speed
            offset += sign * speed * dt
            shifted = contactor + [offset, 0.0]
            force, _, friction, springs[0], lost = _pair_forces(shifted, TRIANGLE, k, v=v,
                                                                dt=dt, mu=mu, springs=springs)
            dissipated += lost
            work -= 0.5 * (previous[:3, 0] + friction[:3, 0]).sum() * sign * speed * dt
            previous = friction
            normal = abs(force[:3, 1].sum())
            coulomb += mu * normal * speed * dt
            if step in (steps - 1, 2 * steps - 1):
                turns.append(abs(friction[:3, 0].sum()) / (mu * normal))
        held = spring_energy(springs)
        assert dissipated >= 0.0
        assert work == pytest.approx(dissipated + held, rel=1e-9, abs=1e-9 * coulomb)
        return work, max(turns), coulomb, abs(previous).max()

    work, turn, coulomb, left = loop(0.5 * elastic)
    assert turn < 0.55
    assert abs(work) < 1e-3 * coulomb
    assert left < 1e-6 * coulomb / elastic
    work, turn, coulomb, left = loop(5.0 * elastic)
    assert turn == pytest.approx(1.0, rel=1e-12)
    # each leg slides all but (at most) two elastic lengths of its five
    assert 0.55 * coulomb < work < coulomb


def test_a_closed_crack_sliding_under_load_dissipates_mu_n_times_the_slip():
    """A failed element held shut by a normal force N and slid along its faces: the shear
    force rises along ks to mu N and stays there, the work done on it equals the energy it
    stores plus its friction dissipation, and past the elastic part the dissipation grows
    by mu N per unit slip."""
    from fdem.kernels.cohesive import cohesive_element, cohesive_energy
    from fdem.kernels.columns import DAMAGE, FAILED, W_F
    from fdem.kernels.law import initial_state, law_array

    mu = 0.5
    law = law_array(fdem.SANDSTONE.cohesive, friction=mu)
    kn, ks = fdem.SANDSTONE.cohesive.kn, fdem.SANDSTONE.cohesive.ks
    length = 1e-3
    weights = np.array([0.5 * length])
    side_a, side_b = np.array([[0, 1]]), np.array([[2, 3]])
    state = initial_state(1)
    state[0, DAMAGE] = 1.0
    state[0, FAILED] = 1.0
    closure = 2e-7  # side B pushed into side A: dn = -closure at both pairs
    normal_force = kn * closure * length
    stick = mu * kn * closure / ks  # the elastic slip before Coulomb sliding
    slips = np.linspace(0.0, 20 * stick, 4001)

    def positions(s):
        return np.array([[0.0, 0.0], [length, 0.0], [s, closure], [length + s, closure]])

    def forces(s):
        out = np.zeros((5, 2))
        cohesive_element(0, positions(s), side_a, side_b, weights, law, state, out, 0)
        return out[:4]

    work = 0.0
    previous = forces(0.0)
    shear = []
    for s0, s1 in zip(slips[:-1], slips[1:], strict=True):
        current = forces(s1)
        # the work done on the element by whoever moves side B: minus the element's forces
        work -= 0.5 * (previous[2:, 0] + current[2:, 0]).sum() * (s1 - s0)
        previous = current
        shear.append(-current[2:, 0].sum())
    shear = np.array(shear)
    stored = cohesive_energy(0, positions(slips[-1]), side_a, side_b, weights, law, state)
    normal_energy = 0.5 * kn * closure ** 2 * length
    assert shear.max() == pytest.approx(mu * normal_force, rel=1e-12)
    assert shear[np.searchsorted(slips[1:], 0.5 * stick)] == pytest.approx(
        0.5 * mu * normal_force, rel=1e-2)
    dissipated = state[0, W_F]
    assert dissipated > 0
    assert work == pytest.approx(stored - normal_energy + dissipated, rel=1e-4)
    assert dissipated == pytest.approx(mu * normal_force * (slips[-1] - stick), rel=1e-3)
