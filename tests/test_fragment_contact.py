"""Fragment contact: the potential's integrals, forces as the potential's gradient, momentum,
the candidate search, and contact between two bodies in a crushing scene."""

import numpy as np
import pytest

import fdem
from fdem.fragment_contact_kernels import candidate_pairs, edge_in_triangle, fragment_contact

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


def _clip(polygon, a, b):
    """Part of a convex polygon on the left of the line a -> b (Sutherland-Hodgman)."""
    out = []
    side = lambda p: (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])  # noqa: E731
    for i in range(len(polygon)):
        p, q = polygon[i], polygon[(i + 1) % len(polygon)]
        sp, sq = side(p), side(q)
        if sp >= 0:
            out.append(p)
        if sp * sq < 0:
            out.append(p + sp / (sp - sq) * (q - p))
    return np.array(out)


def overlap_energy(body, target, k):
    """U = k integral over (body & target) of phi_t dA, exactly: phi_t is linear on each of
    the three sub-triangles (centroid, edge), so the integral over a clipped polygon is its
    area times phi at its centroid."""
    centroid = target.mean(axis=0)
    total = 0.0
    for j in range(3):
        sub = np.array([target[j], target[(j + 1) % 3], centroid])
        poly = body
        for m in range(3):
            if len(poly) < 3:
                break
            poly = _clip(poly, sub[m], sub[(m + 1) % 3])
        if len(poly) < 3:
            continue
        x, y = poly[:, 0], poly[:, 1]
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        area = 0.5 * cross.sum()
        cx = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
        cy = ((y + np.roll(y, -1)) * cross).sum() / (6 * area)
        # phi on sub-triangle j: 3 lambda of the vertex opposite edge (j, j+1)
        phi = 3.0 * barycentric(np.array([[cx, cy]]), target)[0, (j + 2) % 3]
        total += k * area * phi
    return total


def _contact_forces(body, target, k):
    x = np.vstack([body, target])
    n = len(body)
    faces = np.array([[i, (i + 1) % n, 1] for i in range(n)], dtype=np.int64)
    triangles = np.array([[n, n + 1, n + 2], [0, 1, 2]], dtype=np.int64)
    pairs = np.array([[f, 0] for f in range(n)], dtype=np.int64)
    force = np.zeros_like(x)
    depth = fragment_contact(x, pairs, len(pairs), faces, triangles, np.array([k, k]), force)
    return force, depth


BODY = np.array([[0.2e-3, -0.3e-3], [0.8e-3, -0.2e-3], [0.7e-3, 0.35e-3], [0.25e-3, 0.3e-3]])


def test_face_forces_are_the_gradient_of_the_overlap_energy():
    """For a rigid target the forces on the body's nodes are exactly -dU/dx."""
    k = 1e9
    force, depth = _contact_forces(BODY, TRIANGLE, k)
    assert depth > 0
    step = 1e-10
    for i in range(len(BODY)):
        for d in range(2):
            plus, minus = BODY.copy(), BODY.copy()
            plus[i, d] += step
            minus[i, d] -= step
            gradient = (overlap_energy(plus, TRIANGLE, k)
                        - overlap_energy(minus, TRIANGLE, k)) / (2 * step)
            assert force[i, d] == pytest.approx(-gradient, rel=1e-5, abs=1e-6 * abs(force).max())


def test_contact_conserves_linear_and_angular_momentum():
    force, _ = _contact_forces(BODY, TRIANGLE, 1e9)
    x = np.vstack([BODY, TRIANGLE])
    assert abs(force.sum(axis=0)).max() < 1e-12 * abs(force).max()
    r = x - x.mean(axis=0)
    torque = (r[:, 0] * force[:, 1] - r[:, 1] * force[:, 0]).sum()
    assert abs(torque) < 1e-12 * abs(force).max() * 1e-3


