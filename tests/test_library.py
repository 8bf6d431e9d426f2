import json
import zipfile

import numpy as np
import pytest

import shapes
from shapes.library import FORMAT_VERSION
from shapes.table2 import TABLE2_GROUPS

TOLERANCE = 0.05


@pytest.fixture(scope="module")
def table2_libraries():
    return {
        g.name: shapes.generate_library(g.EI, g.Rd, g.Rg, 20, tolerance=TOLERANCE, seed=g.seed)
        for g in TABLE2_GROUPS
    }


def test_table2_groups_are_the_paper_design():
    assert len(TABLE2_GROUPS) == 9
    targets = {g.targets for g in TABLE2_GROUPS}
    assert (0.6, 0.7, 0.002) in targets and (0.75, 0.5, 0.002) in targets
    assert (0.75, 0.7, 0.003) in targets
    assert sum(g.targets == (0.75, 0.7, 0.002) for g in TABLE2_GROUPS) == 3
    assert len({g.seed for g in TABLE2_GROUPS}) == 9


@pytest.mark.parametrize("name", [g.name for g in TABLE2_GROUPS])
def test_every_table2_particle_is_within_tolerance_after_a_round_trip(
    table2_libraries, name, tmp_path
):
    lib = table2_libraries[name]
    path = lib.save(tmp_path / "lib.npz")
    back = shapes.load_library(path)
    assert len(back) == 20
    for i in range(len(back)):
        m = shapes.measure(back.contours[i]).as_array()
        assert np.all(np.abs(m - back.targets) / m <= TOLERANCE), (name, i, m)
    np.testing.assert_array_equal(back.measured, lib.measured)
    assert np.all((back.acceptance_rate > 0) & (back.acceptance_rate <= 1))
    assert np.all((back.fractal_dimension > 1.6) & (back.fractal_dimension < 2.0))


def test_the_three_middle_groups_are_independent_samples(table2_libraries):
    middle = [table2_libraries[n] for n in ("EI=0.75", "Rd=0.7", "Rg=0.002")]
    for a, b in ((0, 1), (0, 2), (1, 2)):
        assert not np.array_equal(middle[a].phase_seeds, middle[b].phase_seeds)
        assert not np.allclose(middle[a].contours[0], middle[b].contours[0])


def test_round_trip_is_exact_and_particles_regenerate_from_their_seeds(
    table2_libraries, tmp_path
):
    lib = table2_libraries["Rd=0.5"]
    back = shapes.load_library(lib.save(tmp_path / "lib.npz"))
    for name in ("contours", "controls", "phase_seeds", "measured", "fractal_dimension",
                 "attempts", "targets"):
        a, b = getattr(lib, name), getattr(back, name)
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
    assert back.parameters == lib.parameters
    for i in (0, 7, 19):
        np.testing.assert_array_equal(back.regenerate(i), lib.contours[i])


def test_same_seed_is_bitwise_identical_and_other_seeds_differ():
    a = shapes.generate_library(0.75, 0.7, 0.002, 3, seed=5)
    b = shapes.generate_library(0.75, 0.7, 0.002, 3, seed=5)
    c = shapes.generate_library(0.75, 0.7, 0.002, 3, seed=6)
    for name in ("contours", "controls", "phase_seeds", "measured", "fractal_dimension",
                 "attempts"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.parameters == b.parameters
    assert not np.any([np.allclose(a.contours[i], c.contours[i]) for i in range(3)])


def test_controls_are_corrected_from_the_measurements():
    # the regressions alone miss EI = 0.6 on average (mean measured about 0.667), so the
    # accepted controls must move F_2 away from eq 22's value
    lib = shapes.generate_library(0.6, 0.7, 0.002, 10, seed=1)
    f2_regression = shapes.control_amplitudes(0.6, 0.7, 0.002)[0]
    assert np.mean(lib.controls[:, 0]) > f2_regression * 1.05


def test_exhausted_budget_reports_the_best_errors():
    with pytest.raises(ValueError, match="best relative errors reached: EI .*Rd .*Rg"):
        shapes.generate_library(0.75, 0.7, 0.002, 1, tolerance=1e-6, max_attempts=5)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(EI=0.1), "EI.*allowed"),
        (dict(Rd=1.3), "Rd.*allowed"),
        (dict(Rg=0.5), "Rg.*allowed"),
        (dict(Rg=0.0), "Rd and Rg targets must be > 0"),
        (dict(n=0), "n >= 1"),
        (dict(n=2.5), "n >= 1"),
        (dict(n_points=100), "n_points"),
        (dict(tolerance=0.0), "0 < tolerance < 1"),
        (dict(tolerance=-0.1), "0 < tolerance < 1"),
        (dict(seed=-1), "seed"),
        (dict(max_attempts=0), "max_attempts"),
    ],
)
def test_bad_library_arguments(kwargs, match):
    args = dict(EI=0.75, Rd=0.7, Rg=0.002, n=2) | kwargs
    with pytest.raises(ValueError, match=match):
        shapes.generate_library(**args)


