"""Crushing measures: the first-major-peak rule on synthetic curves, fragments by flood fill."""


import naive
import numpy as np
import pytest

import fdem
from fdem.post.measures import first_major_peak, fragments


def _ramp_peak_drop(n=600, peak_at=300, peak=1.0):
    """Linear rise to ``peak`` at ``peak_at``, then a fall to 30 % over 30 samples."""
    force = np.empty(n)
    force[: peak_at + 1] = np.linspace(0.0, peak, peak_at + 1)
    fall = np.linspace(peak, 0.3 * peak, 31)[1:]
    force[peak_at + 1: peak_at + 31] = fall
    force[peak_at + 31:] = 0.3 * peak
    return force


@pytest.mark.parametrize("seed", range(5))
def test_noise_of_five_percent_creates_no_peak(seed):
    rng = np.random.default_rng(seed)
    clean = _ramp_peak_drop()
    noisy = clean + rng.uniform(-0.05, 0.05, clean.shape)
    peak = first_major_peak(noisy)
    assert peak.found
    assert abs(peak.index - 300) <= 5  # the genuine peak, not an early noise maximum
    assert peak.force == pytest.approx(1.0, abs=0.05)
    # noise alone on a rising curve: no peak at all
    rising = np.linspace(0.0, 1.0, 600) + rng.uniform(-0.05, 0.05, 600)
    assert not first_major_peak(rising).found


def test_first_peak_is_reported_before_a_higher_second_one():
    first = _ramp_peak_drop(n=400, peak_at=150, peak=1.0)[:250]
    second = np.linspace(0.3, 1.4, 200)
    force = np.concatenate([first, second, np.linspace(1.4, 0.2, 50)])
    peak = first_major_peak(force)
    assert peak.found and peak.index == 150 and peak.force == pytest.approx(1.0)


def test_a_small_local_load_drop_is_not_the_major_peak():
    force = np.linspace(0.0, 1.0, 300)
    force[100:110] -= 0.08 * force[100]  # an 8 % local drop, recovered
    force = np.concatenate([force, np.linspace(1.0, 0.2, 40)])
    peak = first_major_peak(force)
    assert peak.found and peak.index == 299


def test_peak_rule_refuses_bad_input():
    with pytest.raises(fdem.InvalidInputError, match="finite"):
        first_major_peak([0.0, np.nan, 1.0])
    with pytest.raises(fdem.InvalidInputError, match="drop"):
        first_major_peak([0.0, 1.0], drop=1.5)
    with pytest.raises(fdem.InvalidInputError, match="post_peak"):
        fdem.Stop(strain=0.01, post_peak=0.9)


@pytest.mark.parametrize("fraction", [0.0, 0.2, 0.5, 0.8])
def test_fragment_labels_equal_an_independent_flood_fill(fraction):
    theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    mesh = fdem.insert_cohesive(fdem.mesh_contour(5e-3 * np.column_stack(
        [np.cos(theta), np.sin(theta)]), 1e-3))
    rng = np.random.default_rng(3)
    failed = rng.random(mesh.n_cohesive) < fraction
    result = fragments(mesh, failed)
    expected = naive.flood_fill(mesh, failed)
    assert naive.same_partition(result.labels, expected)
    assert result.n_pieces == len(set(expected.tolist()))
    assert result.areas.sum() == pytest.approx(mesh.solid.area, rel=1e-12)
    assert np.all(np.diff(result.areas) <= 0)
    assert result.mass_fractions.sum() == pytest.approx(1.0)
    if fraction == 0.0:
        assert result.n_fragments == result.n_pieces == 1


def test_a_straight_cut_gives_two_fragments():
    square = np.array([[0.0, 0.0], [1e-2, 0.0], [1e-2, 1e-2], [0.0, 1e-2]])
    mesh = fdem.insert_cohesive(fdem.mesh_contour(square, 1e-3))
    mid = 0.5 * (mesh.points[mesh.cohesive_side_a[:, 0]] + mesh.points[mesh.cohesive_side_a[:, 1]])
    centroids = mesh.points[mesh.triangles].mean(axis=1)
    side = centroids[:, 0] < 5e-3
    a, b = mesh.cohesive_triangles.T
    failed = side[a] != side[b]
    result = fragments(mesh, failed)
    assert result.n_pieces == 2 and result.n_fragments == 2
    assert mid[failed].shape[0] > 0
    np.testing.assert_allclose(result.diameters, np.sqrt(4 * result.areas / np.pi))


def test_a_run_stopped_before_any_failure_has_one_fragment():
    theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    disc = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
    result = fdem.crush(disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=5e-4),
                        loading=fdem.Loading(speed=0.1))
    assert not result.failed.any()
    assert result.n_fragments == 1 and result.fragments.n_pieces == 1
    assert not result.peak.found and np.isnan(result.peak_force)


