"""Crushing measures of a run: first major peak, strengths, fragments, stored energy.

Definitions
-----------
first major peak
    Of the mean ``F = (F_top + F_bottom) / 2`` of the platen forces (the top force alone
    carries the platen's dynamic overshoot), each the history's mean over the interval
    that ends at a sample (impulse over time: a contact spike of one step does not
    become a sample of its own; the peak reads about half an interval's rise lower than
    one step's force would). ``F`` is smoothed by a centred moving average
    over ``window`` samples; the peak is the largest raw ``F`` before the first sample at
    which the smoothed force has fallen below its running maximum by more than ``drop``
    (default 20 %) of the largest smoothed force of the history. A small local load drop
    (a face failing under a platen) or noise below that fraction of the peak is not a
    major peak; a first peak followed by a higher one is still the first. No such drop in
    the history: no peak (``Peak.found`` is False and the values are those of the largest
    force so far). The drop is measured against the history's largest force, not the
    running one, so that noise on a small force at the start is not a peak.
crushing strength
    ``0.9 F' / d`` (the 2D reading of seed 003 eq 26: eq 26 for a prism whose length
    equals d), ``F'`` the peak force per unit thickness, ``d`` the area-equivalent diameter.
Brazilian strength
    ``2 F' / (pi d)`` (splitting tensile stress of a disc under a line load).
fragments
    Connected components of the triangles over the intact cohesive elements
    (``scipy.sparse.csgraph``); ``n_fragments`` counts those of at least
    ``min_fraction`` (default 0.1 %) of the particle's area, ``n_pieces`` all of them.
elastic energy at peak
    Strain energy of the triangles plus elastic energy of the cohesive springs at the
    peak sample (seed 003 section 4.2: the energy stored before breakage), J/m.
separating crack
    The failed faces between the two largest fragments (reference positions): the line
    fitted through their midpoints (principal axis, weighted by face length), its angle
    to the loading (y) axis and its distance from the particle's area centroid.
fractal dimension of the projection
    :func:`shapes.box_counting_dimension` of the union of the triangles rasterised by
    :func:`rasterize_triangles` with the resolution rule of :func:`shapes.fractal_dimension`
    (512 px across the largest extent, grid anchored at the lower corner, ``log N``
    averaged over 16 grid offsets): of the reference mesh for the intact particle, of the
    deformed triangles at the end of the run (the stop rule's platen strain) for the
    broken one. Open cracks and separated fragments show as gaps.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import InvalidInputError

__all__ = ["Crack", "Fragments", "Peak", "first_major_peak", "fragments",
           "projection_dimension", "rasterize_triangles", "scene_fragments",
           "separating_crack"]

#: Default relative drop after the first major peak.
PEAK_DROP = 0.2
#: Default smoothing window (samples).
PEAK_WINDOW = 5


class Peak(NamedTuple):
    """The first major peak of a force history."""

    found: bool
    index: int
    force: float
    drop_index: int  # first sample where the smoothed force is below (1 - drop) x its maximum


def _smoothed(force: np.ndarray, window: int) -> np.ndarray:
    if window <= 1 or len(force) < window:
        return force
    kernel = np.ones(window) / window
    padded = np.pad(force, (window // 2, window - 1 - window // 2), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def first_major_peak(force, drop: float = PEAK_DROP, window: int = PEAK_WINDOW,
                     start: int = 0) -> Peak:
    """The first major peak of ``force`` (see the module notes for the rule), searched
    from sample ``start`` on (indices count from the start of ``force``)."""
    if start:
        peak = first_major_peak(np.asarray(force)[start:], drop, window)
        return peak._replace(index=peak.index + start, drop_index=peak.drop_index + start)
    force = np.asarray(force, dtype=np.float64)
    if force.ndim != 1 or len(force) == 0 or not np.all(np.isfinite(force)):
        raise InvalidInputError("force must be a non-empty 1D array of finite values")
    if not 0.0 < drop < 1.0:
        raise InvalidInputError(f"drop must lie in (0, 1), got {drop}")
    if int(window) != window or window < 1:
        raise InvalidInputError(f"window must be a positive integer, got {window}")
    smooth = _smoothed(force, int(window))
    running = np.maximum.accumulate(smooth)
    scale = running[-1]
    below = np.flatnonzero(smooth < running - drop * scale) if scale > 0 else np.array([])
    end = int(below[0]) if below.size else len(force)
    index = int(np.argmax(force[:end]))
    return Peak(found=bool(below.size), index=index, force=float(force[index]),
                drop_index=end)


class Fragments(NamedTuple):
    """Fragments of a particle, largest first."""

    labels: np.ndarray  # (m,) fragment of each triangle, 0 the largest
    areas: np.ndarray  # (n_pieces,) area of each fragment, descending
    n_fragments: int  # fragments of at least min_fraction of the area
    n_pieces: int  # all connected pieces
    min_fraction: float

    @property
    def diameters(self) -> np.ndarray:
        """Area-equivalent diameters ``sqrt(4 A / pi)`` of the fragments, descending."""
        return np.sqrt(4.0 * self.areas / math.pi)

    @property
    def mass_fractions(self) -> np.ndarray:
        """Area (mass, for one density) fraction of each fragment, descending."""
        return self.areas / self.areas.sum()


def fragments(cohesive_mesh, failed, min_fraction: float = 1e-3) -> Fragments:
    """Connected components of the triangles over the intact cohesive elements."""
    failed = np.asarray(failed, dtype=bool)
    if failed.shape != (cohesive_mesh.n_cohesive,):
        raise InvalidInputError(f"failed must have {cohesive_mesh.n_cohesive} entries, "
                                f"got shape {failed.shape}")
    if not 0.0 <= min_fraction < 1.0:
        raise InvalidInputError(f"min_fraction must lie in [0, 1), got {min_fraction}")
    m = cohesive_mesh.n_triangles
    pairs = cohesive_mesh.cohesive_triangles[~failed]
    graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    n_pieces, labels = connected_components(graph, directed=False)
    corners = cohesive_mesh.points[cohesive_mesh.triangles]
    edge_1, edge_2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    tri_area = 0.5 * (edge_1[:, 0] * edge_2[:, 1] - edge_1[:, 1] * edge_2[:, 0])
    areas = np.bincount(labels, weights=tri_area, minlength=n_pieces)
    # relabel by decreasing area, ties by first triangle (deterministic)
    first = np.full(n_pieces, m)
    np.minimum.at(first, labels, np.arange(m))
    order = np.lexsort((first, -areas))
    rank = np.empty(n_pieces, dtype=np.int64)
    rank[order] = np.arange(n_pieces)
    areas = areas[order]
    count = int(np.sum(areas >= min_fraction * areas.sum()))
    return Fragments(labels=rank[labels], areas=areas, n_fragments=count, n_pieces=n_pieces,
                     min_fraction=min_fraction)


def scene_fragments(scene, failed, min_fraction: float = 1e-3) -> Fragments:
    """:func:`fragments` of a scene's mesh (one piece for a mesh without cohesive
    elements)."""
    mesh = scene.mesh
    if not scene.n_cohesive:
        return Fragments(labels=np.zeros(mesh.n_triangles, dtype=np.int64),
                         areas=np.array([float(scene.area)]), n_fragments=1, n_pieces=1,
                         min_fraction=min_fraction)
    return fragments(mesh, failed, min_fraction)


def rasterize_triangles(points, triangles, resolution: int = 512) -> np.ndarray:
    """Boolean image of the union of triangles: pixels whose centre lies in one of them.

    The pixels are those of :func:`shapes.fractal.pixel_frame` (the frame of
    :func:`shapes.rasterize`): ``h = largest extent of the points / resolution``, the grid
    anchored at their lower corner; ``resolution`` is an integer from 16 to 16384 pixels.
    """
    from shapes.errors import InvalidInputError as ShapesInputError
    from shapes.fractal import pixel_frame

    points = np.asarray(points, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    try:
        pixels, nx, ny = pixel_frame(points, resolution, "the mesh")
    except ShapesInputError as error:  # fdem's callers catch fdem's hierarchy
        raise InvalidInputError(str(error)) from None
    corners = pixels[triangles]
    # pixel centres i + 1/2 inside each triangle's box
    lo = np.ceil(corners.min(axis=1) - 0.5).astype(np.int64)
    hi = np.floor(corners.max(axis=1) - 0.5).astype(np.int64)
    width = np.maximum(hi[:, 0] - lo[:, 0] + 1, 0)
    height = np.maximum(hi[:, 1] - lo[:, 1] + 1, 0)
    count = width * height
    owner = np.repeat(np.arange(len(triangles)), count)
    local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    ix = lo[owner, 0] + local % width[owner]
    iy = lo[owner, 1] + local // width[owner]
    c = corners[owner]
    px, py = ix + 0.5, iy + 0.5
    # signed areas: inside (or on an edge) when all three agree with the triangle's sign
    def side(a, b):
        return ((c[:, b, 0] - c[:, a, 0]) * (py - c[:, a, 1])
                - (c[:, b, 1] - c[:, a, 1]) * (px - c[:, a, 0]))

    d1, d2, d3 = side(0, 1), side(1, 2), side(2, 0)
    inside = ((d1 >= 0) & (d2 >= 0) & (d3 >= 0)) | ((d1 <= 0) & (d2 <= 0) & (d3 <= 0))
    mask = np.zeros((ny, nx), dtype=bool)
    keep = inside & (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    mask[iy[keep], ix[keep]] = True
    return mask


def projection_dimension(points, triangles, resolution: int = 512, offsets: int = 16,
                         seed: int = 0) -> float:
    """Box-counting dimension of the triangles' projection (see the module's definitions)."""
    from shapes.fractal import box_counting_dimension

    return box_counting_dimension(rasterize_triangles(points, triangles, resolution),
                                  offsets=offsets, seed=seed)


class Crack(NamedTuple):
    """The crack between the two largest fragments (:func:`separating_crack`)."""

    found: bool
    angle: float        # degrees between the fitted line and the loading (y) axis
    offset: float       # distance of the line from the area centroid (m)
    length: float       # total length of its faces (m)
    n_faces: int


def separating_crack(cohesive_mesh, failed, labels) -> Crack:
    """The faces of failed elements whose two triangles lie in fragments 0 and 1."""
    failed = np.asarray(failed, dtype=bool)
    tri = cohesive_mesh.cohesive_triangles
    side = labels[tri]
    between = failed & (((side[:, 0] == 0) & (side[:, 1] == 1))
                        | ((side[:, 0] == 1) & (side[:, 1] == 0)))
    if between.sum() < 2:
        return Crack(False, math.nan, math.nan, 0.0, int(between.sum()))
    points = cohesive_mesh.points
    a = points[cohesive_mesh.cohesive_side_a[between, 0]]
    b = points[cohesive_mesh.cohesive_side_a[between, 1]]
    mid = 0.5 * (a + b)
    length = np.linalg.norm(b - a, axis=1)
    centre = (mid * length[:, None]).sum(axis=0) / length.sum()
    spread = ((mid - centre).T * length) @ (mid - centre)
    direction = np.linalg.eigh(spread)[1][:, -1]
    angle = math.degrees(math.acos(min(1.0, abs(direction[1]))))
    corners = points[cohesive_mesh.triangles]
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    area = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    centroid = (corners.mean(axis=1) * area[:, None]).sum(axis=0) / area.sum()
    normal = np.array([-direction[1], direction[0]])
    offset = abs(float((centroid - centre) @ normal))
    return Crack(True, angle, offset, float(length.sum()), int(between.sum()))