@pytest.fixture(scope="module")
def small_library_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("lib") / "small.npz"
    return shapes.generate_library(0.75, 0.7, 0.002, 2, seed=0).save(path)


def test_truncated_file_is_rejected(small_library_file, tmp_path):
    data = small_library_file.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(shapes.DamagedFileError, match="cut.npz is truncated, corrupted or not "
                                                      "a particle library"):
        shapes.load_library(cut)


def _rewrite_metadata(src, dst, change):
    with np.load(src) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(arrays["metadata"].tobytes())
    change(meta)
    arrays["metadata"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(dst, **arrays)


def test_other_version_is_rejected(small_library_file, tmp_path):
    dst = tmp_path / "v99.npz"
    _rewrite_metadata(small_library_file, dst, lambda m: m.update(version=99))
    with pytest.raises(shapes.DamagedFileError,
                       match=f"version 99.*reads version {FORMAT_VERSION}.*newer version"):
        shapes.load_library(dst)


def test_foreign_npz_is_rejected(tmp_path):
    p = tmp_path / "other.npz"
    np.savez(p, x=np.arange(3))
    with pytest.raises(shapes.DamagedFileError, match="not a particle library file: it has no "
                                                      "metadata"):
        shapes.load_library(p)
    q = tmp_path / "text.npz"
    q.write_text("hello")
    with pytest.raises(shapes.DamagedFileError, match="text.npz is not a particle library "
                                                      "file: not a zip"):
        shapes.load_library(q)


def test_file_holds_no_pickle(small_library_file):
    with zipfile.ZipFile(small_library_file) as z:
        for name in z.namelist():
            header = z.read(name)[:128]
            assert b"'descr': '|O'" not in header and b"'descr': 'O'" not in header


def test_figure_labels_every_particle_with_its_indices(tmp_path):
    lib = shapes.generate_library(0.75, 0.7, 0.002, 3, seed=2)
    fig = shapes.plot_library(lib, ncols=2)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert len(titles) == 3
    assert f"EI {lib.measured[1, 0]:.3f}" in titles[1]
    fig.savefig(tmp_path / "lib.png")
    assert (tmp_path / "lib.png").stat().st_size > 1000


def test_the_table2_designs_differ_only_in_the_baseline():
    """Same names and seeds; the smooth design moves the Rg of the six groups that do not
    vary Rg to its baseline under each reading and leaves the Rg groups as they are."""
    assert shapes.table2_groups("middle") == TABLE2_GROUPS
    assert {g.design for g in TABLE2_GROUPS} == {"middle"}
    for reading in shapes.ROUGHNESS_READINGS:
        rg = shapes.DESIGNS["smooth"].baseline(reading)["Rg"]
        smooth = shapes.table2_groups("smooth", reading)
        for m, s in zip(TABLE2_GROUPS, smooth, strict=True):
            assert (m.name, m.seed, s.design) == (s.name, s.seed, "smooth")
            assert s.targets == (m.targets if m.name.startswith("Rg=") else (m.EI, m.Rd, rg))


@pytest.mark.parametrize("reading", sorted(shapes.ROUGHNESS_READINGS))
def test_every_group_that_does_not_vary_rg_reaches_the_smooth_baseline(reading):
    """A particle of each of the six groups (their own seeds) within tolerance 0.05 at
    the smooth design's Rg (the search behind it: ``python -m studies designs``)."""
    for g in shapes.table2_groups("smooth", reading):
        if not g.name.startswith("Rg="):
            lib = shapes.generate_library(*g.targets, 1, seed=g.seed, reading=reading)
            assert np.all(lib.relative_errors <= 0.05), g.name
