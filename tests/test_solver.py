"""The explicit solver on closed-form cases: wave speeds, energy balance, guards, files."""

import dataclasses
import math

import numpy as np
import pytest

import fdem

ROCK = fdem.SANDSTONE


def _disc(radius, n=400):
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


def _strip(width, height):
    return np.array([[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]])


def _arrival(time, force, level):
    """First time ``force`` reaches ``level``, linearly interpolated between samples."""
    i = int(np.argmax(force >= level))
    assert i > 0 and force[i] >= level
    fraction = (level - force[i - 1]) / (force[i] - force[i - 1])
    return time[i - 1] + fraction * (time[i] - time[i - 1])


@pytest.mark.parametrize("sides", ["rollers", "free"])
def test_wave_speed_in_a_strip(sides):
    """A velocity step at the top of an intact strip: the front reaches the fixed bottom
    platen after H / c, c the P-wave speed with rollers on the sides, the plane-strain bar
    speed with free sides; the impedance ``F = rho c v W`` of the front checks c again."""
    # thin and long: the front's dispersion delays its mid-level by under 1.5 % of H / c
    width, height, size = 1e-3, 100e-3, 0.5e-3
    speed = 0.1
    solid = ROCK.solid
    c = solid.p_wave_speed if sides == "rollers" else solid.bar_wave_speed
    transit = height / c
    scene = fdem.compression_scene(_strip(width, height), mesh_size=size, cohesive=False,
                                   stop=fdem.Stop(displacement=1.5 * transit * speed),
                                   loading=fdem.Loading(speed=speed, initial_velocity="rest"),
                                   damping=fdem.Damping(ratio=0.0),
                                   recording=fdem.Recording(history_points=3000))
    if sides == "rollers":
        x = scene.points[:, 0]
        fixed = np.zeros((scene.n_nodes, 2), dtype=bool)
        fixed[:, 0] = (np.abs(x) < 1e-9) | (np.abs(x - width) < 1e-9)
        scene = dataclasses.replace(scene, fixed=fixed)
    result = fdem.run(scene)
    h = result.history
    impedance = solid.density * c * speed * width
    # the top force reaches the impedance plateau; the bottom one doubles it on reflection
    t_top = _arrival(h["time"], h["force_top"], 0.5 * impedance)
    t_bottom = _arrival(h["time"], h["force_bottom"], impedance)
    measured = height / (t_bottom - t_top)
    assert measured == pytest.approx(c, rel=0.02)
    window = (h["time"] > t_top + 0.2 * transit) & (h["time"] < t_bottom - 0.2 * transit)
    plateau = np.median(h["force_top"][window])
    assert plateau / (solid.density * speed * width) == pytest.approx(c, rel=0.02)
    assert result.energy_balance_error < 0.01


@pytest.fixture(scope="module")
def small_disc():
    """A 2 mm disc meshed at 0.25 mm: small enough for every test to rerun it."""
    return fdem.mesh_contour(_disc(1e-3), 0.25e-3)


@pytest.mark.parametrize("start, damping", [("affine", 0.0), ("affine", 0.5), ("rest", 0.5)])
def test_elastic_disc_compression_conserves_energy(small_disc, start, damping):
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, cohesive=False,
                                   stop=fdem.Stop(strain=0.005),
                                   loading=fdem.Loading(speed=0.1, initial_velocity=start),
                                   damping=fdem.Damping(ratio=damping),
                                   recording=fdem.Recording(history_points=3000))
    result = fdem.run(scene)
    assert result.stop_reason == "displacement"
    assert result.energy_balance_error < 0.01
    h = result.history
    assert h["displacement"][-1] == pytest.approx(0.005 * scene.height, rel=0.01)
    # the work went into strain energy and the platen penalty springs, not into motion
    work = h["external_work"][-1]
    if damping == 0:
        assert h["strain"][-1] + h["contact"][-1] == pytest.approx(work, rel=1e-3)
    if start == "affine":
        assert abs(h["kinetic"][-1] - h["kinetic"][0]) < 1e-3 * work
        assert abs(h["damping"][-1]) < 1e-2 * work
    # intact, nothing softens the solid against the platen springs: their resolution
    # bound, not 0.8 x the limit, chooses the step (fdem.timestep)
    step = scene.time_step
    assert step.resolved and result.dt_limiting == "platen resolution"
    assert result.dt == step.resolution < 0.8 * result.dt_limit
    assert result.stiffness_ratio == 1.0