def test_small_disc_to_the_post_peak_stop():
    """A 2 mm disc crushed to the default stop: a major peak, strengths from it."""
    theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    disc = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
    result = fdem.crush(disc, mesh_size=0.25e-3, loading=fdem.Loading(speed=0.1))
    assert result.stop_reason == "post_peak"
    assert result.peak.found
    d = result.scene.diameter
    assert result.crushing_strength == pytest.approx(0.9 * result.peak_force / d)
    assert result.brazilian_strength == pytest.approx(2 * result.peak_force / (np.pi * d))
    top, bottom = result.peak_forces_top_bottom
    assert top >= result.peak_force * 0.98 and bottom >= result.peak_force * 0.98
    assert 0 < result.elastic_energy_at_peak < result.history["external_work"][-1]
    assert result.energy_balance_error < 0.02
    assert result.failed.any()


def test_a_peak_without_a_crack_is_not_a_fracture_peak():
    """An elongated particle between frictionless platens, leaning: it tips over and the
    force falls with no failed face; with a crack the peak is a fracture peak."""
    theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    ellipse = np.column_stack([2e-3 * np.cos(theta), 1e-3 * np.sin(theta)])
    angle = 0.6
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    leaning = ellipse @ rotation.T
    tipped = fdem.crush(leaning, mesh_size=0.3e-3, stop=fdem.Stop(strain=0.2, post_peak=0.5),
                        platens=fdem.Platens(friction=0.0), loading=fdem.Loading(speed=0.1))
    assert tipped.stop_reason == "post_peak" and tipped.peak.found
    assert not tipped.failed.any()
    assert not tipped.peak_is_fracture
    disc = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
    broken = fdem.crush(disc, mesh_size=0.25e-3, loading=fdem.Loading(speed=0.1))
    assert broken.peak.found and broken.peak_is_fracture


def test_projection_of_the_intact_mesh_has_the_contours_dimension():
    """The union of a disc's triangles rasterises like its contour (same pixel rule)."""
    import shapes
    from fdem.post.measures import projection_dimension, rasterize_triangles
    from shapes.fractal import rasterize

    theta = np.linspace(0.0, 2.0 * np.pi, 512, endpoint=False)
    disc = 5e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
    mesh = fdem.mesh_contour(disc, 1e-3)
    mask = rasterize_triangles(mesh.points, mesh.triangles, 512)
    contour_mask = rasterize(disc, 512)
    assert mask.shape == contour_mask.shape
    # pixels differ only along the boundary (the mesh's chords against the 512-gon)
    assert (mask != contour_mask).sum() < 0.01 * contour_mask.sum()
    assert projection_dimension(mesh.points, mesh.triangles) == pytest.approx(
        shapes.fractal_dimension(disc), abs=2e-3)


def test_triangles_and_their_polygon_rasterise_to_the_same_pixels():
    """A convex heptagon and its fan of triangles share one pixel frame: the same image,
    pixel for pixel, at any offset and scale (no pixel centre lies on an edge here), and
    the triangle raster refuses what the contour raster refuses."""
    from fdem.errors import InvalidInputError
    from fdem.post.measures import rasterize_triangles
    from shapes.fractal import rasterize

    theta = 2.0 * np.pi * (np.arange(7) + 0.1234) / 7
    polygon = np.column_stack([1.3 * np.cos(theta), 0.7 * np.sin(theta)])
    fan = np.array([[0, k, k + 1] for k in range(1, 6)])
    for offset, scale in ((0.0, 1.0), (12.345, 1e-3)):
        points = offset + scale * polygon
        image = rasterize(points, 64)
        assert image.shape == (35, 64) and image.sum() > 1000
        np.testing.assert_array_equal(rasterize_triangles(points, fan, 64), image)
    for bad in (8, 64.5, 10**6):
        with pytest.raises(InvalidInputError, match="resolution must"):
            rasterize_triangles(polygon, fan, bad)
    with pytest.raises(InvalidInputError, match="the mesh has zero extent"):
        rasterize_triangles(np.ones((7, 2)), fan, 64)


def test_broken_projection_shows_the_gap_between_fragments():
    """The two halves of a square pulled apart (own nodes per triangle): the gap empties
    pixels, and the dimension of the split projection is below that of the closed one."""
    from fdem.post.measures import projection_dimension, rasterize_triangles

    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float) * 1e-2
    mesh = fdem.insert_cohesive(fdem.mesh_contour(square, 1e-3))
    right = mesh.points[mesh.triangles].mean(axis=1)[:, 0] > 0.5e-2
    split = mesh.points.copy()
    split[mesh.triangles[right].ravel(), 0] += 0.05e-2
    closed = rasterize_triangles(mesh.points, mesh.triangles)
    opened = rasterize_triangles(split, mesh.triangles)
    def runs(row):
        """Number of separate filled runs in a row of pixels."""
        return int(np.count_nonzero(np.diff(row.astype(int)) == 1) + row[0])

    # every row of the closed square is one run, of the split one two (the gap)
    assert all(runs(row) == 1 for row in closed)
    assert np.mean([runs(row) == 2 for row in opened]) > 0.95
    assert projection_dimension(split, mesh.triangles) < projection_dimension(
        mesh.points, mesh.triangles)
