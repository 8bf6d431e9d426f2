"""Adaptive platen speed: the speed change's kick, its energy account, and the controller."""

import numpy as np
import pytest

import fdem
from fdem import solver
from fdem.kernels.cohesive import onset_measure
from fdem.kernels.columns import CLOCK_COLUMNS, PLATEN_COLUMNS

ROCK = fdem.SANDSTONE


def _disc(radius, n=400):
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


@pytest.fixture(scope="module")
def disc_mesh():
    """A 10 mm disc on a 1 mm mesh, with cohesive elements."""
    return fdem.insert_cohesive(fdem.mesh_contour(_disc(5e-3), 1e-3))


def _leapfrog_kinetic(state, scene):
    terms = state.energies(scene)
    return terms["kinetic"] + terms["kinetic_shadow"]


@pytest.mark.parametrize("new_speed", [0.01, 3.0])
def test_speed_change_is_an_affine_kick_whose_work_is_the_kinetic_change(disc_mesh,
                                                                           new_speed):
    """set_speed adds ``-(s' - s) (y - y_b) / H`` to every free node's vertical velocity,
    leaves the platen where it is, and adds exactly the change of the leapfrog kinetic
    energy to the external work, so the balance error does not move."""
    scene = fdem.compression_scene(disc_mesh, mesh_size=1e-3, stop=fdem.Stop(strain=1e-3),
                                   loading=fdem.Loading(speed=0.3))
    state = solver.State(scene)
    dt = scene.time_step.dt
    state.dt = dt
    state.advance(scene, 200, dt, False)
    y_top = state.clock[CLOCK_COLUMNS.index("y_top")]
    work = state.clock[CLOCK_COLUMNS.index("external_work")]
    kinetic = _leapfrog_kinetic(state, scene)
    v = state.v.copy()
    state.set_speed(scene, new_speed)
    y_bottom = state.platen[PLATEN_COLUMNS.index("y_bottom")]
    expected = v[:, 1] - (new_speed - 0.3) * (state.x[:, 1] - y_bottom) / (y_top - y_bottom)
    np.testing.assert_allclose(state.v[:, 1], expected * scene.free[:, 1]
                               + v[:, 1] * (1 - scene.free[:, 1]), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(state.v[:, 0], v[:, 0])
    added = state.clock[CLOCK_COLUMNS.index("external_work")] - work
    assert added == pytest.approx(_leapfrog_kinetic(state, scene) - kinetic, rel=1e-12)
    assert state.speed_change_work == pytest.approx(added, rel=1e-12)
    # the kernel places the platen at y_top0 - speed t: one step on, it has moved s' dt
    state.advance(scene, 1, dt, False)
    moved = y_top - state.clock[CLOCK_COLUMNS.index("y_top")]
    assert moved == pytest.approx(new_speed * dt, rel=1e-9)


def test_onset_measure_is_the_quads_measure_of_the_most_loaded_element():
    """Two triangles joined by one element: opening it by ``dn`` and sliding it by ``ds``
    gives ``(kn dn / tn0)^2 + (ks ds / ts0)^2``; after onset the measure is 1."""
    from fdem.kernels.law import law_array

    law = ROCK.cohesive
    side_a = np.array([[0, 1]])
    side_b = np.array([[2, 3]])
    dn = 0.3 * law.tn0 / law.kn
    ds = 0.5 * law.ts0 / law.ks
    # side A along x at y = 0, side B shifted by (ds, -dn): n = (t_y, -t_x) = (0, -1)
    x = np.array([[0.0, 0.0], [1e-3, 0.0], [ds, -dn], [1e-3 + ds, -dn]])
    state = np.zeros((1, 11))
    measure = onset_measure(x, side_a, side_b, law_array(law), state)
    assert measure == pytest.approx(0.3**2 + 0.5**2, rel=1e-9)
    state[0, 0] = 1.0
    assert onset_measure(x, side_a, side_b, law_array(law), state) == 1.0


def test_adaptive_run_matches_the_slow_constant_speed_in_fewer_steps(disc_mesh):
    """Fast (1 m/s) to the first onset, 0.03 m/s through the peak, fast after: the peak
    and its displacement equal those of a constant 0.03 m/s run within 1 %, in under a
    third of the steps, with the energy balance closed; the speeds follow the phases."""
    options = dict(mesh_size=1e-3, platens=fdem.Platens(friction=0.5))
    constant = fdem.crush(disc_mesh, loading=fdem.Loading(speed=0.03), **options)
    adaptive = fdem.crush(disc_mesh, loading=fdem.Loading(
        speed=0.03, adaptive=fdem.AdaptiveLoading(fast=1.0, onset=1.0)), **options)
    assert adaptive.peak_is_fracture and constant.peak_is_fracture
    assert adaptive.peak_force == pytest.approx(constant.peak_force, rel=0.01)
    assert adaptive.displacement_at_peak == pytest.approx(constant.displacement_at_peak,
                                                          rel=0.01)
    assert adaptive.steps < constant.steps / 3
    assert adaptive.energy_balance_error < 0.005
    h = adaptive.history
    speeds = h["platen_speed"]
    changes = np.flatnonzero(np.diff(speeds)) + 1
    assert list(speeds[[0, *changes]]) == [1.0, 0.03, 1.0]
    # slow from the sample at which the first element reached onset (a sample records
    # the speed of the chunk that ended at it), fast again only after the peak
    first_damage = np.argmax(h["max_damage"] > 0)
    assert changes[0] <= first_damage + 1
    assert changes[1] > adaptive.peak.index
    # the displacement is the platen's, continuous across the changes
    assert np.all(np.diff(h["displacement"]) > 0)
    np.testing.assert_allclose(np.diff(h["displacement"]), speeds[1:] * np.diff(h["time"]),
                               rtol=1e-9)
    assert h["speed_change_work"][-1] == pytest.approx(
        np.sum(np.diff(h["speed_change_work"])))


def test_adaptive_loading_survives_the_result_file(tmp_path, disc_mesh):
    loading = fdem.AdaptiveLoading(fast=2.0, onset=0.5, post_peak=0.5)
    result = fdem.crush(disc_mesh, mesh_size=1e-3, stop=fdem.Stop(strain=2e-3),
                        loading=fdem.Loading(speed=0.1, adaptive=loading))
    back = fdem.load_result(result.save(tmp_path / "r.npz"))
    assert back.scene.loading.adaptive == loading
    np.testing.assert_array_equal(back.history["platen_speed"],
                                  result.history["platen_speed"])


@pytest.mark.parametrize("options, message", [
    ({"fast": 0.0}, "positive speed"),
    ({"fast": float("nan")}, "positive speed"),
    ({"post_peak": -1.0}, "positive speed"),
    ({"onset": 0.0}, "QUADS measure in (0, 1]"),
    ({"onset": 1.5}, "QUADS measure in (0, 1]"),
    ({"settle": -1.0}, "periods >= 0"),
])
def test_bad_adaptive_loading_is_refused(options, message):
    with pytest.raises(fdem.errors.InvalidInputError, match=message.replace("(", r"\(")
                       .replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")):
        fdem.AdaptiveLoading(**options)


def test_adaptive_loading_needs_the_affine_start(disc_mesh):
    with pytest.raises(fdem.errors.InvalidInputError, match="affine"):
        fdem.compression_scene(disc_mesh, mesh_size=1e-3,
                               loading=fdem.Loading(speed=0.1, adaptive=fdem.AdaptiveLoading(),
                                                    initial_velocity="rest"))


def test_peak_search_skips_the_approach_and_the_settling(disc_mesh):
    """An adaptive run's peak is searched from ``settle`` periods ``2 H / c_p`` after the
    switch to the slow speed: a drop in the approach (here a synthetic one) is not a
    peak; at constant speed the search starts at 0."""
    from fdem.loading import peak_search_start

    loading = fdem.AdaptiveLoading(fast=1.0, onset=0.5, settle=2.0)
    scene = fdem.compression_scene(disc_mesh, mesh_size=1e-3,
                                   loading=fdem.Loading(speed=0.1, adaptive=loading))
    period = 2.0 * scene.height / scene.solid.p_wave_speed
    time = np.arange(40) * 0.5 * period
    speeds = np.where(np.arange(40) < 10, 1.0, 0.1)
    # the switch is at sample 9 (the chunk ending at 10 ran slow): settled 4 samples on
    assert peak_search_start(time, speeds, scene) == 13
    assert peak_search_start(time[:12], speeds[:12], scene) is None
    assert peak_search_start(time[:9], speeds[:9], scene) is None
    constant = fdem.compression_scene(disc_mesh, mesh_size=1e-3, loading=fdem.Loading(speed=0.1))
    assert peak_search_start(time, speeds, constant) == 0
    force = np.concatenate([np.linspace(0, 10, 8), np.ones(6), np.linspace(1, 20, 12),
                            np.linspace(20, 2, 14)])
    assert fdem.first_major_peak(force).index == 7  # the drop after 10 is a peak from 0
    later = fdem.first_major_peak(force, start=13)
    assert later.found and later.index == 25 and later.force == 20.0


def test_peak_imbalance_flags_a_dynamic_peak(disc_mesh, caplog):
    """Both platens carry a quasi-static peak (imbalance under 2 % at 0.1 m/s); at
    30 m/s the top platen carries more and the run warns that the peak is dynamic."""
    import logging

    slow = fdem.crush(disc_mesh, mesh_size=1e-3, platens=fdem.Platens(friction=0.5),
                      loading=fdem.Loading(speed=0.1))
    i = slow.peak.index
    top, bottom = slow.history["force_top"][i], slow.history["force_bottom"][i]
    assert slow.peak_imbalance == pytest.approx(abs(top - bottom) / (top + bottom))
    assert slow.peak_imbalance < 0.02
    with caplog.at_level(logging.WARNING, logger="fdem.solver"):
        fast = fdem.crush(disc_mesh, mesh_size=1e-3, platens=fdem.Platens(friction=0.5),
                          loading=fdem.Loading(speed=30.0))
    assert fast.peak_imbalance > 0.05
    assert "the peak is dynamic or a contact spike" in caplog.text