def test_energy_balance_up_to_the_first_failed_element(small_disc):
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3,
                                   stop=fdem.Stop(strain=0.05, first_failure=True),
                                   loading=fdem.Loading(speed=0.1), damping=fdem.Damping(ratio=0.1))
    result = fdem.run(scene)
    assert result.stop_reason == "first_failure"
    assert result.failed.sum() >= 1
    assert result.energy_balance_error < 0.02
    h = result.history
    assert h["fracture_I"][-1] + h["fracture_II"][-1] > 0
    assert h["damping"][-1] != 0.0  # accounted (signed: the affine field can feed energy)
    assert 0.0 < result.stiffness_ratio < 1.0


def test_platen_forces_are_interval_means_that_close_the_work(small_disc):
    """Each sample's platen force is the mean over the interval that ends there (impulse
    over time, the trapezoid of the work): at constant speed the top force times the
    speed and the interval is that interval's external work, through fracture."""
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=0.04),
                                   loading=fdem.Loading(speed=0.1))
    result = fdem.run(scene)
    h = result.history
    assert result.failed.sum() > 0
    work = np.diff(h["external_work"])
    mean = h["force_top"][1:] * h["platen_speed"][1:] * np.diff(h["time"])
    assert np.allclose(mean, work, rtol=1e-9, atol=1e-12 * h["external_work"][-1])
    assert h["force_top"][0] == 0.0 and h["force_bottom"][0] == 0.0
    # quasi-statically both platens carry the load: their means agree before the peak
    rising = slice(len(h["time"]) // 10, result.peak.index)
    top, bottom = h["force_top"][rising], h["force_bottom"][rising]
    assert np.all(np.abs(top - bottom) < 0.05 * (top + bottom))


def test_friction_work_is_accounted(small_disc):
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=0.01),
                                   platens=fdem.Platens(friction=0.5),
                                   loading=fdem.Loading(speed=0.1), damping=fdem.Damping(ratio=0.1))
    result = fdem.run(scene)
    assert result.energy_balance_error < 0.01
    assert result.history["friction"][-1] >= 0.0


def test_the_tangential_factor_reaches_the_kernel_the_step_the_sweep_and_the_file(
        small_disc, tmp_path):
    """``Platens.tangential_factor`` (an option added to its item alone): the kernel's
    stick spring is ``factor kp``, the stable step's x rows carry it, the energy balance
    closes with it, and a sweep file and a result file carry it through."""
    from fdem.kernels.columns import KP, KT
    from fdem.solver import State
    from studies import sweep

    soft = fdem.Platens(friction=0.5, tangential_factor=0.25)
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=0.01),
                                   platens=soft, loading=fdem.Loading(speed=0.1))
    platen = State(scene).platen
    assert platen[KT] == 0.25 * platen[KP] == 0.25 * scene.platens.stiffness
    rows = fdem.timestep.platen_rows(scene, scene.contact_nodes, scene.contact_weights)
    nodes = scene.contact_nodes
    np.testing.assert_allclose(rows[nodes, 0], 0.25 * rows[nodes, 1], rtol=1e-15)
    result = fdem.run(scene)
    assert result.energy_balance_error < 0.01 and result.history["friction"][-1] >= 0.0
    assert fdem.load_result(result.save(tmp_path / "soft.npz")).scene.platens == scene.platens
    toml = tmp_path / "soft.toml"
    toml.write_text('n = 1\ngroups = ["Rd=0.9"]\n[platens]\ntangential_factor = [0.25, 1.0]\n')
    options = [case.options for case in sweep.load_sweep(toml).cases()]
    assert [o["platens"].tangential_factor for o in options] == [0.25, 1.0]
    assert "platens.tangential_factor" in sweep.table_columns()
    with pytest.raises(fdem.InvalidInputError, match="Platens.tangential_factor must be a "
                                                     "positive"):
        fdem.Platens(tangential_factor=0.0)


