"""Triangle meshes of particles: the :class:`TriMesh` data object and gmsh meshing.

Examples
--------
>>> import numpy as np
>>> import fdem
>>> theta = np.linspace(0.0, 2.0 * np.pi, 2000, endpoint=False)
>>> disc = 0.025 * np.column_stack([np.cos(theta), np.sin(theta)])
>>> mesh = fdem.mesh_contour(disc, 1e-3)
>>> mesh.quality.min_angle > 20.0
True
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import threading
import warnings
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from shapes.polygon import DIAMETER_RANGE

from .contour import DEFAULT_CORNER_ANGLE, _resampled, normalized_contour, polygon_area
from .errors import InvalidInputError, InvalidMeshError, MeshingError

__all__ = ["ALGORITHMS", "DIAMETER_RANGE", "MAX_ELEMENTS", "MeshQuality", "TriMesh",
           "expected_elements", "mesh_contour"]

logger = logging.getLogger(__name__)

#: gmsh 2D algorithms by name (values of the option ``Mesh.Algorithm``).
ALGORITHMS = {"frontal-delaunay": 6, "delaunay": 5, "meshadapt": 1}

#: A mesh whose smallest angle (degrees) is below this is reported with a warning.
POOR_MIN_ANGLE = 15.0

#: A mesh with an edge longer than this times the size is not refined: it is meshed again
#: with Delaunay, or refused.
MAX_EDGE_OVER_SIZE = 2.0

# Largest element size relative to the area-equivalent diameter: coarser than this the
# particle is less than two elements across and the "mesh" is a handful of triangles.
_MAX_SIZE_OVER_DIAMETER = 0.5

#: Expected triangles above which :func:`mesh_contour` refuses to mesh; the expected count
#: is the area over that of an equilateral triangle of the size, ``A / (sqrt(3) size^2 / 4)``
#: (4,500 for the 50 mm particles of seed 003 at 1 mm; a million is about 0.07 mm there).
MAX_ELEMENTS = 1_000_000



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


# --------------------------------------------------------------------------- gmsh


# gmsh keeps global state and is not thread-safe; one lock serialises every use of it
# made by this module (separate processes each have their own gmsh).
_GMSH_LOCK = threading.RLock()
_MODEL_NAMES = itertools.count()


def _gmsh_options(algorithm: int, verbose: bool) -> dict[str, float]:
    """Every gmsh option the mesh depends on, fixed so that results are reproducible.

    Meshing happens in a frame scaled so the element size is 1 (see ``_triangulate``).
    """
    return {
        "General.Terminal": 1.0 if verbose else 0.0,
        "General.Verbosity": 5.0 if verbose else 2.0,
        # One thread: threaded 2D meshing is not reproducible from run to run.
        "General.NumThreads": 1.0,
        "Mesh.MaxNumThreads1D": 1.0,
        "Mesh.MaxNumThreads2D": 1.0,
        "Mesh.Algorithm": float(algorithm),
        "Mesh.AlgorithmSwitchOnFailure": 1.0,
        "Mesh.RandomSeed": 1.0,
        "Mesh.RandomFactor": 1e-9,
        "Mesh.MeshSizeFromPoints": 1.0,
        "Mesh.MeshSizeFromCurvature": 0.0,
        "Mesh.MeshSizeFromParametricPoints": 0.0,
        "Mesh.MeshSizeExtendFromBoundary": 1.0,
        "Mesh.MeshSizeMin": 0.0,
        "Mesh.MeshSizeMax": 1.0,
        "Mesh.MeshSizeFactor": 1.0,
        "Mesh.ElementOrder": 1.0,
        "Mesh.RecombineAll": 0.0,
        "Mesh.SubdivisionAlgorithm": 0.0,
        "Mesh.Smoothing": 1.0,
        "Geometry.Tolerance": 1e-8,
    }


@contextlib.contextmanager
def _gmsh_model(options: dict[str, float]) -> Iterator[list[str]]:
    """A fresh gmsh model with ``options`` set; gmsh left as it was found afterwards.

    If gmsh is not initialised, it is initialised here and finalised on exit, which
    frees everything it allocated. If the caller already runs gmsh, a separate model is
    added and removed, and the options touched are restored. Yields the list that
    collects gmsh's log messages (only in an owned session, where its logger is ours).
    """
    import gmsh

    with _GMSH_LOCK:
        owner = not gmsh.isInitialized()
        if owner:
            # interruptible=False: gmsh's Python wrapper would otherwise replace Python's
            # SIGINT handler and never put it back.
            gmsh.initialize(argv=[], readConfigFiles=False, run=False, interruptible=False)
            saved: dict[str, float] = {}
            previous_model = None
        else:
            saved = {name: gmsh.option.getNumber(name) for name in options}
            previous_model = gmsh.model.getCurrent()
        messages: list[str] = []
        try:
            for name, value in options.items():
                gmsh.option.setNumber(name, value)
            if owner:
                gmsh.logger.start()
            gmsh.model.add(f"fdem-mesh-{next(_MODEL_NAMES)}")
            try:
                yield messages
            finally:
                if owner:
                    messages.extend(gmsh.logger.get())
                    gmsh.logger.stop()
                gmsh.model.remove()
        finally:
            if owner:
                gmsh.finalize()
            else:
                for name, value in saved.items():
                    gmsh.option.setNumber(name, value)
                with contextlib.suppress(Exception):
                    gmsh.model.setCurrent(previous_model)


def _triangulate(
    boundary: np.ndarray, size: float, algorithm: int, verbose: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Mesh the polygon ``boundary`` with gmsh, one boundary element per polygon edge.

    Returns node coordinates and triangles (gmsh's orientation, not yet checked).
    """
    import gmsh

    # gmsh has absolute tolerances (Geometry.Tolerance, Delaunay tolerances); meshing in
    # a frame centred on the particle with the element size as unit makes its behaviour
    # independent of the units and position of the particle.
    centre = boundary.mean(axis=0)
    local = (boundary - centre) / size
    with _gmsh_model(_gmsh_options(algorithm, verbose)) as messages:
        try:
            geo = gmsh.model.geo
            point_tags = [geo.addPoint(x, y, 0.0, 1.0) for x, y in local]
            line_tags = [
                geo.addLine(a, b)
                for a, b in zip(point_tags, np.roll(point_tags, -1).tolist(), strict=True)
            ]
            for tag in line_tags:
                # Exactly one element per boundary edge: the boundary is ours, not gmsh's.
                geo.mesh.setTransfiniteCurve(tag, 2)
            loop = geo.addCurveLoop(line_tags)
            geo.addPlaneSurface([loop])
            geo.synchronize()
            gmsh.model.mesh.generate(2)
            node_tags, coordinates, _ = gmsh.model.mesh.getNodes()
            corner_tags, corner_coordinates, _ = gmsh.model.mesh.getNodes(dim=0)
            _, triangle_nodes = gmsh.model.mesh.getElementsByType(2)
        except Exception as error:  # gmsh raises bare Exception with its last message
            tail = "; ".join(messages[-5:])
            raise MeshingError(f"gmsh failed to mesh the particle: {error}. {tail}") from error
        finally:
            for message in messages:
                logger.debug("gmsh: %s", message)
    node_tags = np.asarray(node_tags, dtype=np.int64)
    order = np.argsort(node_tags)
    index_of_tag = np.full(node_tags.max() + 1, -1, dtype=np.int64)
    index_of_tag[node_tags[order]] = np.arange(len(node_tags))
    points = np.asarray(coordinates, dtype=np.float64).reshape(-1, 3)[order, :2] * size + centre
    # Boundary nodes sit on gmsh's geometry points, whose local coordinates are ours bit
    # for bit; put back the exact boundary coordinates the scaling round trip rounded.
    corner_local = np.asarray(corner_coordinates, dtype=np.float64).reshape(-1, 3)[:, :2]
    key = local[:, 0] + 1j * local[:, 1]
    by_key = np.argsort(key)
    found = by_key[np.searchsorted(key[by_key], corner_local[:, 0] + 1j * corner_local[:, 1])]
    if not np.array_equal(local[found], corner_local):
        raise MeshingError("gmsh moved boundary nodes")
    points[index_of_tag[np.asarray(corner_tags, dtype=np.int64)]] = boundary[found]
    triangles = index_of_tag[np.asarray(triangle_nodes, dtype=np.int64).reshape(-1, 3)]
    if len(triangles) == 0 or np.any(triangles < 0):
        raise MeshingError("gmsh returned no triangles or triangles on unknown nodes")
    return points, triangles


