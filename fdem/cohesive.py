"""Zero-thickness cohesive elements on every internal edge of a triangle mesh.

Examples
--------
>>> import numpy as np
>>> import fdem
>>> square = np.array([[0.0, 0.0], [1e-2, 0.0], [1e-2, 1e-2], [0.0, 1e-2]])
>>> mesh = fdem.mesh_contour(square, 2e-3)
>>> cohesive = fdem.insert_cohesive(mesh)
>>> cohesive.n_cohesive == int((~mesh.is_boundary_edge).sum())
True
>>> points = cohesive.points
>>> bool(np.all(points[cohesive.cohesive_side_a] == points[cohesive.cohesive_side_b]))
True
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .errors import InvalidInputError, InvalidMeshError
from .mesh import TriMesh, _frozen

__all__ = ["CohesiveMesh", "insert_cohesive"]


def _next_half_edge(half_edge: np.ndarray) -> np.ndarray:
    """Half-edge (equivalently, corner) after ``half_edge`` in its triangle."""
    local = half_edge % 3
    return half_edge - local + (local + 1) % 3


@dataclass(frozen=True, eq=False, repr=False)
class CohesiveMesh:
    """Triangles with their own nodes, tied by 4-node cohesive elements on internal edges.

    Node ``c m + t`` is corner ``c`` of triangle ``t`` (of ``m``; corner-major, so that
    the solver reads each corner's coordinates for all triangles in consecutive
    entries; the solver also runs meshes numbered otherwise). Every internal edge of the
    original mesh, from original node ``a`` to ``b`` with ``a < b``, carries one cohesive
    element between the triangle ``T_A`` on its left (where the edge runs a -> b
    counter-clockwise) and ``T_B`` on its right (where it runs b -> a).

    Parameters
    ----------
    points : (3 m, 2) float64
        Node coordinates (each original node repeated once per triangle using it).
    triangles : (m, 3) int64
        Counter-clockwise triangles; row ``t`` is ``t, m + t, 2 m + t``.
    original_node : (3 m,) int64
        Node of the original mesh that each node duplicates.
    cohesive_side_a, cohesive_side_b : (k, 2) int64
        Nodes ``(a, b)`` of the cohesive element on side A (in ``T_A``) and on side B
        (in ``T_B``), both ordered along the reference tangent ``a -> b``. So
        ``(side_a[:, 0], side_b[:, 0])`` and ``(side_a[:, 1], side_b[:, 1])`` are the two
        pairs of coincident nodes.
    cohesive_triangles : (k, 2) int64
        ``T_A, T_B``.
    cohesive_local_edges : (k, 2) int64
        Local edge of the element's edge in ``T_A`` and in ``T_B`` (local edge ``j`` runs
        from corner ``j`` to corner ``(j + 1) % 3``).
    cohesive_lengths : (k,) float64
        Reference length ``|x_b - x_a|``.
    boundary_nodes : (nb, 2) int64
        Nodes of each boundary edge, ordered with the particle on the left (the outer
        boundary runs counter-clockwise).
    boundary_triangles, boundary_local_edges : (nb,) int64
        Triangle and local edge of each boundary edge.
    size : float or None
        The size the mesh was made at (that of the :class:`TriMesh` it came from), m.

    Notes
    -----
    Orientation: with the tangent ``t = (x_b - x_a) / L`` the element normal is
    ``n = (t_y, -t_x)``, ``t`` turned clockwise by 90 degrees, which points from side A
    into side B. The opening is ``delta = u_B - u_A`` (at either node pair), its normal
    part ``delta . n`` positive when the faces separate, its shear part ``delta . t``.
    """

    points: np.ndarray
    triangles: np.ndarray
    original_node: np.ndarray
    cohesive_side_a: np.ndarray
    cohesive_side_b: np.ndarray
    cohesive_triangles: np.ndarray
    cohesive_local_edges: np.ndarray
    cohesive_lengths: np.ndarray
    boundary_nodes: np.ndarray
    boundary_triangles: np.ndarray
    boundary_local_edges: np.ndarray
    size: float | None = None

    def __post_init__(self) -> None:
        fields = {
            "points": (np.float64, 2),
            "triangles": (np.int64, 3),
            "original_node": (np.int64, None),
            "cohesive_side_a": (np.int64, 2),
            "cohesive_side_b": (np.int64, 2),
            "cohesive_triangles": (np.int64, 2),
            "cohesive_local_edges": (np.int64, 2),
            "cohesive_lengths": (np.float64, None),
            "boundary_nodes": (np.int64, 2),
            "boundary_triangles": (np.int64, None),
            "boundary_local_edges": (np.int64, None),
        }
        for name, (dtype, columns) in fields.items():
            object.__setattr__(self, name, _frozen(getattr(self, name), dtype, name, columns))
        n_nodes = len(self.points)
        if len(self.original_node) != n_nodes:
            raise InvalidMeshError(
                f"original_node has {len(self.original_node)} entries for {n_nodes} points"
            )
        k = len(self.cohesive_side_a)
        for name in ("cohesive_side_b", "cohesive_triangles", "cohesive_local_edges"):
            if len(getattr(self, name)) != k:
                raise InvalidMeshError(f"{name} has {len(getattr(self, name))} rows, expected {k}")
        if len(self.cohesive_lengths) != k:
            raise InvalidMeshError(f"cohesive_lengths has {len(self.cohesive_lengths)} entries")
        nb = len(self.boundary_nodes)
        if len(self.boundary_triangles) != nb or len(self.boundary_local_edges) != nb:
            raise InvalidMeshError("boundary arrays differ in length")
        for name in ("triangles", "cohesive_side_a", "cohesive_side_b", "boundary_nodes"):
            array = getattr(self, name)
            if array.size and (array.min() < 0 or array.max() >= n_nodes):
                raise InvalidMeshError(f"{name} indexes nodes outside 0..{n_nodes - 1}")

    def __repr__(self) -> str:
        return (
            f"CohesiveMesh(n_nodes={self.n_nodes}, n_triangles={self.n_triangles}, "
            f"n_cohesive={self.n_cohesive}, n_boundary_edges={len(self.boundary_nodes)})"
        )

    @property
    def n_nodes(self) -> int:
        """Number of (duplicated) nodes, 3 per triangle."""
        return len(self.points)

    @property
    def n_triangles(self) -> int:
        """Number of triangles."""
        return len(self.triangles)

    @property
    def n_cohesive(self) -> int:
        """Number of cohesive elements (internal edges of the original mesh)."""
        return len(self.cohesive_side_a)

    @cached_property
    def n_original_nodes(self) -> int:
        """Number of nodes of the original mesh."""
        return int(self.original_node.max()) + 1

    @cached_property
    def cohesive_nodes(self) -> np.ndarray:
        """(k, 4) nodes ``a_A, b_A, b_B, a_B``: the COH2D4 / VTK quad order."""
        result = np.column_stack([self.cohesive_side_a, self.cohesive_side_b[:, ::-1]])
        result.flags.writeable = False
        return result

    @cached_property
    def cohesive_midpoints(self) -> np.ndarray:
        """(k, 2) reference midpoints of the cohesive elements' faces."""
        side_a = self.cohesive_side_a
        result = 0.5 * (self.points[side_a[:, 0]] + self.points[side_a[:, 1]])
        result.flags.writeable = False
        return result

    @cached_property
    def cohesive_tangents(self) -> np.ndarray:
        """(k, 2) unit reference tangents ``(x_b - x_a) / L``."""
        side_a = self.cohesive_side_a
        result = (self.points[side_a[:, 1]] - self.points[side_a[:, 0]]) / self.cohesive_lengths[
            :, None
        ]
        result.flags.writeable = False
        return result

    @cached_property
    def cohesive_normals(self) -> np.ndarray:
        """(k, 2) unit reference normals, pointing from side A into side B."""
        tangent = self.cohesive_tangents
        result = np.column_stack([tangent[:, 1], -tangent[:, 0]])
        result.flags.writeable = False
        return result

    @cached_property
    def original_edges(self) -> np.ndarray:
        """(k, 2) original nodes ``(a, b)`` of each cohesive element, ``a < b``."""
        return self.original_node[self.cohesive_side_a]

    @cached_property
    def solid(self) -> TriMesh:
        """The triangles on their own (duplicated) nodes, as a :class:`TriMesh`."""
        return TriMesh(self.points, self.triangles)

    def node_clusters(self, failed: np.ndarray | None = None) -> np.ndarray:
        """(n,) int64 label of each node's cluster: the nodes joined through the node pairs
        of the cohesive elements not ``failed`` ((k,) bool; none failed by default).

        With every element intact the clusters are the original nodes (the copies of a
        corner are joined around its fan of triangles); a corner whose fan has failed
        between two of its triangles splits into clusters."""
        keep = (np.ones(self.n_cohesive, dtype=bool) if failed is None
                else ~np.asarray(failed, dtype=bool))
        a = self.cohesive_side_a[keep].ravel()
        b = self.cohesive_side_b[keep].ravel()
        graph = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(self.n_nodes, self.n_nodes))
        return connected_components(graph, directed=False)[1].astype(np.int64)

    def merged(self) -> TriMesh:
        """The original mesh, rebuilt by merging duplicated nodes through ``original_node``."""
        n_original = self.n_original_nodes
        if np.any(np.bincount(self.original_node, minlength=n_original) == 0):
            raise InvalidMeshError("original_node does not cover every original node")
        points = np.empty((n_original, 2), dtype=np.float64)
        points[self.original_node] = self.points
        return TriMesh(points, self.original_node[self.triangles], size=self.size)