def test_max_steps_stop_and_no_platen_force_at_the_start(small_disc):
    """The platens touch the particle without force at t = 0; max_steps ends a run."""
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, cohesive=False,
                                   stop=fdem.Stop(max_steps=50), loading=fdem.Loading(speed=1e-3))
    result = fdem.run(scene)
    assert result.stop_reason == "max_steps"
    assert result.history["force_bottom"][0] == 0.0


def test_result_round_trip(tmp_path, small_disc):
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=0.004),
                                   loading=fdem.Loading(speed=0.1), damping=fdem.Damping(ratio=0.1),
                                   recording=fdem.Recording(outputs=("final_state",)))
    result = fdem.run(scene)
    path = result.save(tmp_path / "run")
    assert path.suffix == ".npz"
    loaded = fdem.load_result(path)
    for name, values in result.history.items():
        np.testing.assert_array_equal(loaded.history[name], values)
    np.testing.assert_array_equal(loaded.damage, result.damage)
    np.testing.assert_array_equal(loaded.failed, result.failed)
    np.testing.assert_array_equal(loaded.state["positions"], result.state["positions"])
    # "final_state" adds to the final positions, which the broken outline needs
    np.testing.assert_array_equal(loaded.state["final_positions"], result.state["positions"])
    assert math.isfinite(loaded.fractal_dimension_broken)
    for name in ("dt", "dt_limit", "dt_limiting", "steps", "energy_balance_error",
                 "stop_reason", "stiffness_ratio"):
        assert getattr(loaded, name) == getattr(result, name)
    np.testing.assert_array_equal(loaded.scene.points, scene.points)
    assert loaded.scene.describe() == scene.describe()
    # the loaded scene runs again to the same history, bitwise
    again = fdem.run(loaded.scene)
    np.testing.assert_array_equal(again.history["force_top"], result.history["force_top"])


def test_malformed_result_files_are_refused(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(fdem.DamagedFileError, match="bad.npz is not a result file: not a zip"):
        fdem.load_result(bad)
    other = tmp_path / "other.npz"
    np.savez(other, metadata=np.frombuffer(b'{"format": "x", "version": 1}', dtype=np.uint8))
    with pytest.raises(fdem.DamagedFileError, match="format 'x'"):
        fdem.load_result(other)


def test_user_time_step_above_the_limit_is_refused(small_disc):
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, loading=fdem.Loading(speed=0.1))
    limit = scene.time_step.limit
    too_large = fdem.compression_scene(small_disc, mesh_size=0.25e-3,
                                       loading=fdem.Loading(speed=0.1),
                                       numerics=fdem.Numerics(dt=1.01 * limit))
    with pytest.raises(fdem.UnstableTimeStepError, match="above the stable limit"):
        _ = too_large.time_step
    forced = fdem.compression_scene(small_disc, mesh_size=0.25e-3, loading=fdem.Loading(speed=0.1),
                                    numerics=fdem.Numerics(dt=1.01 * limit, force_dt=True))
    assert forced.time_step.dt == pytest.approx(1.01 * limit)
    ok = fdem.compression_scene(small_disc, mesh_size=0.25e-3, loading=fdem.Loading(speed=0.1),
                                numerics=fdem.Numerics(dt=0.5 * limit))
    assert ok.time_step.dt == 0.5 * limit