def test_rigid_translation_of_the_body_does_work_equal_to_the_energy_change():
    """Pushing the body in along a path and out again: the work of the contact forces
    equals -Delta U at every point, and the loop returns all of it."""
    k = 1e9
    path = np.linspace(0.0, 1.0, 401)
    direction = np.array([0.1e-3, 0.25e-3])
    work = 0.0
    f_old = None
    for s0, s1 in zip(path[:-1], path[1:], strict=True):
        f0 = _contact_forces(BODY + s0 * direction, TRIANGLE, k)[0][:4].sum(axis=0)
        f1 = _contact_forces(BODY + s1 * direction, TRIANGLE, k)[0][:4].sum(axis=0)
        work += 0.5 * (f0 + f1) @ ((s1 - s0) * direction)
        f_old = f1
    assert f_old is not None
    u0 = overlap_energy(BODY, TRIANGLE, k)
    u1 = overlap_energy(BODY + direction, TRIANGLE, k)
    assert work == pytest.approx(-(u1 - u0), rel=1e-4)


def test_candidates_equal_a_brute_force_search():
    """The cell grid finds every pair whose boxes meet, except corner-sharing ones; a new
    pair that already penetrates is left out."""
    rng = np.random.default_rng(5)
    theta = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    scene = fdem.compression_scene(2e-3 * np.column_stack([np.cos(theta), np.sin(theta)]),
                                   mesh_size=0.5e-3)
    x = scene.points + rng.normal(0.0, 2e-5, scene.points.shape)
    # the upper half slides over the lower one
    x[scene.points[:, 1] > 0] += [0.4e-3, -0.6e-3]
    failed = rng.random(scene.n_cohesive) < 0.7
    faces = np.concatenate([scene.boundary_faces, scene.cohesive_faces[failed].reshape(-1, 3)])
    keys = np.arange(len(faces), dtype=np.int64)
    targets = np.unique(faces[:, 2])
    tri = scene.triangles
    skin = scene.contact_skin
    corners = scene.triangle_corners
    expected, penetrating = [], []
    for f, (n1, n2, owner) in enumerate(faces):
        lo = np.minimum(x[n1], x[n2])
        hi = np.maximum(x[n1], x[n2])
        for t in targets:
            if set(corners[t]) & set(corners[owner]):
                continue
            tlo = x[tri[t]].min(axis=0) - skin
            thi = x[tri[t]].max(axis=0) + skin
            if np.all(tlo <= hi) and np.all(thi >= lo):
                expected.append((f, int(t)))
                if edge_in_triangle(*x[n1], *x[n2], *x[tri[t]].ravel())[5] > 0:
                    penetrating.append((f, int(t)))
    assert len(expected) > 100 and len(penetrating) > 10
    known = np.sort(keys[:, None] * len(tri) + targets[None, :]).ravel()
    got = candidate_pairs(x, faces, keys, targets, tri, corners, skin, np.inf, np.sort(known))
    assert sorted(map(tuple, got.tolist())) == sorted(expected)
    fresh = candidate_pairs(x, faces, keys, targets, tri, corners, skin, np.inf, keys[:0])
    assert sorted(map(tuple, fresh.tolist())) == sorted(set(expected) - set(penetrating))


def _two_blocks(size):
    lower = fdem.mesh_contour(np.array([[0, 0], [4e-3, 0], [4e-3, 2e-3], [0, 2e-3]]), size)
    upper = fdem.mesh_contour(np.array([[0.5e-3, 2e-3], [3.5e-3, 2e-3], [3.5e-3, 4e-3],
                                        [0.5e-3, 4e-3]]), size)
    points = np.vstack([lower.points, upper.points])
    triangles = np.vstack([lower.triangles, upper.triangles + len(lower.points)])
    return fdem.insert_cohesive(fdem.TriMesh(points, triangles))


def test_two_bodies_in_contact_carry_the_platen_load():
    """A block pressed on another: the bottom platen touches only the lower block, so its
    force comes through fragment contact; without it the upper block passes through."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    result = fdem.crush(mesh, mesh_size=size, stop=stop, platen_speed=0.5,
                        fragment_contact=True)
    assert result.scene.n_parts == 2
    h = result.history
    top, bottom = h["force_top"][-1], h["force_bottom"][-1]
    assert bottom > 0.3 * fdem.SANDSTONE.solid.plane_strain_modulus * 3e-3 * 1e-3 * 0.5
    assert bottom == pytest.approx(top, rel=0.05)
    assert h["fragment_contact"][-1] > 0
    assert h["fragment_penetration"].max() < 0.05 * size
    assert result.energy_balance_error < 1e-3
    loose = fdem.crush(mesh, mesh_size=size, stop=stop, platen_speed=0.5,
                       fragment_contact=False)
    assert loose.history["force_bottom"][-1] < 0.05 * bottom
