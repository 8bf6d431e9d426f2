"""Meshing a particle contour with gmsh (in process, deterministic): :func:`mesh_contour`."""

from __future__ import annotations

import contextlib
import itertools
import logging
import threading
import warnings
from collections.abc import Iterator

import numpy as np

from shapes.polygon import DIAMETER_RANGE

from ..contour import DEFAULT_CORNER_ANGLE, _resampled, normalized_contour, polygon_area
from ..errors import InvalidInputError, MeshingError
from .trimesh import TriMesh

__all__ = ["ALGORITHMS", "MAX_ELEMENTS", "expected_elements", "mesh_contour"]

logger = logging.getLogger("fdem.mesh")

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

