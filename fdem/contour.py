"""Boundary resampling of particle contours for meshing.

Validation, area and intersection tests of contours live in :mod:`shapes.polygon`;
:func:`normalized_contour` here only re-raises its errors as
:class:`fdem.InvalidContourError`.

The boundary that gmsh meshes is not the raw contour but :func:`resampled_contour`: a
polygon whose edges are at most the target element size long. gmsh gives every
geometric segment at least one element, so a boundary sampled finer than the element
size (say the 2000 vertices of a rough Fourier particle, 0.08 mm apart on a 50 mm
particle) would force boundary elements far smaller than the size asked for.
"""

from __future__ import annotations

import bisect
import logging

import numpy as np

from shapes import polygon
from shapes.polygon import cross, intersecting_segments, polygon_area

from .errors import InvalidContourError

__all__ = [
    "DEFAULT_CORNER_ANGLE",
    "intersecting_segments",
    "normalized_contour",
    "polygon_area",
    "resampled_contour",
]

logger = logging.getLogger(__name__)

#: Turning angle (degrees) above which a contour vertex is kept as a corner when resampling.
DEFAULT_CORNER_ANGLE = 30.0


def normalized_contour(contour: np.ndarray) -> np.ndarray:
    """:func:`shapes.polygon.normalized_contour`, raising :class:`fdem.InvalidContourError`."""
    try:
        return polygon.normalized_contour(contour)
    except polygon.InvalidContourError as error:
        raise InvalidContourError(str(error)) from None


def _corner_vertices(
    points: np.ndarray, arc: np.ndarray, spacing: float, corner_angle: float
) -> np.ndarray:
    """Vertices kept as corners: sharpest first, no two closer than ``spacing`` along the arc."""
    incoming = points - np.roll(points, 1, axis=0)
    outgoing = np.roll(points, -1, axis=0) - points
    turning = np.abs(
        np.arctan2(cross(incoming, outgoing), np.einsum("ij,ij->i", incoming, outgoing))
    )
    candidates = np.flatnonzero(turning >= np.radians(corner_angle))
    if len(candidates) == 0:
        return candidates
    candidates = candidates[np.argsort(-turning[candidates], kind="stable")]
    perimeter = arc[-1]
    kept_arc: list[float] = []
    kept: list[int] = []
    # Greedy suppression: a loop over corner candidates (a few per particle), not elements.
    for vertex in candidates:
        s = float(arc[vertex])
        k = bisect.bisect_left(kept_arc, s)
        neighbours = [kept_arc[k % len(kept_arc)], kept_arc[k - 1]] if kept_arc else []
        if all(min(abs(s - t), perimeter - abs(s - t)) >= spacing for t in neighbours):
            kept_arc.insert(k, s)
            kept.insert(k, int(vertex))
    return np.asarray(kept, dtype=np.int64)


def _area_preserving_offset(polygon: np.ndarray, target_area: float) -> np.ndarray:
    """Move every vertex by one distance along its bisector normal to match ``target_area``.

    The area of ``p_i + delta m_i`` is quadratic in ``delta``,
    ``A(delta) = A0 + B delta + C delta^2`` with ``B = 1/2 sum(m_i x p_i+1 + p_i x m_i+1)``
    and ``C = 1/2 sum(m_i x m_i+1)``; the root nearest zero is taken.
    """
    edge = np.roll(polygon, -1, axis=0) - polygon
    edge_normal = np.column_stack([edge[:, 1], -edge[:, 0]])
    edge_normal /= np.linalg.norm(edge_normal, axis=1)[:, None]
    normal = edge_normal + np.roll(edge_normal, 1, axis=0)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    centred = polygon - polygon[0]
    a0 = polygon_area(polygon)
    b = 0.5 * float(
        np.sum(cross(normal, np.roll(centred, -1, axis=0)))
        + np.sum(cross(centred, np.roll(normal, -1, axis=0)))
    )
    c = 0.5 * float(np.sum(cross(normal, np.roll(normal, -1, axis=0))))
    deficit = a0 - target_area
    if abs(deficit) <= 1e-12 * abs(target_area):
        return polygon  # already exact (a polygon resampled at its own vertices)
    discriminant = b * b - 4.0 * c * deficit
    if discriminant >= 0.0 and b != 0.0:
        delta = -2.0 * deficit / (b + np.copysign(np.sqrt(discriminant), b))
    else:
        delta = -deficit / b
    return polygon + delta * normal


