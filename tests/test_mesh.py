"""Meshing of particle contours with gmsh: accuracy, quality, robustness, determinism."""

from __future__ import annotations

import logging
import os
import resource
import sys

import numpy as np
import pytest

import fdem
import shapes
from fdem.contour import intersecting_segments, polygon_area, resampled_contour

SIZE = 1e-3  # the paper's mesh size, 1 mm
RADIUS = 0.025  # 50 mm disc


def disc(radius: float = RADIUS, n: int = 2000) -> np.ndarray:
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


def rough_contour(seed: int, roughness: float, elongation: float, n: int = 2000) -> np.ndarray:
    """A rough Fourier particle of 50 mm area-equivalent diameter (eqs 19-24 of seed 003).

    F_2 = ``elongation``, F_3 = 0.06, F_16 from eq 24 for ``roughness``, random phases.
    At n = 64 the amplitude is 0.0014-0.0043 for roughness 0.001-0.003: features much
    finer than 1 mm.
    """
    f16 = 90.8634 * roughness + 0.0002
    return shapes.synthesize(shapes.amplitudes_from_controls(elongation, 0.06, f16), seed, n)


def rss_bytes() -> int:
    """Resident set size now (Linux), else the peak RSS."""
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:
        scale = 1 if sys.platform == "darwin" else 1024
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


@pytest.fixture(scope="module")
def disc_mesh() -> fdem.TriMesh:
    return fdem.mesh_contour(disc(), SIZE)


# ------------------------------------------------------------------ the 50 mm disc


def test_disc_area_edge_length_and_angles(disc_mesh):
    quality = disc_mesh.quality
    assert abs(disc_mesh.area / (np.pi * RADIUS**2) - 1.0) <= 0.005
    assert abs(quality.edge_length_mean / SIZE - 1.0) <= 0.2
    assert quality.min_angle >= 20.0
    # About area / (sqrt(3)/4 size^2) triangles: the "~5000".
    assert 4000 < quality.n_triangles < 6000


def test_disc_arrays_are_frozen_ccw_and_typed(disc_mesh):
    assert disc_mesh.points.dtype == np.float64 and disc_mesh.points.flags.c_contiguous
    assert disc_mesh.triangles.dtype == np.int64 and disc_mesh.triangles.flags.c_contiguous
    assert disc_mesh.points.shape[1] == 2 and disc_mesh.triangles.shape[1] == 3
    assert not disc_mesh.points.flags.writeable and not disc_mesh.triangles.flags.writeable
    p = disc_mesh.points[disc_mesh.triangles]
    u, v = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    assert np.all(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0] > 0)
    # Every node is used by a triangle.
    assert np.all(np.bincount(disc_mesh.triangles.ravel(), minlength=disc_mesh.n_nodes) > 0)


def test_disc_boundary_is_one_ccw_loop_of_size_spaced_nodes_on_the_contour(disc_mesh):
    (loop,) = disc_mesh.boundary_loops
    boundary = disc_mesh.points[loop]
    assert polygon_area(boundary) > 0
    spacing = np.linalg.norm(np.roll(boundary, -1, axis=0) - boundary, axis=1)
    assert spacing.max() <= SIZE * (1 + 1e-9)
    # The area-preserving offset moves nodes by about size^2 / (12 r): microns.
    assert np.abs(np.linalg.norm(boundary, axis=1) - RADIUS).max() < 1e-5


def test_same_input_gives_the_same_mesh(disc_mesh):
    again = fdem.mesh_contour(disc(), SIZE)
    assert np.array_equal(again.points, disc_mesh.points)
    assert np.array_equal(again.triangles, disc_mesh.triangles)


def test_clockwise_and_explicitly_closed_input_mesh_identically(disc_mesh):
    contour = disc()
    clockwise = fdem.mesh_contour(contour[::-1], SIZE)
    closed = fdem.mesh_contour(np.vstack([contour, contour[:1]]), SIZE)
    for other in (clockwise, closed):
        assert np.array_equal(other.points, disc_mesh.points)
        assert np.array_equal(other.triangles, disc_mesh.triangles)


def test_finer_size_gives_more_smaller_elements(disc_mesh):
    fine = fdem.mesh_contour(disc(), SIZE / 2)
    assert abs(fine.quality.edge_length_mean / (SIZE / 2) - 1.0) <= 0.2
    assert 3.5 < fine.n_triangles / disc_mesh.n_triangles < 4.5