def _meshed(boundary: np.ndarray, size: float, algorithm: str, verbose: bool) -> TriMesh:
    node_points, triangles = _triangulate(boundary, size, ALGORITHMS[algorithm], verbose)
    mesh = TriMesh(node_points, triangles).compacted()
    if mesh.quality.n_boundary_edges != len(boundary):
        raise MeshingError(
            f"gmsh changed the boundary: {mesh.quality.n_boundary_edges} boundary edges "
            f"instead of {len(boundary)}"
        )
    return mesh


def expected_elements(area: float, size: float) -> float:
    """Triangles a mesh of edge length ``size`` is expected to have over ``area``:
    ``A / (sqrt(3) size^2 / 4)``, the count of equilateral triangles (gmsh's meshes come
    within about 10 % of it)."""
    return float(area) / (0.25 * np.sqrt(3.0) * float(size) ** 2)


def _check_size(area: float, diameter: float, size: float) -> None:
    """Refuse a mesh of more than :data:`MAX_ELEMENTS` triangles before gmsh is entered;
    warn for a particle outside :data:`DIAMETER_RANGE`."""
    low, high = DIAMETER_RANGE
    hint = ("if the contour is in millimetres, divide it by 1000 (fdem works in metres)"
            if diameter > high else "lengths are in metres")
    units = f"; the particle is {diameter:.3g} m across: {hint}" if diameter > high else ""
    count = expected_elements(area, size)
    if count > MAX_ELEMENTS:
        raise InvalidInputError(
            f"size {size:.3g} m would make about {count:,.0f} triangles over the particle's "
            f"{area:.3g} m^2, more than the {MAX_ELEMENTS:,} fdem.mesh.MAX_ELEMENTS allows"
            f"{units}; otherwise use a larger size")
    if not low <= diameter <= high:
        warnings.warn(
            f"the particle is {diameter:.3g} m across (area-equivalent diameter), outside "
            f"{low:g}-{high:g} m (fdem.mesh.DIAMETER_RANGE): {hint}",
            UserWarning, stacklevel=3)