def resampled_contour(
    contour: np.ndarray,
    spacing: float,
    *,
    corner_angle: float = DEFAULT_CORNER_ANGLE,
    preserve_area: bool = True,
) -> np.ndarray:
    """Resample a closed contour so that no edge is longer than ``spacing``.

    This is the boundary that :func:`fdem.mesh_contour` gives gmsh, one element per edge.

    Parameters
    ----------
    contour : (n, 2) array_like
        Closed contour (see :func:`normalized_contour`).
    spacing : float
        Largest edge length of the result, in metres (the element size).
    corner_angle : float
        Vertices where the contour turns by at least this angle (degrees) are kept,
        sharpest first, as long as no two kept corners are closer than ``spacing``
        along the contour. ``180`` keeps none.
    preserve_area : bool
        Move the resampled vertices by one common distance along their normals so that
        the polygon has exactly the contour's area.

    Returns
    -------
    (m, 2) float64 array, counter-clockwise.

    Notes
    -----
    The rule: the contour is cut at its corners (or at its first vertex if it has none),
    and each piece of arc length ``L`` is divided into ``ceil(L / spacing)`` equal arcs
    whose ends are the new vertices, placed on the contour by linear interpolation.
    Edges are therefore at most ``spacing`` long and no shorter than half of it, except
    that a chord across a feature finer than ``spacing`` is shorter than its arc (and
    the area offset below lengthens edges on convex stretches by a few parts in 10^4).

    Chords cut convex arcs and bridge concave ones. On a smooth curve the signed
    deficit is about ``spacing^2 / 12`` times the integral of the curvature,
    ``2 pi spacing^2 / 12`` for any closed curve, i.e. a relative area loss of
    ``(2 pi spacing / P)^2 / 6`` for a disc of perimeter ``P``: 0.03 % for a 50 mm disc
    at 1 mm but 0.7 % for a 10 mm disc. Roughness finer than ``spacing`` adds a random
    error of either sign. ``preserve_area`` removes the total by an offset of
    ``deficit / perimeter`` (3 um for the 50 mm disc at 1 mm), so the meshed area equals
    the contour's area to round-off whatever the roughness, while the shape moves by
    far less than the discretisation error itself.

    Raises
    ------
    InvalidContourError
        If the contour is invalid, or the resampled polygon intersects itself: parts of
        the contour closer than about ``spacing`` across a curved narrow gap, where a chord
        of one side cuts through the other.
    """
    points = normalized_contour(contour)
    spacing = float(spacing)
    if not (np.isfinite(spacing) and spacing > 0):
        raise InvalidContourError(f"spacing must be a positive finite length, got {spacing!r}")
    return _resampled(points, spacing, corner_angle, preserve_area)


def _resampled(
    points: np.ndarray, spacing: float, corner_angle: float, preserve_area: bool
) -> np.ndarray:
    closed = np.vstack([points, points[:1]])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    perimeter = arc[-1]
    corners = _corner_vertices(points, arc, spacing, corner_angle)
    anchors = arc[corners] if len(corners) else np.array([0.0])
    span = np.diff(np.concatenate([anchors, [anchors[0] + perimeter]]))
    # The tiny slack keeps an exact multiple of the spacing from getting an extra edge.
    pieces = np.maximum(np.ceil(span / spacing * (1.0 - 1e-9)).astype(np.int64), 1)
    if pieces.sum() < 3:
        pieces[np.argmax(span)] += 3 - pieces.sum()
    owner = np.repeat(np.arange(len(span)), pieces)
    step = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    s = np.mod(anchors[owner] + span[owner] * step / pieces[owner], perimeter)
    polygon = np.column_stack([np.interp(s, arc, closed[:, 0]), np.interp(s, arc, closed[:, 1])])
    # Each piece starts exactly on its anchor vertex (interp could round the corner off).
    polygon[np.cumsum(pieces) - pieces] = points[corners] if len(corners) else points[:1]

    if len(intersecting_segments(polygon)):
        raise InvalidContourError(
            f"the contour resampled at {spacing:.3g} m intersects itself: parts of the "
            "contour are closer than about the element size (a narrow gap, neck or spike); "
            "use a smaller size"
        )
    if polygon_area(polygon) <= 0:
        raise InvalidContourError(
            f"the contour resampled at {spacing:.3g} m has no positive area; use a smaller size"
        )
    if preserve_area:
        shifted = _area_preserving_offset(polygon, polygon_area(points))
        if len(intersecting_segments(shifted)) == 0:
            polygon = shifted
        else:
            logger.warning(
                "area-preserving offset would make the boundary self-intersect; "
                "keeping the vertices on the contour"
            )
    return np.ascontiguousarray(polygon)