def test_time_step_reports_its_terms(small_disc):
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, loading=fdem.Loading(speed=0.1))
    step = scene.time_step
    assert step.limit <= min(step.solid, step.cohesive, step.contact)
    stiff_rock = ROCK.with_cohesive(ROCK.cohesive.with_penalty(100 * ROCK.cohesive.kn))
    stiff = fdem.compression_scene(small_disc, mesh_size=0.25e-3, material=stiff_rock,
                                   loading=fdem.Loading(speed=0.1))
    # the cohesive term goes as kn^-1/2; the fragment contact's k_t = f kn hbar / 2 too,
    # and at the default factors (2, corner term 2) its rows are the larger
    assert stiff.time_step.cohesive == pytest.approx(0.1 * step.cohesive, rel=1e-9)
    assert stiff.time_step.fragment == pytest.approx(0.1 * step.fragment, rel=1e-9)
    assert stiff.time_step.limiting == "fragment"
    assert stiff.time_step.limit < 0.5 * step.limit
    face_only = fdem.compression_scene(small_disc, mesh_size=0.25e-3, material=stiff_rock,
                                       loading=fdem.Loading(speed=0.1),
                                       contact=fdem.FragmentContact(face_factor=1.0,
                                                                    corner_factor=0.0))
    assert face_only.time_step.limiting == "cohesive"
    damped = fdem.compression_scene(small_disc, mesh_size=0.25e-3, loading=fdem.Loading(speed=0.1),
                                    damping=fdem.Damping(ratio=0.5))
    assert damped.time_step.limit < step.limit


def test_stiffness_loss_of_table1_penalty_is_reported():
    """The soft Table 1 penalty leaves a disc a fraction of its stiffness that falls as the
    mesh is refined (REFERENCE.md: 1D estimate 1 / (1 + E / (kn h))); the mesh-objective
    penalty keeps most of it."""
    disc = _disc(5e-3, 800)
    ratios = []
    for size in (2e-3, 1e-3, 0.5e-3):
        scene = fdem.compression_scene(disc, mesh_size=size, loading=fdem.Loading(speed=0.1))
        ratios.append(scene.stiffness_ratio)
    assert ratios[0] > ratios[1] > ratios[2]
    one_d = [1.0 / (1.0 + ROCK.solid.E / (ROCK.cohesive.kn * h)) for h in (2e-3, 1e-3, 0.5e-3)]
    for ratio, estimate in zip(ratios, one_d, strict=True):
        assert 0.3 * estimate < ratio < estimate
    objective = fdem.compression_scene(disc, mesh_size=1e-3, cohesive_factor=50.0,
                                       loading=fdem.Loading(speed=0.1))
    assert objective.stiffness_ratio > 0.9
    assert objective.time_step.limit < fdem.compression_scene(disc, mesh_size=1e-3,
                                                              loading=fdem.Loading(speed=0.1)).time_step.limit


@pytest.mark.parametrize("options, message", [
    (lambda: {"loading": fdem.Loading(speed=0.0)}, "Loading.speed must be a positive"),
    (lambda: {"damping": fdem.Damping(ratio=-1.0)}, "Damping.ratio must be a non-negative"),
    (lambda: {"platens": fdem.Platens(friction=float("nan"))},
     "Platens.friction must be a non-negative"),
    (lambda: {"numerics": fdem.Numerics(safety=1.5)}, "Numerics.safety must lie in"),
    (lambda: {"recording": fdem.Recording(outputs=("movie",))}, "unknown outputs"),
    (lambda: {"numerics": fdem.Numerics(energy_tolerance=0.0)},
     "Numerics.energy_tolerance must be a positive"),
    (lambda: {"contact": fdem.FragmentContact(friction=-0.1)},
     "FragmentContact.friction must be a non-negative"),
    (lambda: {"elastic_zone": -1e-3}, "elastic_zone must be a non-negative"),
    (lambda: {"elastic_zone": 1e-3, "loading": fdem.Loading(adaptive=fdem.AdaptiveLoading())},
     "use elastic_zone=0"),
    (lambda: {"damping": 0.1}, r"damping must be an fdem.Damping, got 0.1 \(fdem.Damping\("),
])
def test_bad_scene_options_are_refused(small_disc, options, message):
    with pytest.raises(fdem.InvalidInputError, match=message):
        fdem.compression_scene(small_disc, mesh_size=0.25e-3, **options())


