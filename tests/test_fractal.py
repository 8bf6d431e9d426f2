"""Box-counting dimension (seed 003, eq 15): exact fractals, closed-form counts, invariances.

Two estimators appear here. On the *aligned* grid (lines at the bounding-box corner) a set
built on the lattice of the box sizes has exact counts, so lattice fractals and lines give
their exact dimension. The default estimator averages ``log N`` over random grid offsets
and fits box sizes up to half the extent, as the paper prescribes; its counts are checked
against closed forms, and its values sit below the exact dimension by the boundary effect
of the largest boxes (a filled square gives 1.88, not 2, at 512 px).
"""


import numpy as np
import pytest
from matplotlib.path import Path

from shapes.fractal import (
    box_counting_dimension,
    box_counts,
    default_box_sizes,
    fractal_dimension,
    rasterize,
)


def _self_similar(motif, level):
    """Boolean image of a lattice fractal: each True cell of `motif` holds a copy."""
    motif = np.asarray(motif, dtype=bool)
    image = np.ones((1, 1), dtype=bool)
    for _ in range(level):
        image = np.kron(motif, image)
    return image


SIERPINSKI_CARPET = [[1, 1, 1], [1, 0, 1], [1, 1, 1]]
VICSEK = [[0, 1, 0], [1, 1, 1], [0, 1, 0]]
SIERPINSKI_TRIANGLE = [[1, 0], [1, 1]]