@pytest.mark.parametrize("algorithm", sorted(fdem.mesh.ALGORITHMS))
def test_every_algorithm_gives_a_good_mesh(algorithm):
    mesh = fdem.mesh_contour(disc(0.01, 400), SIZE, algorithm=algorithm)
    assert mesh.quality.min_angle >= 20.0
    assert mesh.area == pytest.approx(np.pi * 0.01**2, rel=1e-3)


def test_unknown_algorithm_is_rejected():
    with pytest.raises(ValueError, match="algorithm"):
        fdem.mesh_contour(disc(), SIZE, algorithm="quadtree")


def test_quality_is_logged_not_printed(capfd):
    fdem.mesh_contour(disc(0.005, 200), SIZE)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


# ------------------------------------------------------------------ resampling rule


def test_corners_of_a_polygon_are_kept_exactly():
    side = 0.0105  # not a multiple of the size: corners are not hit by equal spacing
    square = np.array([[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]])
    mesh = fdem.mesh_contour(square, SIZE)
    for corner in square:
        assert np.any(np.all(mesh.points == corner, axis=1))
    assert mesh.area == pytest.approx(side**2, rel=1e-12)
    assert mesh.quality.min_angle >= 30.0


def test_resampled_boundary_spacing_and_area():
    contour = rough_contour(0, 0.003, 0.1)
    for preserve in (False, True):
        boundary = resampled_contour(contour, SIZE, preserve_area=preserve)
        spacing = np.linalg.norm(np.roll(boundary, -1, axis=0) - boundary, axis=1)
        # The area offset lengthens edges on convex stretches by ~offset * turning angle.
        assert spacing.max() <= SIZE * (1 + (1e-3 if preserve else 1e-9))
        assert len(intersecting_segments(boundary)) == 0
        error = polygon_area(boundary) / polygon_area(contour) - 1.0
        assert abs(error) < (1e-12 if preserve else 5e-3)


def test_small_disc_keeps_its_area_thanks_to_the_offset():
    contour = disc(0.005, 400)
    # Chords at 1 mm alone lose (2 pi h / P)^2 / 6 = 0.66 % on a 10 mm disc.
    plain = fdem.mesh_contour(contour, SIZE, preserve_area=False)
    assert plain.area / polygon_area(contour) - 1.0 == pytest.approx(-0.0066, abs=0.0005)
    kept = fdem.mesh_contour(contour, SIZE)
    assert kept.area == pytest.approx(polygon_area(contour), rel=1e-9)


ROUGH_CASES = [
    (seed, rg, ei)
    for seed, (rg, ei) in enumerate(
        [(rg, ei) for rg in (0.001, 0.002, 0.003) for ei in (0.05, 0.15)] * 2
    )
]


@pytest.mark.parametrize(("seed", "roughness", "elongation"), ROUGH_CASES)
def test_rough_synthetic_particles(seed, roughness, elongation):
    contour = rough_contour(seed, roughness, elongation)
    area = polygon_area(contour)
    mesh = fdem.mesh_contour(contour, SIZE)
    assert abs(mesh.area / area - 1.0) <= 0.005
    assert mesh.quality.min_angle >= 15.0
    assert len(mesh.boundary_loops) == 1
    # The resampling alone, without the offset, already meets the area requirement.
    plain = fdem.mesh_contour(contour, SIZE, preserve_area=False)
    assert abs(plain.area / area - 1.0) <= 0.005


def test_table2_particles():
    from studies.bench.meshing import table2_contours

    particles = table2_contours(30)
    assert len(particles) == 30
    for _, contour in particles:
        area = polygon_area(fdem.normalized_contour(contour))
        mesh = fdem.mesh_contour(contour, SIZE)
        assert abs(mesh.area / area - 1.0) <= 0.005
        assert mesh.quality.min_angle >= 15.0
        plain = fdem.mesh_contour(contour, SIZE, preserve_area=False)
        assert abs(plain.area / area - 1.0) <= 0.005


def test_benchmark_script_runs_at_a_small_size(capsys):
    from studies.bench import meshing as bench_mesh

    bench_mesh.main(["--runs", "1"])
    out = capsys.readouterr().out
    assert "50 mm disc at 1 mm" in out and "50 mm disc at 0.5 mm" in out
    assert "cohesive elements" in out and "min angle" in out