def insert_cohesive(mesh: TriMesh) -> CohesiveMesh:
    """Give every triangle its own nodes and put a cohesive element on every internal edge.

    Parameters
    ----------
    mesh : TriMesh
        Manifold mesh whose nodes are all used by triangles (see :meth:`TriMesh.compacted`).

    Returns
    -------
    CohesiveMesh
        Cohesive elements in the order of ``mesh.edges`` (sorted original node pairs).

    Raises
    ------
    InvalidInputError
        If ``mesh`` is not a :class:`TriMesh`.
    InvalidMeshError
        If an edge has more than two triangles, two triangles on the same side of an edge,
        or a node is used by no triangle.

    Notes
    -----
    Fully vectorised: the half-edges are sorted by their undirected node pair
    (:attr:`TriMesh.edges`); an edge with two half-edges is internal, and the half-edge
    running from its lower to its higher node id belongs to side A. Half-edge ``3 t + j``
    starts at corner ``j`` of triangle ``t``, which is the duplicated node ``j m + t``.
    """
    if not isinstance(mesh, TriMesh):
        raise InvalidInputError(f"insert_cohesive needs a TriMesh, got {type(mesh).__name__}")
    if np.any(np.bincount(mesh.triangles.ravel(), minlength=mesh.n_nodes) == 0):
        raise InvalidMeshError(
            "the mesh has nodes used by no triangle; call mesh.compacted() first"
        )
    topology = mesh._topology
    m = mesh.n_triangles
    internal = (topology.forward >= 0) & (topology.backward >= 0)
    half_a = topology.forward[internal]  # runs a -> b in T_A
    half_b = topology.backward[internal]  # runs b -> a in T_B

    def node(half_edge):
        """The duplicated node a half-edge starts from."""
        return (half_edge % 3) * m + half_edge // 3

    side_a = np.column_stack([node(half_a), node(_next_half_edge(half_a))])
    side_b = np.column_stack([node(_next_half_edge(half_b)), node(half_b)])

    original_node = np.ascontiguousarray(mesh.triangles.T).ravel()
    points = mesh.points[original_node]
    lengths = np.linalg.norm(points[side_a[:, 1]] - points[side_a[:, 0]], axis=1)

    boundary = ~internal
    half_boundary = np.where(topology.forward >= 0, topology.forward, topology.backward)[boundary]
    return CohesiveMesh(
        points=points,
        triangles=np.ascontiguousarray(np.arange(3 * m, dtype=np.int64).reshape(3, m).T),
        original_node=original_node,
        cohesive_side_a=side_a,
        cohesive_side_b=side_b,
        cohesive_triangles=np.column_stack([half_a // 3, half_b // 3]),
        cohesive_local_edges=np.column_stack([half_a % 3, half_b % 3]),
        cohesive_lengths=lengths,
        boundary_nodes=np.column_stack([node(half_boundary), node(_next_half_edge(half_boundary))]),
        boundary_triangles=half_boundary // 3,
        boundary_local_edges=half_boundary % 3,
        size=mesh.size,
    )