def mesh_contour(
    contour: np.ndarray,
    size: float,
    *,
    preserve_area: bool = True,
    corner_angle: float = DEFAULT_CORNER_ANGLE,
    algorithm: str = "frontal-delaunay",
    verbose: bool = False,
) -> TriMesh:
    """Mesh the inside of a closed contour with triangles of edge length about ``size``.

    Parameters
    ----------
    contour : (n, 2) array_like
        Closed polygon in metres (closed implicitly; any orientation; see
        :func:`fdem.contour.normalized_contour`).
    size : float
        Target edge length in metres.
    preserve_area : bool
        Offset the resampled boundary so the meshed area equals the contour's area.
    corner_angle : float
        Contour vertices turning by at least this angle (degrees) are kept as boundary
        nodes (see :func:`fdem.contour.resampled_contour`).
    algorithm : {"frontal-delaunay", "delaunay", "meshadapt"}
        gmsh 2D algorithm.
    verbose : bool
        Let gmsh print its progress to the terminal.

    Returns
    -------
    TriMesh
        Counter-clockwise triangles; every node is used.

    Warns
    -----
    UserWarning
        If the particle's area-equivalent diameter lies outside :data:`DIAMETER_RANGE`
        (a contour and a size both in millimetres give a normal count but a 50 m particle).

    Raises
    ------
    InvalidContourError
        If the contour is open, self-intersecting, non-finite or too thin for ``size``.
    InvalidInputError
        If ``size`` is not positive and finite, exceeds half the particle's
        area-equivalent diameter, or would make more than :data:`MAX_ELEMENTS` triangles
        (:func:`expected_elements`; checked before gmsh is entered, with a hint when the
        contour looks like millimetres).
    MeshingError
        If gmsh fails, or leaves an edge longer than twice ``size`` with both the asked
        algorithm and Delaunay (an unrefined mesh, see the notes).

    Notes
    -----
    The boundary is resampled by :func:`fdem.contour.resampled_contour` at spacing at
    most ``size`` (cut at corners, equal arcs in between, area restored by a normal
    offset); gmsh then meshes that polygon with exactly one element per edge and sizes
    ``size`` inside (Frontal-Delaunay by default). gmsh runs in-process, silent unless
    ``verbose``, single-threaded with a fixed random seed so the same input gives the
    same mesh. Frontal-Delaunay can stop refining behind a boundary rippled below the
    size; a mesh with an edge longer than twice the size is then made with Delaunay
    (with a warning), or refused. Each call initialises and finalises gmsh (or, if the
    caller has a gmsh session open, adds and removes its own model), so nothing
    accumulates over thousands of calls.
    """
    points = normalized_contour(contour)
    if isinstance(size, bool) or not isinstance(size, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"size must be a number, got {type(size).__name__}")
    size = float(size)
    if not (np.isfinite(size) and size > 0.0):
        raise InvalidInputError(f"size must be a positive finite length, got {size!r}")
    area = polygon_area(points)
    diameter = float(np.sqrt(4.0 * area / np.pi))
    if size > _MAX_SIZE_OVER_DIAMETER * diameter:
        raise InvalidInputError(
            f"size {size:.3g} m is too large for a particle of area-equivalent diameter "
            f"{diameter:.3g} m; it must be at most {_MAX_SIZE_OVER_DIAMETER:g} times the diameter"
        )
    if algorithm not in ALGORITHMS:
        raise InvalidInputError(f"algorithm must be one of {sorted(ALGORITHMS)}, got {algorithm!r}")
    _check_size(area, diameter, size)

    boundary = _resampled(points, size, float(corner_angle), preserve_area)
    mesh = _meshed(boundary, size, algorithm, verbose)
    if mesh.quality.edge_length_max > MAX_EDGE_OVER_SIZE * size and algorithm != "delaunay":
        # frontal-Delaunay can stop refining behind a boundary rippled below the size
        # (seen: 340 triangles with 49 mm edges at 1 mm); Delaunay refines it
        logger.warning(
            "gmsh %s left edges of %.3g m at size %.3g m; meshing again with delaunay",
            algorithm, mesh.quality.edge_length_max, size)
        mesh = _meshed(boundary, size, "delaunay", verbose)
    if mesh.quality.edge_length_max > MAX_EDGE_OVER_SIZE * size:
        raise MeshingError(
            f"gmsh left edges of {mesh.quality.edge_length_max:.3g} m, more than "
            f"{MAX_EDGE_OVER_SIZE:g} times the size {size:.3g} m: the mesh is not refined; "
            "smooth the contour below the mesh size or try another algorithm")
    quality = mesh.quality
    logger.debug(
        "meshed contour (%d vertices, boundary %d) at size %.3g: %s; area error %.2e",
        len(points),
        len(boundary),
        size,
        quality,
        quality.area / area - 1.0,
    )
    if quality.min_angle < POOR_MIN_ANGLE:
        logger.warning(
            "mesh at size %.3g has a smallest angle of %.1f degrees", size, quality.min_angle
        )
    # the size it was made at travels with it: near a boundary rippled below the size gmsh
    # refines, and the median edge can be half the size (python -m studies stability)
    object.__setattr__(mesh, "size", size)
    return mesh