def test_benchmark_table2_runs_at_a_small_size(capsys):
    from studies.bench import meshing as bench_mesh

    bench_mesh.bench_table2(per_group=1)
    out = capsys.readouterr().out
    assert "9 particles" in out and "smallest angle" in out and "Rg=0.003" in out


# ------------------------------------------------------------------ state and memory


def test_many_meshes_do_not_grow_memory():
    contour = disc(0.005, 400)
    for _ in range(20):
        fdem.mesh_contour(contour, SIZE)
    before = rss_bytes()
    for _ in range(500):
        mesh = fdem.mesh_contour(contour, SIZE)
    after = rss_bytes()
    assert mesh.n_triangles > 100
    assert after <= 1.10 * before, f"RSS grew from {before / 1e6:.1f} MB to {after / 1e6:.1f} MB"


def test_gmsh_is_left_as_found():
    import gmsh

    assert not gmsh.isInitialized()
    fdem.mesh_contour(disc(0.005, 200), SIZE)
    assert not gmsh.isInitialized()


def test_a_callers_gmsh_session_is_borrowed_and_restored():
    import gmsh

    gmsh.initialize(argv=[], readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("mine")
        gmsh.model.geo.addPoint(0.0, 0.0, 0.0)
        gmsh.model.geo.synchronize()
        gmsh.option.setNumber("Mesh.Algorithm", 5)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 7.0)
        mesh = fdem.mesh_contour(disc(0.005, 200), SIZE)
        assert gmsh.model.getCurrent() == "mine"
        assert gmsh.model.getEntities(0) == [(0, 1)]
        assert gmsh.option.getNumber("Mesh.Algorithm") == 5
        assert gmsh.option.getNumber("Mesh.MeshSizeMax") == 7.0
    finally:
        gmsh.finalize()
    alone = fdem.mesh_contour(disc(0.005, 200), SIZE)
    assert np.array_equal(alone.points, mesh.points)
    assert np.array_equal(alone.triangles, mesh.triangles)


def test_a_gmsh_failure_is_reported_and_leaves_no_session(monkeypatch):
    import gmsh

    def fail(dim):
        raise Exception("simulated failure")

    monkeypatch.setattr(gmsh.model.mesh, "generate", fail)
    with pytest.raises(fdem.MeshingError, match="simulated failure"):
        fdem.mesh_contour(disc(0.005, 200), SIZE)
    assert not gmsh.isInitialized()


def test_verbose_lets_gmsh_talk(capfd):
    fdem.mesh_contour(disc(0.005, 200), SIZE, verbose=True)
    out, err = capfd.readouterr()
    assert "Meshing" in out + err


def test_position_and_units_do_not_matter():
    here = fdem.mesh_contour(disc(0.005, 200), SIZE)
    far = fdem.mesh_contour(disc(0.005, 200) + [1000.0, -500.0], SIZE)
    with pytest.warns(UserWarning, match=r"1e-08 m across .*DIAMETER_RANGE"):
        tiny = fdem.mesh_contour(disc(0.005, 200) * 1e-6, SIZE * 1e-6)
    # Rounding of the shifted or scaled input moves vertices by ~1e-13 of the size, which
    # can flip a Delaunay decision: compare the mesh's figures, not its exact topology.
    for other, scale in ((far, 1.0), (tiny, 1e-12)):
        assert other.n_triangles == pytest.approx(here.n_triangles, rel=0.03)
        assert other.area == pytest.approx(here.area * scale, rel=1e-9)
        assert other.quality.min_angle > 30.0
        assert other.quality.edge_length_mean == pytest.approx(
            here.quality.edge_length_mean * np.sqrt(scale), rel=0.02
        )


# ------------------------------------------------------------------ bad input


def _bowtie():
    return np.array([[0.0, 0.0], [0.01, 0.01], [0.01, 0.0], [0.0, 0.01]])


def _figure_eight(n=400):
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return 0.02 * np.column_stack([np.sin(t), np.sin(t) * np.cos(t)])


def _half_circle(n=200):
    t = np.linspace(0.0, np.pi, n)
    return 0.02 * np.column_stack([np.cos(t), np.sin(t)])


