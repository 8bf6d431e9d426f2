"""Closed polygons: validation, area, centroid and moments.

A contour is an ``(n, 2)`` float64 array of vertices of a simple polygon, closed
implicitly (the last vertex is joined to the first). After :func:`normalized_contour`
it is counter-clockwise, finite, without repeated vertices and without self-intersections.
Shared by :mod:`shapes` (indices, synthesis) and :mod:`fdem` (meshing).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidContourError, InvalidInputError

__all__ = [
    "OPEN_CONTOUR_RATIO",
    "InvalidContourError",
    "area_centroid",
    "cross",
    "disc",
    "intersecting_segments",
    "normalized_contour",
    "polygon_area",
    "scaled_to_diameter",
    "principal_angle",
    "second_moments",
]

#: A contour whose implicit closing segment is longer than this many times its longest
#: other segment is taken to be open (a curve whose ends were never joined).
OPEN_CONTOUR_RATIO = 3.0

# Upper bound on segment pairs tested at once in the self-intersection sweep, to keep
# temporary arrays small (tens of MB) even for adversarial contours.
_PAIRS_PER_CHUNK = 1 << 18


#: Area-equivalent diameters (m) of the particles this package is made for; outside them
#: :func:`shapes.generate_library` and :func:`fdem.mesh_contour` warn (a contour or an area
#: in millimetres reads as 1000 times too large).
DIAMETER_RANGE = (1e-4, 1.0)

#: Most vertices :func:`disc` makes.
MAX_VERTICES = 1 << 20


def disc(diameter: float, n_vertices: int = 4000) -> np.ndarray:
    """The disc-shaped particle: the regular ``n_vertices``-gon of circumscribed diameter
    ``diameter`` (m), counter-clockwise from ``(diameter / 2, 0)``,
    ``x_k = (d / 2) (cos 2 pi k / n, sin 2 pi k / n)``.

    Its chords lie within ``(d / 2) (1 - cos(pi / n))`` of the circle: 7.7 nm for the
    default 4000 vertices at 50 mm, far below any mesh size.
    """
    d = float(diameter)
    if not (math.isfinite(d) and d > 0):
        raise InvalidInputError(f"diameter must be a positive finite length (m), got {diameter!r}")
    if (isinstance(n_vertices, bool) or not isinstance(n_vertices, int | np.integer)
            or not 3 <= n_vertices <= MAX_VERTICES):
        raise InvalidInputError(f"n_vertices must be an integer from 3 to {MAX_VERTICES:,}, "
                                f"got {n_vertices!r}")
    theta = np.linspace(0.0, 2.0 * np.pi, int(n_vertices), endpoint=False)
    return 0.5 * d * np.column_stack([np.cos(theta), np.sin(theta)])


def polygon_area(points: np.ndarray) -> float:
    """Signed area of a closed polygon (shoelace formula), positive if counter-clockwise.

    Parameters
    ----------
    points : (n, 2) array_like
        Vertices, closed implicitly.
    """
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InvalidContourError(f"points are not a numeric (n, 2) array: {error}") from None
    if p.ndim != 2 or p.shape[1] != 2 or not np.isfinite(p).all():
        raise InvalidContourError(f"points must be a finite (n, 2) array, got shape {p.shape}")
    # Shift to the first vertex: the shoelace sum of large, nearly equal products
    # loses digits for particles far from the origin.
    x = p[:, 0] - p[0, 0]
    y = p[:, 1] - p[0, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def area_centroid(contour: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed area (positive counter-clockwise) and centroid of a closed polygon."""
    # about the first vertex: products of large, nearly equal coordinates lose digits
    origin = contour[0]
    x, y = contour[:, 0] - origin[0], contour[:, 1] - origin[1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    cx = ((x + xn) * cross).sum() / (6.0 * area)
    cy = ((y + yn) * cross).sum() / (6.0 * area)
    return float(area), np.array([cx + origin[0], cy + origin[1]])


def scaled_to_diameter(contour: np.ndarray, diameter: float) -> np.ndarray:
    """``contour`` centred on its area centroid and scaled to the area-equivalent
    ``diameter`` (``pi d^2 / 4`` of area, either orientation)."""
    contour = np.asarray(contour, dtype=float)
    area, centroid = area_centroid(contour)
    return (contour - centroid) * math.sqrt(math.pi * diameter**2 / 4.0 / abs(area))


def second_moments(contour: np.ndarray) -> tuple[float, float, float]:
    """Area moments (int x^2 dA, int y^2 dA, int x y dA) of a counter-clockwise polygon."""
    x, y = contour[:, 0], contour[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    sxx = ((x * x + x * xn + xn * xn) * cross).sum() / 12.0
    syy = ((y * y + y * yn + yn * yn) * cross).sum() / 12.0
    sxy = ((x * yn + 2.0 * x * y + 2.0 * xn * yn + xn * y) * cross).sum() / 24.0
    return float(sxx), float(syy), float(sxy)


def principal_angle(contour: np.ndarray) -> float:
    """Angle of the major principal axis of inertia of a polygon about its centroid.

    0.5 atan2(2 I_xy, I_xx - I_yy) with I the central area moments int x^2, int y^2,
    int x y (the direction of largest spread).
    """
    _, c = area_centroid(contour)
    sxx, syy, sxy = second_moments(contour - c)
    return 0.5 * math.atan2(2.0 * sxy, sxx - syy)


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z-component u_x v_y - u_y v_x of 2D cross products over the last axis."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def intersecting_segments(points: np.ndarray) -> np.ndarray:
    """Pairs of edges of a closed polygon that cross, touch or overlap.

    Edge ``i`` joins vertex ``i`` to vertex ``(i + 1) % n``. Edges that share a vertex
    are reported only if they fold back onto each other (a zero-angle spike).

    Parameters
    ----------
    points : (n, 2) array_like
        Vertices, closed implicitly, without repeated consecutive vertices.

    Returns
    -------
    (k, 2) int64 array
        Sorted pairs ``(i, j)`` with ``i < j``; empty for a simple polygon.

    Notes
    -----
    Sweep along x: edges sorted by their smallest x are paired only with edges whose
    x-range overlaps, then filtered by y-range, then tested exactly with orientation
    signs. For a particle outline this tests O(n) pairs instead of n^2 / 2.
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    start = p
    end = np.roll(p, -1, axis=0)
    xmin = np.minimum(start[:, 0], end[:, 0])
    xmax = np.maximum(start[:, 0], end[:, 0])
    ymin = np.minimum(start[:, 1], end[:, 1])
    ymax = np.maximum(start[:, 1], end[:, 1])

    found = []

    # Adjacent edges meet at a vertex; they intersect elsewhere only when collinear
    # and pointing back (the contour retraces itself).
    incoming = start - np.roll(start, 1, axis=0)
    outgoing = end - start
    folded = (cross(incoming, outgoing) == 0.0) & (np.einsum("ij,ij->i", incoming, outgoing) < 0)
    if np.any(folded):
        vertex = np.flatnonzero(folded)
        found.append(np.sort(np.column_stack([(vertex - 1) % n, vertex]), axis=1))

    order = np.argsort(xmin, kind="stable")
    xs = xmin[order]
    last = np.searchsorted(xs, xmax[order], side="right")
    counts = np.maximum(last - np.arange(1, n + 1), 0)
    cumulative = np.cumsum(counts)
    k0 = 0
    while k0 < n:
        base = cumulative[k0 - 1] if k0 > 0 else 0
        k1 = int(np.searchsorted(cumulative, base + _PAIRS_PER_CHUNK, side="right"))
        k1 = min(max(k1, k0 + 1), n)
        c = counts[k0:k1]
        total = int(c.sum())
        k_first = k0
        k0 = k1
        if total == 0:
            continue
        first = np.repeat(np.arange(k_first, k1), c)
        offset = np.arange(total) - np.repeat(np.cumsum(c) - c, c)
        i = order[first]
        j = order[first + 1 + offset]
        keep = (ymin[i] <= ymax[j]) & (ymin[j] <= ymax[i])
        gap = np.abs(i - j)
        keep &= (gap != 1) & (gap != n - 1)
        i = i[keep]
        j = j[keep]
        if len(i) == 0:
            continue
        d1 = np.sign(cross(end[i] - start[i], start[j] - start[i]))
        d2 = np.sign(cross(end[i] - start[i], end[j] - start[i]))
        d3 = np.sign(cross(end[j] - start[j], start[i] - start[j]))
        d4 = np.sign(cross(end[j] - start[j], end[i] - start[j]))
        # With the bounding boxes overlapping, "<= 0" on both also catches touching
        # and collinear overlapping edges.
        hit = (d1 * d2 <= 0) & (d3 * d4 <= 0)
        if np.any(hit):
            found.append(np.sort(np.column_stack([i[hit], j[hit]]), axis=1))
    if not found:
        return np.empty((0, 2), dtype=np.int64)
    pairs = np.unique(np.concatenate(found).astype(np.int64), axis=0)
    return pairs


def normalized_contour(contour: np.ndarray) -> np.ndarray:
    """Validate a closed contour and return it counter-clockwise.

    Parameters
    ----------
    contour : (n, 2) array_like
        Polygon vertices in metres, closed implicitly. A repeated first vertex at the
        end is dropped, as are repeated consecutive vertices. Clockwise input is reversed.

    Returns
    -------
    (n', 2) float64 C-contiguous array, counter-clockwise.

    Raises
    ------
    InvalidContourError
        (a ``ValueError``) if the array has the wrong shape, non-finite values, fewer
        than 3 distinct vertices, zero area, an implicit closing segment longer than
        ``OPEN_CONTOUR_RATIO`` times the longest other segment (an open curve), or
        intersecting edges.
    """
    try:
        p = np.array(contour, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InvalidContourError(f"contour is not a numeric (n, 2) array: {error}") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise InvalidContourError(f"contour must have shape (n, 2), got {p.shape}")
    if not np.all(np.isfinite(p)):
        bad = np.flatnonzero(~np.all(np.isfinite(p), axis=1))
        raise InvalidContourError(
            f"contour has non-finite coordinates at {len(bad)} vertices (first: {bad[0]})"
        )
    if len(p) >= 2 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    # Repeated vertices make zero-length edges, whose direction is undefined.
    repeated = np.all(p == np.roll(p, -1, axis=0), axis=1)
    if np.any(repeated):
        p = p[~repeated]
    if len(p) < 3:
        raise InvalidContourError(f"contour needs at least 3 distinct vertices, got {len(p)}")

    lengths = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    if len(p) >= 4 and lengths[-1] > OPEN_CONTOUR_RATIO * lengths[:-1].max():
        raise InvalidContourError(
            "contour looks open: the implicit closing segment from the last to the first "
            f"vertex is {lengths[-1]:.3g} m long, more than {OPEN_CONTOUR_RATIO:g} times the "
            f"longest other segment ({lengths[:-1].max():.3g} m); close the curve or add "
            "vertices along the closing side"
        )

    # Before the area: a figure-eight has zero signed area but the real fault is the crossing.
    pairs = intersecting_segments(p)
    if len(pairs):
        i, j = pairs[0]
        raise InvalidContourError(
            f"contour is self-intersecting: {len(pairs)} pairs of edges intersect "
            f"(first: edges {i} and {j}, edge k joining vertices k and k + 1)"
        )
    area = polygon_area(p)
    extent = float(np.ptp(p, axis=0).max())
    if not abs(area) > 1e-12 * extent**2:
        raise InvalidContourError(f"contour encloses no area (signed area {area:.3g} m^2)")
    if area < 0:
        p = p[::-1]
    return np.ascontiguousarray(p)
