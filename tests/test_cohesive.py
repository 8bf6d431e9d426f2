"""Cohesive element insertion: counts, coincidence, orientation, map back, bad meshes."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

import fdem

SIZE = 1e-3


def disc(radius: float = 0.025, n: int = 2000) -> np.ndarray:
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


@pytest.fixture(scope="module")
def mesh() -> fdem.TriMesh:
    return fdem.mesh_contour(disc(), SIZE)


@pytest.fixture(scope="module")
def cohesive(mesh) -> fdem.CohesiveMesh:
    return fdem.insert_cohesive(mesh)


def naive_internal_edges(triangles: np.ndarray) -> set[tuple[int, int]]:
    """Internal edges by counting, one triangle at a time (the slow obvious way)."""
    count: Counter[tuple[int, int]] = Counter()
    for a, b, c in triangles.tolist():
        for p, q in ((a, b), (b, c), (c, a)):
            count[(min(p, q), max(p, q))] += 1
    return {edge for edge, n in count.items() if n == 2}


def test_one_cohesive_element_per_internal_edge(mesh, cohesive):
    internal = naive_internal_edges(mesh.triangles)
    assert cohesive.n_cohesive == len(internal)
    assert set(map(tuple, cohesive.original_edges.tolist())) == internal
    # Euler for a disc: E_internal = (3 T - E_boundary) / 2.
    assert cohesive.n_cohesive == (3 * mesh.n_triangles - len(cohesive.boundary_nodes)) // 2


def test_node_pairs_coincide_exactly(cohesive):
    p = cohesive.points
    assert np.array_equal(p[cohesive.cohesive_side_a], p[cohesive.cohesive_side_b])
    assert np.all(cohesive.cohesive_side_a != cohesive.cohesive_side_b)


def test_every_triangle_owns_its_three_nodes(mesh, cohesive):
    m = mesh.n_triangles
    assert cohesive.n_nodes == 3 * m
    # corner-major: corner c of triangle t is node c m + t
    assert np.array_equal(cohesive.triangles.T.ravel(), np.arange(cohesive.n_nodes))
    assert np.array_equal(cohesive.points[cohesive.triangles], mesh.points[mesh.triangles])


def test_sides_belong_to_their_triangles_with_consistent_orientation(cohesive):
    tri = cohesive.triangles
    t_a, t_b = cohesive.cohesive_triangles.T
    j_a, j_b = cohesive.cohesive_local_edges.T
    side_a, side_b = cohesive.cohesive_side_a, cohesive.cohesive_side_b
    # In T_A the edge runs a -> b (counter-clockwise), in T_B it runs b -> a.
    assert np.array_equal(tri[t_a, j_a], side_a[:, 0])
    assert np.array_equal(tri[t_a, (j_a + 1) % 3], side_a[:, 1])
    assert np.array_equal(tri[t_b, j_b], side_b[:, 1])
    assert np.array_equal(tri[t_b, (j_b + 1) % 3], side_b[:, 0])
    m = cohesive.n_triangles
    assert np.all(side_a % m == t_a[:, None]) and np.all(side_b % m == t_b[:, None])
    # The normal points from A into B: T_B's centroid is on its positive side.
    centroid = cohesive.points[tri].mean(axis=1)
    midpoint = cohesive.points[side_a].mean(axis=1)
    normal = cohesive.cohesive_normals
    assert np.all(np.einsum("ij,ij->i", centroid[t_b] - midpoint, normal) > 0)
    assert np.all(np.einsum("ij,ij->i", centroid[t_a] - midpoint, normal) < 0)
    assert np.allclose(np.linalg.norm(normal, axis=1), 1.0)


def test_reference_lengths_are_the_edge_lengths(mesh, cohesive):
    a, b = cohesive.original_edges.T
    assert np.allclose(
        cohesive.cohesive_lengths, np.linalg.norm(mesh.points[b] - mesh.points[a], axis=1)
    )
    assert cohesive.cohesive_lengths.dtype == np.float64
    assert np.all(cohesive.cohesive_lengths > 0.3 * SIZE)


def test_boundary_edges_form_one_closed_ccw_loop(mesh, cohesive):
    start, end = cohesive.original_node[cohesive.boundary_nodes].T
    successor = dict(zip(start.tolist(), end.tolist(), strict=True))
    assert len(successor) == len(start)  # no node starts two boundary edges
    node, loop = int(start[0]), []
    while True:
        loop.append(node)
        node = successor[node]
        if node == start[0]:
            break
    assert len(loop) == len(start)
    assert fdem.polygon_area(mesh.points[loop]) > 0
    # Boundary node pairs sit on their triangle's local edge.
    tri = cohesive.triangles[cohesive.boundary_triangles]
    j = cohesive.boundary_local_edges
    rows = np.arange(len(j))
    assert np.array_equal(tri[rows, j], cohesive.boundary_nodes[:, 0])
    assert np.array_equal(tri[rows, (j + 1) % 3], cohesive.boundary_nodes[:, 1])


def test_map_back_reproduces_the_original_mesh(mesh, cohesive):
    merged = cohesive.merged()
    assert np.array_equal(merged.points, mesh.points)
    assert np.array_equal(merged.triangles, mesh.triangles)
    assert cohesive.n_original_nodes == mesh.n_nodes


def test_arrays_are_frozen_and_typed(cohesive):
    for name in (
        "triangles",
        "original_node",
        "cohesive_side_a",
        "cohesive_side_b",
        "cohesive_triangles",
        "cohesive_local_edges",
        "boundary_nodes",
        "boundary_triangles",
        "boundary_local_edges",
    ):
        array = getattr(cohesive, name)
        assert array.dtype == np.int64 and array.flags.c_contiguous and not array.flags.writeable
    assert cohesive.points.dtype == np.float64 and not cohesive.points.flags.writeable
    assert cohesive.cohesive_nodes.shape == (cohesive.n_cohesive, 4)


def test_two_triangles_by_hand():
    # Unit square split along 0-2: one cohesive element on edge (0, 2).
    mesh = fdem.TriMesh([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], [[0, 1, 2], [0, 2, 3]])
    cohesive = fdem.insert_cohesive(mesh)
    assert cohesive.n_cohesive == 1
    # Corner c of triangle t is node 2 c + t: triangle 0 owns nodes 0, 2, 4, triangle 1
    # nodes 1, 3, 5. Edge 0 -> 2 runs counter-clockwise in triangle 1 (its corners 0, 1):
    # side A; in triangle 0 it is corners 2 -> 0, so side B is ordered (0, 4).
    assert cohesive.triangles.tolist() == [[0, 2, 4], [1, 3, 5]]
    assert cohesive.cohesive_triangles.tolist() == [[1, 0]]
    assert cohesive.cohesive_side_a.tolist() == [[1, 3]]
    assert cohesive.cohesive_side_b.tolist() == [[0, 4]]
    assert cohesive.cohesive_nodes.tolist() == [[1, 3, 4, 0]]
    assert cohesive.cohesive_lengths == pytest.approx([np.sqrt(2.0)])
    # Tangent (1, 1)/sqrt 2, normal turned clockwise points to triangle 0 (below the diagonal).
    assert cohesive.cohesive_normals[0] == pytest.approx([np.sqrt(0.5), -np.sqrt(0.5)])
    assert len(cohesive.boundary_nodes) == 4


def test_mesh_with_a_hole_has_two_boundary_loops():
    outer = [[0, 0], [3, 0], [3, 3], [0, 3]]
    inner = [[1, 1], [2, 1], [2, 2], [1, 2]]
    points = np.array(outer + inner, dtype=float)
    triangles = [
        [0, 1, 5],
        [0, 5, 4],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 0, 4],
        [3, 4, 7],
    ]
    mesh = fdem.TriMesh(points, triangles)
    loops = mesh.boundary_loops
    assert [len(loop) for loop in loops] == [4, 4]
    areas = sorted(fdem.polygon_area(points[loop]) for loop in loops)
    assert areas == pytest.approx([-1.0, 9.0])  # the hole runs clockwise
    cohesive = fdem.insert_cohesive(mesh)
    assert cohesive.n_cohesive == 8
    assert np.array_equal(cohesive.merged().triangles, mesh.triangles)


def test_bad_meshes_raise_value_error():
    with pytest.raises(ValueError, match="TriMesh"):
        fdem.insert_cohesive(np.zeros((3, 2)))
    unused = fdem.TriMesh([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [5.0, 5.0]], [[0, 1, 2]])
    with pytest.raises(ValueError, match="compacted"):
        fdem.insert_cohesive(unused)
    fan = fdem.TriMesh(
        [[0.0, 0.0], [1.0, 0.0], [0.5, 1.0], [0.5, -1.0], [0.6, 2.0]],
        [[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
    with pytest.raises(ValueError, match="non-manifold"):
        fdem.insert_cohesive(fan)
    overlapping = fdem.TriMesh(
        [[0.0, 0.0], [1.0, 0.0], [0.5, 1.0], [0.5, 2.0]], [[0, 1, 2], [0, 1, 3]]
    )
    with pytest.raises(ValueError, match="same side"):
        fdem.insert_cohesive(overlapping)


def test_cohesive_mesh_checks_its_arrays(cohesive):
    with pytest.raises(ValueError, match="original_node"):
        fdem.CohesiveMesh(
            points=cohesive.points,
            triangles=cohesive.triangles,
            original_node=cohesive.original_node[:-1],
            cohesive_side_a=cohesive.cohesive_side_a,
            cohesive_side_b=cohesive.cohesive_side_b,
            cohesive_triangles=cohesive.cohesive_triangles,
            cohesive_local_edges=cohesive.cohesive_local_edges,
            cohesive_lengths=cohesive.cohesive_lengths,
            boundary_nodes=cohesive.boundary_nodes,
            boundary_triangles=cohesive.boundary_triangles,
            boundary_local_edges=cohesive.boundary_local_edges,
        )