def _with_nan():
    contour = disc()
    contour[10, 1] = np.nan
    return contour


def _with_inf():
    contour = disc()
    contour[3, 0] = np.inf
    return contour


def _spike():
    # Goes out along a ray and comes straight back: a zero-width fold.
    return np.array(
        [
            [0.0, 0.0],
            [0.01, 0.0],
            [0.01, 0.01],
            [0.005, 0.01],
            [0.005, 0.02],
            [0.005, 0.01],
            [0.0, 0.01],
        ]
    )


@pytest.mark.parametrize(
    ("contour", "message"),
    [
        (_bowtie(), "self-intersecting"),
        (_figure_eight(), "self-intersecting"),
        (_spike(), "self-intersecting"),
        (_half_circle(), "open"),
        (_with_nan(), "non-finite"),
        (_with_inf(), "non-finite"),
        (np.zeros((5, 3)), "shape"),
        (np.array([[0.0, 0.0], [0.01, 0.0]]), "at least 3"),
        (np.array([[0.0, 0.0], [0.01, 0.0], [0.02, 0.0]]), "self-intersecting"),
        (np.array([[0.0, 0.0], [0.01, 0.0], [0.01, 1e-20]]), "no area"),
        ([["a", "b"], ["c", "d"], ["e", "f"]], "numeric"),
    ],
)
def test_bad_contours_raise_value_error(contour, message):
    with pytest.raises(ValueError, match=message):
        fdem.mesh_contour(contour, SIZE)


@pytest.mark.parametrize("size", [0.0, -1e-3, np.nan, np.inf, 0.03, 1.0, "1e-3", True])
def test_bad_sizes_raise_value_error(size):
    with pytest.raises(ValueError, match="size"):
        fdem.mesh_contour(disc(), size)


def test_narrow_neck_stays_open_and_meshes():
    # Two 10 mm squares joined by a neck 0.3 mm wide: at 1 mm the corners of the neck are
    # kept (two of four) and the neck meshes as a channel of small triangles.
    contour = np.array(
        [[0.0, 0.0], [0.01, 0.0], [0.01, 0.00485], [0.0104, 0.00485], [0.0104, 0.0],
         [0.0204, 0.0], [0.0204, 0.01], [0.0104, 0.01], [0.0104, 0.00515], [0.01, 0.00515],
         [0.01, 0.01], [0.0, 0.01]]
    )  # fmt: skip
    mesh = fdem.mesh_contour(contour, SIZE)
    assert mesh.area == pytest.approx(polygon_area(contour), rel=1e-9)
    assert mesh.quality.min_angle >= 20.0


def spiral(gap: float, n: int = 4000) -> np.ndarray:
    """A 2 mm wide band wound twice, turns ``gap`` apart (radii 3-9 mm)."""
    pitch = 2e-3 + gap
    theta = np.linspace(0.0, 4.0 * np.pi, n)
    inner = 3e-3 + pitch * theta / (2.0 * np.pi)
    outer = inner + 2e-3
    return np.vstack(
        [
            np.column_stack([outer * np.cos(theta), outer * np.sin(theta)]),
            np.column_stack([inner * np.cos(theta), inner * np.sin(theta)])[::-1],
        ]
    )


def test_gap_narrower_than_the_chords_sagitta_is_reported():
    # Chords of 1 mm on the 3-5 mm radius inner wall bulge 0.03-0.04 mm into a 0.02 mm gap.
    contour = spiral(2e-5)
    with pytest.raises(ValueError, match="closer than about the element size"):
        fdem.mesh_contour(contour, SIZE)
    mesh = fdem.mesh_contour(contour, 2e-4)
    assert len(mesh.boundary_loops) == 1
    assert mesh.quality.min_angle >= 20.0


def test_errors_belong_to_the_hierarchy():
    with pytest.raises(fdem.InvalidContourError):
        fdem.mesh_contour(_bowtie(), SIZE)
    with pytest.raises(fdem.InvalidInputError):
        fdem.mesh_contour(disc(), -1.0)
    assert issubclass(fdem.MeshingError, fdem.FdemError)


# ------------------------------------------------------------------ TriMesh itself