def test_bad_stops_and_materials_are_refused(small_disc):
    with pytest.raises(fdem.InvalidInputError, match="always ends"):
        fdem.Stop()
    with pytest.raises(fdem.InvalidInputError, match="below 1"):
        fdem.Stop(strain=1.5)
    with pytest.raises(fdem.InvalidInputError, match="nu must lie"):
        fdem.Elastic(E=1e9, nu=0.5, density=1000.0)
    with pytest.raises(fdem.InvalidInputError, match="unknown option 'speed'"):
        fdem.crush(small_disc, mesh_size=0.25e-3, speed=1.0, loading=fdem.Loading(speed=0.1))


def test_instability_error_says_what_to_change(small_disc):
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=0.002),
                                   loading=fdem.Loading(speed=0.1))
    limit = scene.time_step.limit
    forced = fdem.compression_scene(small_disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=0.002),
                                    loading=fdem.Loading(speed=0.1),
                                    numerics=fdem.Numerics(dt=3.0 * limit, force_dt=True))
    with pytest.raises(fdem.InstabilityError) as info:
        fdem.run(forced)
    error = info.value
    assert error.dt == pytest.approx(3.0 * limit)
    # the limit of the state it failed in: the scene's, or below it once failures have
    # freed faces whose nodes may touch a platen
    assert 0.85 * limit < error.dt_limit <= limit
    assert error.step > 0
    assert "lower the time step" in str(error)


def test_runs_are_reproducible(small_disc):
    scene = fdem.compression_scene(small_disc, mesh_size=0.25e-3, stop=fdem.Stop(strain=0.004),
                                   loading=fdem.Loading(speed=0.1), damping=fdem.Damping(ratio=0.1))
    first, second = fdem.run(scene), fdem.run(scene)
    np.testing.assert_array_equal(first.history["force_top"], second.history["force_top"])
    assert math.isfinite(first.wall_time)


def test_elastic_zone_keeps_its_elements_undamaged(small_disc):
    """The cohesive elements within the elastic zone of the contact points never damage,
    while the disc around them cracks; they still carry the law's elastic springs (the
    force up to the first damage equals that of the plain run)."""
    options = dict(mesh_size=0.25e-3, loading=fdem.Loading(speed=0.5),
                   stop=fdem.Stop(strain=0.02))
    plain = fdem.crush(small_disc, **options)
    zoned = fdem.crush(small_disc, elastic_zone=0.3e-3, **options)
    locked = zoned.scene.unbreakable
    mesh = zoned.scene.mesh
    middle = mesh.cohesive_midpoints
    lowest, highest = np.argmin(mesh.points[:, 1]), np.argmax(mesh.points[:, 1])
    near = np.minimum(np.hypot(*(middle - mesh.points[lowest]).T),
                      np.hypot(*(middle - mesh.points[highest]).T))
    assert np.array_equal(locked, near <= 0.3e-3) and locked.any()
    assert not zoned.damage[locked].any() and not zoned.failed[locked].any()
    assert zoned.failed.any() and plain.damage[locked].max() > 0
    before = plain.history["max_damage"] == 0
    n = min(before.sum(), len(zoned.history["force_top"]))
    np.testing.assert_allclose(zoned.history["force_top"][:n], plain.history["force_top"][:n],
                               rtol=1e-12, atol=1e-9 * plain.history["force_top"].max())
    assert zoned.energy_balance_error < 0.02
