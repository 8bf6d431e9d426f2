"""Box-counting fractal dimension of 2D particle projections (seed 003, eq 15).

The particle is rasterised as a *filled* projection and the number ``N(r)`` of
``r x r`` boxes holding at least one particle pixel is counted for box sizes from one
pixel to half the particle's largest dimension; ``F_D`` is the least-squares slope of
``log N(r)`` against ``log(1/r)``. Because the largest boxes see the boundary, a filled
disc gives 1.81, 1.84, 1.87 at 200, 400, 800 px across rather than 2, and a filled square
1.88 at 512 px: the value depends on the resolution, which is therefore fixed relative to
the particle size (``fractal_dimension``'s ``resolution``) and should be reported.

Examples
--------
>>> import numpy as np
>>> from shapes.fractal import box_counting_dimension, fractal_dimension
>>> square = np.ones((256, 256), dtype=bool)
>>> round(box_counting_dimension(square), 2)
1.85
>>> theta = np.linspace(0.0, 2.0 * np.pi, 512, endpoint=False)
>>> disc = np.column_stack([np.cos(theta), np.sin(theta)])
>>> round(fractal_dimension(disc, resolution=400), 2)
1.84
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError

__all__ = [
    "BoxCounts",
    "box_counting_dimension",
    "box_counts",
    "default_box_sizes",
    "fractal_dimension",
    "pixel_frame",
    "rasterize",
]

#: Smallest rasterisation resolution accepted: below it the fit has too few box sizes.
MIN_RESOLUTION = 16
#: Largest raster (pixels across): 16384^2 is 268 million pixels.
MAX_RESOLUTION = 16384


@dataclass(frozen=True)
class BoxCounts:
    """Box counts of one mask, for every box size and every grid offset.

    Attributes
    ----------
    sizes : (m,) int64 array
        Box sizes ``r`` in pixels, increasing.
    grid_offsets : (k, m, 2) int64 array
        ``(dy, dx)`` shift of the box grid for offset ``i`` and size ``j``: the grid lines
        lie at ``-dy + n r`` (rows) and ``-dx + n r`` (columns) of the True region's
        bounding box, with ``0 <= dy, dx < r``.
    counts : (k, m) int64 array
        ``N(r)``, the number of boxes holding at least one True pixel.
    """

    sizes: np.ndarray
    grid_offsets: np.ndarray
    counts: np.ndarray

    @property
    def mean_log_counts(self) -> np.ndarray:
        """Mean of ``log N(r)`` over the grid offsets, one value per size."""
        return np.log(self.counts).mean(axis=0)

    @property
    def mean_counts(self) -> np.ndarray:
        """Geometric mean of ``N(r)`` over the grid offsets (for plotting)."""
        return np.exp(self.mean_log_counts)

    @property
    def dimension(self) -> float:
        """Slope of the offset-averaged ``log N`` against ``log(1/r)`` (eq 15)."""
        return float(_slope(self.sizes, self.mean_log_counts))

    @property
    def offset_dimensions(self) -> np.ndarray:
        """Slope of ``log N`` against ``log(1/r)`` for each grid offset separately."""
        return _slope(self.sizes, np.log(self.counts).T)


def default_box_sizes(extent: int) -> np.ndarray:
    """Box sizes ``round((extent / 2) * 2**(-k / 2))``, k = 0, 1, ..., unique, down to 1 px.

    Parameters
    ----------
    extent : int
        Largest dimension of the True region's bounding box, in pixels (>= 4).

    Returns
    -------
    (m,) int64 array
        Increasing sizes from 1 px to ``floor(extent / 2)`` px, two per octave: for 512 px
        1, 2, 3, 4, 6, 8, 11, 16, 23, 32, 45, 64, 91, 128, 181, 256; for 400 px
        1, 2, 3, 4, 6, 9, 12, 18, 25, 35, 50, 71, 100, 141, 200.

    Notes
    -----
    The sequence is anchored at the top, ``extent / 2``, as seed 003 prescribes, rather
    than at 1: the fit is dominated by the largest boxes (where the boundary makes ``N``
    fall below ``r**-2``), so a sequence ``sqrt(2)**k`` that stops anywhere between
    ``extent / 2.8`` and ``extent / 2`` makes ``F_D`` of a disc oscillate with its size
    (1.839 at 180 px, 1.821 at 200 px; 1.868 at 362 px, 1.851 at 400 px); anchored at
    ``extent / 2`` it rises monotonically (1.805, 1.813, 1.839, 1.843).
    """
    if extent < 4:
        raise InvalidInputError(
            f"the True region spans {extent} px; box counting needs at least 4 px so that "
            "box sizes 1 and 2 both fit in half of it"
        )
    half = extent / 2.0
    exponents = np.arange(int(np.floor(2.0 * np.log2(half))) + 1)
    sizes = np.rint(half * 2.0 ** (-exponents / 2.0)).astype(np.int64)
    return np.unique(np.clip(np.append(sizes, 1), 1, int(np.floor(half))))


def box_counts(
    mask: np.ndarray,
    box_sizes: np.ndarray | None = None,
    offsets: int = 16,
    seed: int = 0,
    *,
    aligned: bool = False,
) -> BoxCounts:
    """Count occupied boxes ``N(r)`` of a 2D boolean image over random grid offsets.

    For each box size ``r`` the image (cropped to the bounding box of its True pixels) is
    covered by a grid of ``r x r`` boxes whose origin is shifted by ``(dy, dx)``, drawn
    uniformly in ``[0, r)`` from ``numpy.random.default_rng(seed)``, ``offsets`` times.

    Parameters
    ----------
    mask : (ny, nx) array_like of bool
        The filled particle; numeric arrays holding only 0 and 1 are accepted.
    box_sizes : array_like of int, optional
        Box sizes in pixels (at least two distinct, each >= 1). Default
        ``default_box_sizes(max(bounding-box height, width))``: 1 px to half the largest
        dimension of the True region, as seed 003 prescribes for eq 15.
    offsets : int
        Number of grid offsets per box size (>= 1).
    seed : int
        Seed of the offset generator.
    aligned : bool
        Count on the single grid that starts at the bounding-box corner, offset
        ``(0, 0)`` (``offsets`` and ``seed`` are then unused). This is the natural grid of
        a self-similar set built on a lattice of the box sizes (a Sierpinski carpet with
        sizes ``3**k``), not of a particle, whose placement on a grid is arbitrary.

    Returns
    -------
    BoxCounts

    Notes
    -----
    A box ``[y0, y1) x [x0, x1)`` is occupied when its pixel sum is positive; the sums
    come from the summed-area table ``S[i, j] = sum(mask[:i, :j])`` as
    ``S[y1, x1] - S[y0, x1] - S[y1, x0] + S[y0, x0]``, so the cost per offset is the
    number of boxes, not of pixels. Repeated offsets (small ``r`` has few distinct ones)
    are counted once. Averaged over all ``r**2`` offsets, ``N(r)`` is the pixel count of
    the mask dilated by an ``r x r`` square, divided by ``r**2``: for a set of extent ``L``
    it includes a boundary term, ``(L / r + 1)**2`` for a filled square, that lowers the
    slope when ``r`` reaches ``L / 2``.
    """
    region = _validated_mask(mask)
    offsets = _validated_offsets(offsets)
    height, width = region.shape
    if box_sizes is None:
        sizes = default_box_sizes(max(height, width))
    else:
        sizes = _validated_box_sizes(box_sizes)

    # int32 halves the memory traffic of the table and cannot overflow below 2**31 pixels.
    dtype = np.int32 if region.size < 2**31 else np.int64
    table = np.zeros((height + 1, width + 1), dtype=dtype)
    np.cumsum(np.cumsum(region, axis=0, dtype=dtype), axis=1, out=table[1:, 1:])

    rng = np.random.default_rng(seed)
    grid_count = 1 if aligned else offsets
    grid_offsets = np.zeros((grid_count, sizes.size, 2), dtype=np.int64)
    counts = np.empty((grid_count, sizes.size), dtype=np.int64)
    for j, size in enumerate(sizes):
        if not aligned:
            grid_offsets[:, j] = rng.integers(0, size, size=(offsets, 2))
        distinct, inverse = np.unique(grid_offsets[:, j], axis=0, return_inverse=True)
        distinct_counts = np.array(
            [_occupied_boxes(table, int(size), int(dy), int(dx)) for dy, dx in distinct]
        )
        counts[:, j] = distinct_counts[inverse.ravel()]
    return BoxCounts(sizes=sizes, grid_offsets=grid_offsets, counts=counts)


def box_counting_dimension(
    mask: np.ndarray,
    box_sizes: np.ndarray | None = None,
    offsets: int = 16,
    seed: int = 0,
    *,
    aligned: bool = False,
) -> float:
    """Box-counting dimension ``F_D`` of a 2D boolean image (seed 003, eq 15).

    ``F_D`` is the least-squares slope of ``<log N(r)>`` against ``log(1/r)``, where
    ``N(r)`` is the number of ``r x r`` boxes holding at least one True pixel and ``<.>``
    is the mean over ``offsets`` random grid offsets. Averaging ``log N`` per size, rather
    than fitting each offset and averaging the slopes, makes the fit a geometric mean of
    the counts, and makes the result a property of the shape rather than of where the box
    grid happens to start: a 400 px disc gives 1.83-1.87 for single placements on one grid,
    1.842 averaged, with a standard deviation of 0.002 over seeds.

    Parameters
    ----------
    mask, box_sizes, offsets, seed, aligned
        See `box_counts`.

    Returns
    -------
    float
    """
    counts = box_counts(mask, box_sizes=box_sizes, offsets=offsets, seed=seed, aligned=aligned)
    return counts.dimension


def pixel_frame(points: np.ndarray, resolution: int, what: str) -> tuple[np.ndarray, int, int]:
    """The frame of the box-counting rasters (:func:`rasterize` and
    :func:`fdem.post.measures.rasterize_triangles`): ``points`` in pixel units and the
    image size ``(nx, ny)``.

    The pixel size is ``h = max(x extent, y extent) / resolution`` and the grid is anchored
    at the lower corner ``(min x, min y)``: pixel ``(i, j)`` has its centre at
    ``(min x + (i + 1/2) h, min y + (j + 1/2) h)``, so the image depends neither on
    translation nor on units. ``what`` names the points in the error for a zero extent.
    """
    resolution = _validated_resolution(resolution)
    lower = points.min(axis=0)
    extent = float((points.max(axis=0) - lower).max())
    if not extent > 0.0:
        raise InvalidInputError(f"{what} has zero extent: all its points coincide")
    # differences from the corner keep the image independent of translation and units
    pixels = (points - lower) * (resolution / extent)
    # rounding first stops an extent of 512.0000000001 px from adding an empty column
    nx, ny = np.maximum(np.ceil(np.round(pixels.max(axis=0), 9)).astype(np.int64), 1)
    return pixels, int(nx), int(ny)


def rasterize(contour: np.ndarray, resolution: int) -> np.ndarray:
    """Boolean image of the filled polygon: pixels whose centre lies inside it.

    The pixel size is ``h = max(x extent, y extent) / resolution``, so the polygon spans
    ``resolution`` pixels across its largest dimension, and the grid is anchored at the
    bounding-box corner ``(min x, min y)``: the image does not depend on translation or
    units. Row ``j`` holds centres ``y = min y + (j + 1/2) h``, column ``i`` holds
    ``x = min x + (i + 1/2) h``.

    Parameters
    ----------
    contour : (n, 2) array_like of float
        Vertices of a simple polygon, closed implicitly (last vertex joins the first),
        ``n >= 3``, any units.
    resolution : int
        Pixels across the largest dimension (>= 16).

    Returns
    -------
    (ny, nx) bool array

    Notes
    -----
    Exact even-odd scanline rule: on row ``j`` an edge from ``(x0, y0)`` to ``(x1, y1)``
    crosses the centre line ``y_c`` when ``min(y0, y1) <= y_c < max(y0, y1)`` (half-open,
    so a vertex on the line is counted once), at ``x = x0 + (y_c - y0)(x1 - x0)/(y1 - y0)``.
    Sorted crossings pair into spans ``[x_a, x_b)`` whose pixel centres are filled. The
    cost is the number of crossings plus the number of pixels.
    """
    pixels, nx, ny = pixel_frame(_validated_contour(contour), resolution, "contour")

    start = pixels
    end = np.roll(pixels, -1, axis=0)
    y_low = np.minimum(start[:, 1], end[:, 1])
    y_high = np.maximum(start[:, 1], end[:, 1])
    # Rows whose centre j + 1/2 lies in [y_low, y_high); horizontal edges cross none.
    first_row = np.ceil(y_low - 0.5).astype(np.int64)
    crossings_per_edge = np.ceil(y_high - 0.5).astype(np.int64) - first_row
    edge = np.repeat(np.arange(len(pixels)), crossings_per_edge)
    row = first_row[edge] + (
        np.arange(edge.size)
        - np.repeat(np.cumsum(crossings_per_edge) - crossings_per_edge, crossings_per_edge)
    )
    dx = end[edge, 0] - start[edge, 0]
    dy = end[edge, 1] - start[edge, 1]
    x_cross = start[edge, 0] + (row + 0.5 - start[edge, 1]) * dx / dy

    order = np.lexsort((x_cross, row))
    # A closed polygon crosses every centre line an even number of times, so consecutive
    # sorted crossings pair up within rows.
    spans_row = row[order][::2]
    spans_x = x_cross[order].reshape(-1, 2)
    # Columns whose centre i + 1/2 lies in [x_a, x_b).
    columns = np.clip(np.ceil(spans_x - 0.5).astype(np.int64), 0, nx)
    steps = np.zeros((ny, nx + 1), dtype=np.int32)
    np.add.at(steps, (spans_row, columns[:, 0]), 1)
    np.add.at(steps, (spans_row, columns[:, 1]), -1)
    return np.cumsum(steps, axis=1)[:, :nx] > 0


def fractal_dimension(
    contour: np.ndarray,
    resolution: int = 512,
    offsets: int = 16,
    seed: int = 0,
) -> float:
    """Box-counting dimension ``F_D`` of a particle's filled projection (seed 003, eq 15).

    The contour is rasterised (`rasterize`) with pixel size ``h = largest extent /
    resolution`` and the box counts are fitted (`box_counting_dimension`) for the box sizes
    of `default_box_sizes`, two per octave from 1 px to half the extent (about
    ``resolution / 2`` px), with ``log N`` averaged over ``offsets`` grid offsets.

    Parameters
    ----------
    contour : (n, 2) array_like of float
        Vertices of a simple polygon, closed implicitly, ``n >= 3``, any units.
    resolution : int
        Pixels across the particle's largest dimension (>= 16). The default 512 gives 16
        box sizes over 2.4 decades (1 to 256 px), resolves features of 1/500 of the
        particle size (a roughness harmonic of amplitude 0.003 of the radius spans 0.8 px),
        and takes about 0.02 s. ``F_D`` still rises with resolution (a disc gives 1.81,
        1.84, 1.87 at 200, 400, 800 px), so compare particles at the same resolution.
    offsets, seed
        See `box_counts`.

    Returns
    -------
    float
    """
    mask = rasterize(contour, resolution)
    return box_counting_dimension(mask, offsets=offsets, seed=seed)


def _occupied_boxes(table: np.ndarray, size: int, dy: int, dx: int) -> int:
    """Number of boxes with positive pixel sum for one grid (summed-area table lookups)."""
    height, width = table.shape[0] - 1, table.shape[1] - 1
    # Grid lines clipped to the image: boxes cut by the border keep their inside part.
    rows = np.clip(np.arange(-dy, height + size, size), 0, height)
    cols = np.clip(np.arange(-dx, width + size, size), 0, width)
    corners = table[np.ix_(rows, cols)]
    sums = corners[1:, 1:] - corners[:-1, 1:] - corners[1:, :-1] + corners[:-1, :-1]
    return int(np.count_nonzero(sums))


def _slope(sizes: np.ndarray, log_counts: np.ndarray) -> np.ndarray:
    """Least-squares slope of ``log_counts`` (per column) against ``log(1/sizes)``."""
    log_inverse_size = -np.log(sizes.astype(np.float64))
    return np.polynomial.polynomial.polyfit(log_inverse_size, log_counts, 1)[1]


def _validated_mask(mask: np.ndarray) -> np.ndarray:
    """Boolean copy of ``mask`` cropped to the bounding box of its True pixels."""
    array = np.asarray(mask)
    if array.ndim != 2:
        raise InvalidInputError(f"mask must be a 2D array, got {array.ndim} dimension(s)")
    if array.dtype != np.bool_:
        if array.dtype.kind not in "biuf":
            raise InvalidInputError(f"mask must be boolean or numeric 0/1, got dtype {array.dtype}")
        if not np.isin(array, (0, 1)).all():
            raise InvalidInputError("mask must be boolean; numeric masks may hold only 0 and 1")
        array = array.astype(bool)
    occupied_rows = np.flatnonzero(array.any(axis=1))
    if occupied_rows.size == 0:
        raise InvalidInputError("mask is empty: it has no True pixel")
    occupied_cols = np.flatnonzero(array.any(axis=0))
    rows = slice(occupied_rows[0], occupied_rows[-1] + 1)
    cols = slice(occupied_cols[0], occupied_cols[-1] + 1)
    return array[rows, cols]


def _validated_box_sizes(box_sizes: np.ndarray) -> np.ndarray:
    sizes = np.asarray(box_sizes)
    if sizes.ndim != 1 or sizes.dtype.kind not in "iu":
        raise InvalidInputError("box_sizes must be a 1D array of integers (pixels)")
    sizes = np.unique(sizes.astype(np.int64))
    if sizes.size < 2 or sizes[0] < 1:
        raise InvalidInputError("box_sizes needs at least two distinct sizes, each >= 1 pixel")
    return sizes


def _validated_offsets(offsets: int) -> int:
    if isinstance(offsets, bool) or not isinstance(offsets, int | np.integer):
        raise InvalidInputError(f"offsets must be an integer, got {offsets!r}")
    if offsets < 1:
        raise InvalidInputError(f"offsets must be >= 1, got {offsets}")
    return int(offsets)


def _validated_resolution(resolution: int) -> int:
    if isinstance(resolution, bool) or not isinstance(resolution, int | np.integer):
        raise InvalidInputError(
            f"resolution must be an integer number of pixels, got {resolution!r}")
    if not MIN_RESOLUTION <= resolution <= MAX_RESOLUTION:
        raise InvalidInputError(f"resolution must be from {MIN_RESOLUTION} to {MAX_RESOLUTION} "
                                f"pixels, got {resolution}")
    return int(resolution)


def _validated_contour(contour: np.ndarray) -> np.ndarray:
    try:
        points = np.asarray(contour, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InvalidInputError("contour must be an (n, 2) array of floats") from error
    if points.ndim != 2 or points.shape[1] != 2:
        raise InvalidInputError(f"contour must have shape (n, 2), got {points.shape}")
    if points.shape[0] < 3:
        raise InvalidInputError(f"contour needs at least 3 vertices, got {points.shape[0]}")
    if not np.isfinite(points).all():
        raise InvalidInputError("contour holds non-finite coordinates (nan or inf)")
    return points