def _fixed_grid_count(mask, size, dy, dx):
    """Naive reference: pad the cropped mask by (dy, dx), tile it with boxes, count hits."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    region = mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    height = -(-(region.shape[0] + dy) // size) * size
    width = -(-(region.shape[1] + dx) // size) * size
    padded = np.zeros((height, width), dtype=bool)
    padded[dy : dy + region.shape[0], dx : dx + region.shape[1]] = region
    return int(padded.reshape(height // size, size, width // size, size).any(axis=(1, 3)).sum())


def _disc(diameter, centre_shift=(0.0, 0.0), margin=2):
    """Pixels whose centre lies in a disc of `diameter` px (centre shifted by sub-pixels)."""
    n = int(diameter) + 2 * margin
    y, x = np.mgrid[0:n, 0:n] + 0.5
    centre_y, centre_x = n / 2 + centre_shift[0], n / 2 + centre_shift[1]
    return (x - centre_x) ** 2 + (y - centre_y) ** 2 <= (diameter / 2) ** 2


def _star(n_points=2048):
    theta = np.linspace(0.0, 2.0 * np.pi, n_points, endpoint=False)
    radius = (
        1.0
        + 0.2 * np.sin(2 * theta)
        + 0.05 * np.sin(3 * theta + 1)
        + 0.01 * np.sin(17 * theta + 2)
        + 0.003 * np.sin(40 * theta)
    )
    return np.column_stack([radius * np.cos(theta), radius * np.sin(theta)])


def _rotated(points, angle):
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return points @ rotation.T


# --- counting machinery -------------------------------------------------------------------


def test_counts_equal_naive_tiling_for_every_stored_offset():
    rng = np.random.default_rng(7)
    # A blob with holes and isolated pixels, off-centre in a larger frame.
    mask = np.zeros((160, 190), dtype=bool)
    mask[20:137, 31:170] = rng.random((117, 139)) < 0.3
    mask[60:90, 50:120] = True
    counts = box_counts(mask, offsets=16, seed=3)
    assert counts.counts.shape == (16, counts.sizes.size)
    for i in range(counts.counts.shape[0]):
        for j, size in enumerate(counts.sizes):
            dy, dx = counts.grid_offsets[i, j]
            assert 0 <= dy < size and 0 <= dx < size
            assert counts.counts[i, j] == _fixed_grid_count(mask, int(size), int(dy), int(dx))


def test_default_box_sizes_span_one_pixel_to_half_the_extent():
    assert default_box_sizes(400).tolist() == [
        1, 2, 3, 4, 6, 9, 12, 18, 25, 35, 50, 71, 100, 141, 200
    ]  # fmt: skip
    assert default_box_sizes(512).tolist() == [
        1, 2, 3, 4, 6, 8, 11, 16, 23, 32, 45, 64, 91, 128, 181, 256
    ]  # fmt: skip
    for extent in (4, 5, 37, 729, 1001):
        sizes = default_box_sizes(extent)
        assert sizes[0] == 1 and sizes[-1] == extent // 2
        assert np.all(np.diff(sizes) > 0)


def test_fit_is_the_least_squares_slope_of_mean_log_counts():
    mask = _disc(120)
    counts = box_counts(mask, offsets=16, seed=0)
    x = np.log(1.0 / counts.sizes)
    y = np.log(counts.counts).mean(axis=0)
    slope = np.sum((x - x.mean()) * (y - y.mean())) / np.sum((x - x.mean()) ** 2)
    assert counts.dimension == pytest.approx(slope, abs=1e-12)
    assert box_counting_dimension(mask, offsets=16, seed=0) == counts.dimension


# --- exact fractals -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("motif", "level", "copies", "scale"),
    [
        (SIERPINSKI_CARPET, 6, 8, 3),  # 729 px, log 8 / log 3 = 1.8928
        (VICSEK, 6, 5, 3),  # 729 px, log 5 / log 3 = 1.4650
        (SIERPINSKI_TRIANGLE, 9, 3, 2),  # 512 px, log 3 / log 2 = 1.5850
    ],
)
def test_lattice_fractals_have_their_similarity_dimension(motif, level, copies, scale):
    mask = _self_similar(motif, level)
    # Box sizes of the construction on its own lattice: a box of side scale**k holds one
    # level-k copy, so N = copies**(level - k) exactly and the fit is exact.
    sizes = scale ** np.arange(level)
    counts = box_counts(mask, box_sizes=sizes, aligned=True)
    assert counts.counts[0].tolist() == [copies ** (level - k) for k in range(level)]
    exact = np.log(copies) / np.log(scale)
    assert abs(counts.dimension - exact) < 1e-9


# --- lines and the square: closed-form counts --------------------------------------------------


def test_straight_lines_on_the_aligned_grid_have_dimension_one():
    length = 1024
    horizontal = np.zeros((5, length), dtype=bool)
    horizontal[2] = True
    diagonal = np.eye(length, dtype=bool)
    anti_diagonal = diagonal[::-1]
    for line in (horizontal, diagonal, anti_diagonal):
        # Powers of two divide the length: N = length / r, exactly 1.
        exact = box_counting_dimension(line, box_sizes=2 ** np.arange(10), aligned=True)
        assert abs(exact - 1.0) < 1e-9
        # The paper's sizes 1 ... length / 2 (not divisors): N = ceil(length / r).
        assert abs(box_counting_dimension(line, aligned=True) - 1.0) < 0.03  # measured 0.994


def test_offset_counts_of_a_horizontal_line_are_ceil_length_plus_offset_over_r():
    length = 1024
    line = np.ones((1, length), dtype=bool)
    counts = box_counts(line, offsets=16, seed=1)
    dx = counts.grid_offsets[:, :, 1]
    assert np.array_equal(counts.counts, -(-(length + dx) // counts.sizes))
    # Averaged over uniform offsets N = length / r + 1 (a segment meets one more box than
    # it spans); the largest boxes make the slope fall to 0.948, and the estimator matches
    # that continuum prediction.
    sizes = counts.sizes
    predicted = -np.polyfit(np.log(sizes), np.log(length / sizes + 1.0), 1)[0]
    assert abs(counts.dimension - predicted) < 0.003
    # Away from the largest boxes (r <= length / 16) the same estimator gives 1.
    small = sizes[sizes <= length / 16]
    assert abs(box_counting_dimension(line, box_sizes=small, offsets=16) - 1.0) < 0.03


def test_offset_counts_of_a_diagonal_line_follow_the_grid_line_crossings():
    length = 1024
    diagonal = np.eye(length, dtype=bool)
    counts = box_counts(diagonal, offsets=16, seed=2)
    dy, dx = counts.grid_offsets[:, :, 0], counts.grid_offsets[:, :, 1]
    sizes = counts.sizes

    # Pixel (i, i) enters a new box row when (i + dy) % r == 0 and a new column when
    # (i + dx) % r == 0, for i = 1 ... length - 1: floor((length - 1 + d) / r) times each,
    # once (not twice) when dy == dx.
    def crossings(offset):
        return (length - 1 + offset) // sizes

    expected = 1 + crossings(dy) + crossings(dx) - np.where(dy == dx, crossings(dy), 0)
    assert np.array_equal(counts.counts, expected)


def test_filled_square_is_below_two_by_the_boundary_of_the_largest_boxes():
    side = 512
    square = np.ones((side, side), dtype=bool)
    # Exactly 2 on the aligned grid with divisors of the side.
    assert abs(box_counting_dimension(square, box_sizes=2 ** np.arange(9), aligned=True) - 2) < 1e-9
    counts = box_counts(square, offsets=16, seed=0)
    dy, dx = counts.grid_offsets[:, :, 0], counts.grid_offsets[:, :, 1]
    expected = -(-(side + dy) // counts.sizes) * -(-(side + dx) // counts.sizes)
    assert np.array_equal(counts.counts, expected)
    # Over uniform offsets N = (side / r + 1)**2, whose fit over 1 ... side / 2 is 1.877:
    # the bound below 2 is this boundary term, not noise.
    sizes = counts.sizes
    predicted = -np.polyfit(np.log(sizes), 2 * np.log(side / sizes + 1.0), 1)[0]
    assert abs(counts.dimension - predicted) < 0.005  # measured 1.8773 vs 1.8768
    assert 1.86 < counts.dimension < 1.9


# --- the disc: offsets and resolution -----------------------------------------------------------


def test_disc_offset_average_lies_within_single_placement_values_and_is_seed_stable():
    diameter = 400
    average = box_counting_dimension(_disc(diameter), offsets=16, seed=0)
    # Single placements: the disc at sub-pixel and pixel shifts on one fixed grid anchored
    # at the image corner, counted by the naive tiling.
    rng = np.random.default_rng(11)
    single = []
    for _ in range(16):
        mask = _disc(diameter, centre_shift=rng.uniform(-0.5, 0.5, 2))
        frame = np.zeros((mask.shape[0] + 256, mask.shape[1] + 256), dtype=bool)
        y0, x0 = rng.integers(0, 256, 2)
        frame[y0 : y0 + mask.shape[0], x0 : x0 + mask.shape[1]] = mask
        rows = np.flatnonzero(frame.any(axis=1))
        cols = np.flatnonzero(frame.any(axis=0))
        sizes = default_box_sizes(max(rows[-1] - rows[0], cols[-1] - cols[0]) + 1)
        log_counts = [
            np.log(_fixed_grid_count(frame, int(s), int(rows[0] % s), int(cols[0] % s)))
            for s in sizes
        ]
        single.append(-np.polyfit(np.log(sizes), log_counts, 1)[0])
    assert min(single) <= average <= max(single)  # measured 1.842 in [1.832, 1.873]
    assert max(single) - min(single) > 0.02  # placement matters for one grid
    seeds = [box_counting_dimension(_disc(diameter), offsets=16, seed=s) for s in range(16)]
    assert np.std(seeds) < 0.01  # measured 0.002


def test_disc_dimension_rises_with_resolution_and_stays_below_two():
    values = [box_counting_dimension(_disc(d)) for d in (200, 400, 800)]
    # Measured 1.813, 1.842, 1.870: the boundary boxes weigh less as the disc is resolved.
    assert values[0] < values[1] < values[2] < 1.9
    assert values[0] > 1.78


# --- rasterisation and fractal_dimension --------------------------------------------------------


def test_rasterize_matches_matplotlib_point_in_polygon_at_pixel_centres():
    contour = _star(2048)
    resolution = 128
    mask = rasterize(contour, resolution)
    lower = contour.min(axis=0)
    pixel = (contour.max(axis=0) - lower).max() / resolution
    rows, cols = np.mgrid[0 : mask.shape[0], 0 : mask.shape[1]]
    centres = np.column_stack(
        [lower[0] + (cols.ravel() + 0.5) * pixel, lower[1] + (rows.ravel() + 0.5) * pixel]
    )
    inside = Path(contour).contains_points(centres).reshape(mask.shape)
    assert mask.shape[1] == resolution or mask.shape[0] == resolution
    assert np.array_equal(mask, inside)


def test_rasterize_fills_simple_polygons_exactly():
    square = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]])
    assert rasterize(square, 64).all() and rasterize(square, 64).shape == (64, 64)
    # Clockwise order and a repeated closing vertex give the same image.
    assert np.array_equal(rasterize(square[::-1], 64), rasterize(square, 64))
    assert np.array_equal(rasterize(np.vstack([square, square[:1]]), 64), rasterize(square, 64))
    # An L shape (concave): three of four quadrants.
    ell = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)
    mask = rasterize(ell, 32)
    assert mask.sum() == 3 * 16 * 16
    assert not mask[16:, 16:].any()
    # A disc polygon fills pi R**2 pixels to within the polygon's chord error.
    theta = np.linspace(0.0, 2.0 * np.pi, 4096, endpoint=False)
    disc = rasterize(np.column_stack([np.cos(theta), np.sin(theta)]), 400)
    assert disc.sum() == pytest.approx(np.pi * 200**2, rel=2e-3)


def test_fractal_dimension_of_a_circle_equals_that_of_the_pixel_disc():
    theta = np.linspace(0.0, 2.0 * np.pi, 4096, endpoint=False)
    circle = 3.7 * np.column_stack([np.cos(theta), np.sin(theta)])
    assert fractal_dimension(circle, resolution=400) == pytest.approx(
        box_counting_dimension(_disc(400)), abs=0.005
    )


def test_particle_dimension_is_independent_of_rotation_translation_and_units():
    star = _star(2048)
    resolution = 512
    pixel = np.ptp(star, axis=0).max() / resolution
    rng = np.random.default_rng(5)
    values = []
    for angle in np.linspace(0.0, np.pi, 10, endpoint=False):
        particle = _rotated(star, angle)
        value = fractal_dimension(particle, resolution=resolution)
        # The pixel grid is anchored at the bounding box: sub-pixel shifts change nothing.
        shifted = particle + rng.uniform(0.0, 1.0, 2) * pixel
        assert fractal_dimension(shifted, resolution=resolution) == pytest.approx(value, abs=1e-9)
        values.append(value)
    assert np.std(values) < 0.01  # measured 0.004
    assert 1.8 < np.mean(values) < 1.9
    assert fractal_dimension(1e-3 * star) == pytest.approx(fractal_dimension(star), abs=1e-9)


# --- validation ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("mask", "message"),
    [
        (np.ones(10, dtype=bool), "2D"),
        (np.ones((3, 3, 3), dtype=bool), "2D"),
        (np.full((8, 8), "a"), "dtype"),
        (np.full((8, 8), 0.5), "only 0 and 1"),
        (np.zeros((8, 8), dtype=bool), "empty"),
        (np.ones((3, 3), dtype=bool), "at least 4 px"),
    ],
)
def test_invalid_masks_raise(mask, message):
    with pytest.raises(ValueError, match=message):
        box_counting_dimension(mask)


def test_numeric_zero_one_masks_are_accepted():
    mask = _disc(64)
    assert box_counting_dimension(mask.astype(np.uint8)) == box_counting_dimension(mask)


@pytest.mark.parametrize("offsets", [0, -3, 2.5, True])
def test_invalid_offsets_raise(offsets):
    with pytest.raises(ValueError, match="offsets"):
        box_counting_dimension(_disc(32), offsets=offsets)


@pytest.mark.parametrize("box_sizes", [[4], [0, 2], [1.5, 3.0], [[1, 2]]])
def test_invalid_box_sizes_raise(box_sizes):
    with pytest.raises(ValueError, match="box_sizes"):
        box_counting_dimension(_disc(32), box_sizes=box_sizes)


@pytest.mark.parametrize(
    ("contour", "message"),
    [
        (np.zeros((5, 3)), r"\(n, 2\)"),
        (np.zeros(6), r"\(n, 2\)"),
        (np.array([[0.0, 0.0], [1.0, 1.0]]), "at least 3"),
        (np.array([[0.0, 0.0], [1.0, np.nan], [0.0, 1.0]]), "non-finite"),
        (np.array([[0.0, 0.0], [np.inf, 0.0], [0.0, 1.0]]), "non-finite"),
        (np.ones((4, 2)), "zero extent"),
        ([["a", "b"], ["c", "d"], ["e", "f"]], "floats"),
    ],
)
def test_invalid_contours_raise(contour, message):
    with pytest.raises(ValueError, match=message):
        fractal_dimension(contour)


@pytest.mark.parametrize("resolution", [15, 0, -512, 64.0])
def test_invalid_resolutions_raise(resolution):
    with pytest.raises(ValueError, match="resolution"):
        fractal_dimension(_star(64), resolution=resolution)
