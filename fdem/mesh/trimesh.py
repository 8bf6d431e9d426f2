"""The :class:`TriMesh` data object of a particle and its :class:`MeshQuality`."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from ..errors import InvalidMeshError

__all__ = ["MeshQuality", "TriMesh"]


def _frozen(array: np.ndarray, dtype: type, name: str, columns: int | None) -> np.ndarray:
    """Return ``array`` as a read-only C-contiguous array of ``dtype``, shape-checked.

    A read-only *view* is returned when no copy is needed, so the caller's own array
    stays writeable.
    """
    try:
        source = np.asarray(array)
    except (TypeError, ValueError) as error:
        raise InvalidMeshError(f"{name} is not a numeric array: {error}") from None
    if (
        np.issubdtype(dtype, np.integer)
        and source.size
        and not np.issubdtype(source.dtype, np.integer)
    ):
        raise InvalidMeshError(f"{name} must hold integers, got dtype {source.dtype}")
    if columns is None:
        if source.ndim != 1:
            raise InvalidMeshError(f"{name} must be one-dimensional, got shape {source.shape}")
    elif source.ndim != 2 or source.shape[1] != columns:
        raise InvalidMeshError(f"{name} must have shape (n, {columns}), got {source.shape}")
    result = np.ascontiguousarray(source, dtype=dtype).view()
    result.flags.writeable = False
    return result


def _angles_at_corners(corners: np.ndarray) -> np.ndarray:
    """Interior angles (radians) at the three corners of triangles given as (m, 3, 2)."""
    forward = np.roll(corners, -1, axis=1) - corners
    backward = np.roll(corners, 1, axis=1) - corners
    cross = forward[..., 0] * backward[..., 1] - forward[..., 1] * backward[..., 0]
    dot = np.einsum("ijk,ijk->ij", forward, backward)
    return np.arctan2(np.abs(cross), dot)


class _EdgeTopology(NamedTuple):
    """Unique edges and the half-edges that make them (see :attr:`TriMesh.edges`).

    Half-edge ``h = 3 t + j`` is local edge ``j`` of triangle ``t``, from its node ``j`` to
    node ``(j + 1) % 3``; in a counter-clockwise triangle the interior is on its left.
    """

    edges: np.ndarray  # (ne, 2) node ids, lower id first
    forward: np.ndarray  # (ne,) half-edge running lower -> higher id, or -1
    backward: np.ndarray  # (ne,) half-edge running higher -> lower id, or -1
    half_edge_edge: np.ndarray  # (3 m,) edge of every half-edge


@dataclass(frozen=True)
class MeshQuality:
    """Quality figures of a triangle mesh.

    Angles are in degrees, lengths in the mesh's units (metres). The aspect ratio of a
    triangle is ``R / (2 r)`` with ``R`` its circumradius and ``r`` its inradius:
    1 for an equilateral triangle, growing without bound as it flattens.
    """

    n_nodes: int
    n_triangles: int
    n_edges: int
    n_boundary_edges: int
    area: float
    min_angle: float
    max_angle: float
    mean_min_angle: float
    worst_aspect_ratio: float
    mean_aspect_ratio: float
    edge_length_min: float
    edge_length_mean: float
    edge_length_max: float
    edge_length_std: float

    def as_dict(self) -> dict[str, float]:
        """Figures as a plain dict (for tables and logs)."""
        return asdict(self)

    def __str__(self) -> str:
        return (
            f"{self.n_nodes} nodes, {self.n_triangles} triangles, area {self.area:.6g}; "
            f"angles {self.min_angle:.1f}-{self.max_angle:.1f} deg "
            f"(mean smallest {self.mean_min_angle:.1f}); aspect ratio worst "
            f"{self.worst_aspect_ratio:.3f}, mean {self.mean_aspect_ratio:.3f}; edge length "
            f"{self.edge_length_min:.3g}/{self.edge_length_mean:.3g}/{self.edge_length_max:.3g} "
            f"(min/mean/max), std {self.edge_length_std:.3g}"
        )


@dataclass(frozen=True, eq=False, repr=False)
class TriMesh:
    """A 2D mesh of linear triangles.

    Parameters
    ----------
    points : (n, 2) array_like of float
        Node coordinates in metres; stored as read-only float64, C-contiguous.
    triangles : (m, 3) array_like of int
        Node indices of each triangle; stored as read-only int64. Clockwise triangles
        are reoriented counter-clockwise.
    size : float, optional
        The target edge length the mesh was made at (:func:`mesh_contour` sets it), m;
        None when unknown. :func:`fdem.compression_scene` takes it as the mesh size.

    Raises
    ------
    InvalidMeshError
        (a ``ValueError``) on bad shapes, non-finite coordinates, indices out of range,
        or triangles of zero area.

    Notes
    -----
    Derived topology (edges, boundary, quality) is computed on first use and cached.
    Local edge ``j`` of a triangle runs from its node ``j`` to node ``(j + 1) % 3``.
    """

    points: np.ndarray
    triangles: np.ndarray
    size: float | None = None

    def __post_init__(self) -> None:
        if self.size is not None:
            if (isinstance(self.size, bool) or not isinstance(self.size, int | float | np.number)
                    or not (np.isfinite(self.size) and self.size > 0.0)):
                raise InvalidMeshError(f"size must be a positive finite length or None, got "
                                       f"{self.size!r}")
            object.__setattr__(self, "size", float(self.size))
        points = _frozen(self.points, np.float64, "points", 2)
        triangles = _frozen(self.triangles, np.int64, "triangles", 3)
        if len(triangles) == 0:
            raise InvalidMeshError("a mesh needs at least one triangle")
        if not np.all(np.isfinite(points)):
            raise InvalidMeshError("points has non-finite coordinates")
        if triangles.min() < 0 or triangles.max() >= len(points):
            raise InvalidMeshError(
                f"triangles index nodes {triangles.min()}..{triangles.max()}, "
                f"but there are {len(points)} points"
            )
        areas = self._signed_areas(points, triangles)
        if np.any(areas == 0.0):
            bad = np.flatnonzero(areas == 0.0)
            raise InvalidMeshError(
                f"{len(bad)} triangles have zero area (first: triangle {bad[0]})"
            )
        if np.any(areas < 0):
            flipped = areas < 0
            triangles = triangles.copy()
            triangles[flipped] = triangles[flipped][:, [0, 2, 1]]
            triangles.flags.writeable = False
            areas = np.abs(areas)
        areas.flags.writeable = False
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "triangles", triangles)
        # Computed anyway for the orientation check: seed the cached property.
        self.__dict__["triangle_areas"] = areas

    def __repr__(self) -> str:
        return f"TriMesh(n_nodes={self.n_nodes}, n_triangles={self.n_triangles})"

    @staticmethod
    def _signed_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
        p0 = points[triangles[:, 0]]
        u = points[triangles[:, 1]] - p0
        v = points[triangles[:, 2]] - p0
        return 0.5 * (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return len(self.points)

    @property
    def n_triangles(self) -> int:
        """Number of triangles."""
        return len(self.triangles)

    @cached_property
    def triangle_areas(self) -> np.ndarray:
        """(m,) areas of the triangles (positive)."""
        return np.abs(self._signed_areas(self.points, self.triangles))

    @cached_property
    def area(self) -> float:
        """Total area of the mesh."""
        return float(self.triangle_areas.sum())

    @cached_property
    def _topology(self) -> _EdgeTopology:
        n_nodes = len(self.points)
        start = self.triangles.ravel()
        end = self.triangles[:, [1, 2, 0]].ravel()
        low = np.minimum(start, end)
        high = np.maximum(start, end)
        key = low * n_nodes + high
        order = np.argsort(key, kind="stable")
        sorted_key = key[order]
        first = np.concatenate([[True], sorted_key[1:] != sorted_key[:-1]])
        group = np.cumsum(first) - 1
        counts = np.bincount(group)
        if counts.max() > 2:
            bad = order[np.flatnonzero(first)[np.argmax(counts)]]
            raise InvalidMeshError(
                f"non-manifold mesh: {int(np.sum(counts > 2))} edges are shared by more than "
                f"two triangles (first: nodes {low[bad]}-{high[bad]})"
            )
        head = order[first]
        paired = counts == 2
        second = np.full(len(head), -1, dtype=np.int64)
        second[paired] = order[np.flatnonzero(first)[paired] + 1]
        is_forward = start < end
        head_forward = is_forward[head]
        if np.any(paired & (head_forward == is_forward[np.maximum(second, 0)])):
            raise InvalidMeshError(
                "inconsistent mesh: two triangles on the same side of an edge (folded or "
                "overlapping triangles)"
            )
        forward = np.where(head_forward, head, second)
        backward = np.where(head_forward, second, head)
        half_edge_edge = np.empty(len(key), dtype=np.int64)
        half_edge_edge[order] = group
        edges = np.column_stack([low[head], high[head]])
        for array in (edges, forward, backward, half_edge_edge):
            array.flags.writeable = False
        return _EdgeTopology(edges, forward, backward, half_edge_edge)

    @property
    def edges(self) -> np.ndarray:
        """(ne, 2) unique edges as node pairs, lower node id first, sorted."""
        return self._topology.edges

    @cached_property
    def triangle_edges(self) -> np.ndarray:
        """(m, 3) edge index of each local edge of each triangle."""
        result = self._topology.half_edge_edge.reshape(-1, 3)
        return result

    @cached_property
    def edge_triangles(self) -> np.ndarray:
        """(ne, 2) triangles on the left and on the right of each edge (low -> high), or -1."""
        topology = self._topology
        half_edges = np.column_stack([topology.forward, topology.backward])
        result = np.where(half_edges >= 0, half_edges // 3, -1)
        result.flags.writeable = False
        return result

    @cached_property
    def is_boundary_edge(self) -> np.ndarray:
        """(ne,) True for edges with a triangle on one side only."""
        topology = self._topology
        result = (topology.forward < 0) | (topology.backward < 0)
        result.flags.writeable = False
        return result

    @cached_property
    def boundary_edges(self) -> np.ndarray:
        """(nb, 2) boundary edges as directed node pairs, with the mesh on their left.

        So the outer boundary runs counter-clockwise and holes clockwise.
        """
        topology = self._topology
        half_edge = np.where(topology.forward >= 0, topology.forward, topology.backward)
        half_edge = half_edge[self.is_boundary_edge]
        start = self.triangles.ravel()[half_edge]
        end = self.triangles[:, [1, 2, 0]].ravel()[half_edge]
        result = np.column_stack([start, end])
        result.flags.writeable = False
        return result

    @cached_property
    def boundary_loops(self) -> tuple[np.ndarray, ...]:
        """Closed boundary loops as node index arrays, longest first.

        Each loop lists its nodes once, in the direction of :attr:`boundary_edges`.

        Raises
        ------
        InvalidMeshError
            If a node has more than one outgoing boundary edge (two loops touching).
        """
        directed = self.boundary_edges
        successor = np.full(len(self.points), -1, dtype=np.int64)
        if len(np.unique(directed[:, 0])) != len(directed):
            raise InvalidMeshError("boundary is pinched: a node starts two boundary edges")
        successor[directed[:, 0]] = directed[:, 1]
        unvisited = np.zeros(len(self.points), dtype=bool)
        unvisited[directed[:, 0]] = True
        loops = []
        # Walk the successor links: one step per boundary node, O(sqrt(m)) for a particle.
        for seed in directed[:, 0]:
            if not unvisited[seed]:
                continue
            loop = []
            node = int(seed)
            while unvisited[node]:
                unvisited[node] = False
                loop.append(node)
                node = int(successor[node])
            loops.append(np.asarray(loop, dtype=np.int64))
        loops.sort(key=len, reverse=True)
        return tuple(loops)

    @cached_property
    def triangle_min_angles(self) -> np.ndarray:
        """(m,) smallest interior angle of each triangle, in degrees."""
        return np.degrees(_angles_at_corners(self.points[self.triangles]).min(axis=1))

    @cached_property
    def triangle_aspect_ratios(self) -> np.ndarray:
        """(m,) aspect ratio ``R / (2 r)`` of each triangle (1 when equilateral).

        With edge lengths ``a, b, c`` and area ``A``: ``R = a b c / (4 A)``,
        ``r = 2 A / (a + b + c)``, so ``R / (2 r) = a b c (a + b + c) / (16 A^2)``.
        """
        corners = self.points[self.triangles]
        lengths = np.linalg.norm(np.roll(corners, -1, axis=1) - corners, axis=2)
        return lengths.prod(axis=1) * lengths.sum(axis=1) / (16.0 * self.triangle_areas**2)

    @cached_property
    def edge_lengths(self) -> np.ndarray:
        """(ne,) length of each edge of :attr:`edges`."""
        edges = self.edges
        return np.linalg.norm(self.points[edges[:, 1]] - self.points[edges[:, 0]], axis=1)

    @cached_property
    def quality(self) -> MeshQuality:
        """Quality figures: angles, aspect ratios, edge-length statistics."""
        angles = np.degrees(_angles_at_corners(self.points[self.triangles]))
        aspect = self.triangle_aspect_ratios
        lengths = self.edge_lengths
        return MeshQuality(
            n_nodes=self.n_nodes,
            n_triangles=self.n_triangles,
            n_edges=len(lengths),
            n_boundary_edges=int(self.is_boundary_edge.sum()),
            area=self.area,
            min_angle=float(angles.min()),
            max_angle=float(angles.max()),
            mean_min_angle=float(angles.min(axis=1).mean()),
            worst_aspect_ratio=float(aspect.max()),
            mean_aspect_ratio=float(aspect.mean()),
            edge_length_min=float(lengths.min()),
            edge_length_mean=float(lengths.mean()),
            edge_length_max=float(lengths.max()),
            edge_length_std=float(lengths.std()),
        )

    def compacted(self) -> TriMesh:
        """The same mesh without nodes that no triangle uses, nodes kept in order."""
        used = np.zeros(len(self.points), dtype=bool)
        used[self.triangles.ravel()] = True
        if used.all():
            return self
        new_index = np.cumsum(used) - 1
        return TriMesh(self.points[used], new_index[self.triangles])