def test_quality_of_hand_made_triangles():
    equilateral = fdem.TriMesh([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3) / 2]], [[0, 1, 2]])
    assert equilateral.quality.min_angle == pytest.approx(60.0)
    assert equilateral.quality.worst_aspect_ratio == pytest.approx(1.0)
    right = fdem.TriMesh([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[0, 1, 2]])
    assert right.quality.min_angle == pytest.approx(45.0)
    assert right.quality.max_angle == pytest.approx(90.0)
    # R / (2 r) with R = sqrt(2) / 2 and r = (2 - sqrt(2)) / 2.
    assert right.quality.worst_aspect_ratio == pytest.approx((np.sqrt(2) / 2) / (2 - np.sqrt(2)))
    assert right.quality.edge_length_max == pytest.approx(np.sqrt(2))
    assert right.quality.n_boundary_edges == 3


def test_trimesh_reorients_clockwise_triangles_without_touching_the_input():
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    triangles = np.array([[0, 2, 1], [0, 2, 3]])
    mesh = fdem.TriMesh(points, triangles)
    assert np.array_equal(mesh.triangles, [[0, 1, 2], [0, 2, 3]])
    assert np.array_equal(triangles, [[0, 2, 1], [0, 2, 3]])
    assert points.flags.writeable
    assert mesh.area == pytest.approx(1.0)
    assert np.array_equal(mesh.edges, [[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]])
    assert mesh.is_boundary_edge.tolist() == [True, False, True, True, True]
    # Edge 0-2 runs 0 -> 2 in triangle 1 (on its left) and 2 -> 0 in triangle 0.
    assert np.array_equal(mesh.edge_triangles[1], [1, 0])


def test_trimesh_is_frozen():
    mesh = fdem.TriMesh([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[0, 1, 2]])
    with pytest.raises(AttributeError):
        mesh.points = np.zeros((3, 2))
    with pytest.raises(ValueError):
        mesh.points[0, 0] = 1.0


@pytest.mark.parametrize(
    ("points", "triangles", "message"),
    [
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[0, 1, 3]], "index"),
        ([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], [[0, 1, 2]], "zero area"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, np.nan]], [[0, 1, 2]], "non-finite"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[0.0, 1.0, 2.0]], "integers"),
        ([[0.0, 0.0, 0.0]], [[0, 0, 0]], "shape"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], np.empty((0, 3), dtype=int), "at least one"),
    ],
)
def test_trimesh_rejects_bad_arrays(points, triangles, message):
    with pytest.raises(ValueError, match=message):
        fdem.TriMesh(points, triangles)


def test_compacted_drops_unused_nodes():
    mesh = fdem.TriMesh([[9.0, 9.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[1, 2, 3]])
    compact = mesh.compacted()
    assert np.array_equal(compact.points, mesh.points[1:])
    assert np.array_equal(compact.triangles, [[0, 1, 2]])


def _rippled_disc(amplitude, harmonic=196, radius=0.025, n=8192):
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = radius * (1.0 + amplitude * np.sin(harmonic * theta))
    return np.column_stack([r * np.cos(theta), r * np.sin(theta)])


def test_an_unrefined_frontal_mesh_is_meshed_again_with_delaunay(caplog):
    """A 50 mm disc rippled by 0.37 mm at 0.8 mm wavelength: gmsh's frontal-Delaunay
    stops refining (340 triangles, 49 mm edges at size 1 mm); the mesh is made again
    with Delaunay, refined, with a warning."""
    contour = _rippled_disc(0.015)
    with caplog.at_level(logging.WARNING, logger="fdem.mesh"):
        mesh = fdem.mesh_contour(contour, 1e-3)
    assert "meshing again with delaunay" in caplog.text
    assert mesh.quality.edge_length_max <= 2e-3
    assert mesh.quality.area == pytest.approx(fdem.polygon_area(contour), rel=1e-9)
    assert len(mesh.triangles) > 0.8 * mesh.quality.area / (np.sqrt(3) / 4 * 1e-6)


def test_a_mesh_no_algorithm_refines_is_refused(monkeypatch):
    from fdem.mesh import meshing

    coarse = fdem.mesh_contour(_rippled_disc(0.0, n=64), 10e-3)
    monkeypatch.setattr(meshing, "_meshed", lambda *args: coarse)
    with pytest.raises(fdem.errors.MeshingError, match="not refined"):
        fdem.mesh_contour(_rippled_disc(0.0, n=64), 1e-3)
