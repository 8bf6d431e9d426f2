"""Stable time step: the Gershgorin estimate against the exact limit of an independent system.

The exact central-difference limit of the undamped linear system is ``2 / omega_max`` with
``omega_max^2`` the largest eigenvalue of ``M^-1 K``, here of ``M^-1/2 K M^-1/2`` for the
scikit-fem stiffness and lumped mass on the scene's own nodes (``skfem_system`` in
conftest.py), the cohesive penalty springs included and the platen contact left out.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import fdem
from fdem.timestep import stable_time_step

SMALL = (1e-3, 5e-4)  # radius, mesh size: a 2 mm disc, ~40 triangles
LARGE = (0.025, 2e-3)  # the 50 mm disc


def disc(radius: float, n: int = 4000) -> np.ndarray:
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


def scene_of(size, **options) -> fdem.Scene:
    radius, h = size
    # the undamped limit is the one compared
    options.setdefault("damping", fdem.Damping(ratio=0.0))
    return fdem.compression_scene(disc(radius), mesh_size=h, **options)


def exact_limit(scene, skfem_system) -> float:
    """``2 / omega_max`` of the undamped system without contact."""
    stiffness, masses = skfem_system(scene)
    scale = sp.diags(1.0 / np.sqrt(masses))
    top = spla.eigsh(scale @ stiffness @ scale, k=1, which="LA", return_eigenvectors=False)
    return 2.0 / math.sqrt(float(top[0]))


@pytest.fixture(scope="module")
def small_limit(skfem_system) -> float:
    return exact_limit(scene_of(SMALL), skfem_system)


@pytest.mark.parametrize("size", [SMALL, LARGE], ids=["2mm-disc-h0.5mm", "50mm-disc-h2mm"])
@pytest.mark.parametrize("cohesive", [True, False], ids=["cohesive", "intact"])
def test_estimate_is_a_safe_fraction_of_the_exact_limit(size, cohesive, skfem_system):
    scene = scene_of(size, cohesive=cohesive)
    assert scene.damping_coefficient == 0.0
    estimate = stable_time_step(scene, contact=False)
    exact = exact_limit(scene, skfem_system)
    ratio = estimate.limit / exact
    print(f"\n{size} cohesive={cohesive}: estimate {estimate.limit:.4g} s, exact "
          f"{exact:.4g} s, ratio {ratio:.3f} (limited by {estimate.limiting})")
    assert 0.5 <= ratio <= 1.0


def test_step_above_the_limit_is_refused_unless_forced():
    limit = scene_of(SMALL).time_step.limit
    refused = scene_of(SMALL, numerics=fdem.Numerics(dt=1.5 * limit), stop=fdem.Stop(strain=1e-3))
    with pytest.raises(fdem.UnstableTimeStepError, match="above the stable limit"):
        refused.time_step  # noqa: B018
    with pytest.raises(fdem.UnstableTimeStepError):
        fdem.run(refused)
    forced = scene_of(SMALL, numerics=fdem.Numerics(dt=1.5 * limit, force_dt=True))
    assert forced.time_step.dt == 1.5 * limit
    assert forced.time_step.forced and forced.time_step.limit == limit
    at_limit = scene_of(SMALL, numerics=fdem.Numerics(dt=limit))
    assert at_limit.time_step.dt == limit


@pytest.mark.parametrize("factor", [1.5, 1.15])
def test_forced_step_above_the_exact_limit_is_stopped(factor, small_limit):
    scene = scene_of(SMALL, numerics=fdem.Numerics(dt=factor * small_limit, force_dt=True),
                     stop=fdem.Stop(strain=1e-3))
    assert scene.numerics.energy_tolerance == 0.05
    with pytest.raises(fdem.InstabilityError) as caught:
        fdem.run(scene)
    print(f"\nforced dt = {factor} x exact limit: {caught.value.reason} at step "
          f"{caught.value.step}, energy error {caught.value.energy_balance_error:.3g}")


@pytest.mark.parametrize("factor", [1.5, 1.15])
def test_forced_step_above_the_exact_limit_is_really_unstable(factor, small_limit):
    """Control: with the energy guard out of the way the run still breaks down."""
    scene = scene_of(SMALL, numerics=fdem.Numerics(dt=factor * small_limit, force_dt=True,
                                                   energy_tolerance=1e9),
                     stop=fdem.Stop(strain=1e-3))
    with pytest.raises(fdem.InstabilityError, match="non-finite|inverted") as caught:
        fdem.run(scene)
    print(f"\nforced dt = {factor} x exact limit, no energy guard: {caught.value.reason} "
          f"at step {caught.value.step}")


def test_forced_step_just_below_the_exact_limit_runs(small_limit):
    """Control: the guard does not stop a stable run whose step the estimate refuses."""
    scene = scene_of(SMALL, numerics=fdem.Numerics(dt=0.95 * small_limit, force_dt=True),
                     stop=fdem.Stop(strain=1e-3))
    assert scene.time_step.dt > scene.time_step.limit
    result = fdem.run(scene)
    print(f"\nforced dt = 0.95 x exact limit ({scene.time_step.dt / scene.time_step.limit:.3f} x "
          f"estimate): {result.steps} steps, energy error {result.energy_balance_error:.2e}")
    assert result.stop_reason == "displacement"
    assert result.energy_balance_error < 1e-3


def bounce_energy_ratio(omega_dt: float, entry: float) -> float:
    """Kinetic energy out over in of a unit mass that hits a one-sided spring of
    ``omega = 1`` at speed 1, integrated by the central difference the solver uses, with
    the wall crossed at the fraction ``entry`` of a step."""
    dt = omega_dt
    x = entry * dt
    v = -1.0
    while True:
        v -= (x if x < 0.0 else 0.0) * dt
        x += v * dt
        if x > 0.0 and v > 0.0:
            return v * v


def test_a_resolved_platen_spring_returns_the_bounce_energy():
    """Averaged over the entry phase, a bounce at any ``omega_c dt <= CONTACT_OMEGA_DT``
    returns the energy it brought to 0.25 %."""
    entries = np.linspace(0.0, 1.0, 1001)[:-1]
    for omega_dt in np.linspace(0.05, fdem.timestep.CONTACT_OMEGA_DT, 23):
        ratios = [bounce_energy_ratio(omega_dt, e) for e in entries]
        print(f"omega dt {omega_dt:.3f}: energy out / in mean {np.mean(ratios):.5f}, "
              f"range {min(ratios):.3f}-{max(ratios):.3f}")
        assert abs(np.mean(ratios) - 1.0) < 2.5e-3


@pytest.mark.parametrize("omega_dt", [1.25, 1.6])
def test_an_underresolved_platen_spring_gains_energy_at_every_bounce(omega_dt):
    """Control: at 0.8 of the spring's own limit (1.6) a bounce gains 28 % on average."""
    assert omega_dt > fdem.timestep.CONTACT_OMEGA_DT
    ratios = [bounce_energy_ratio(omega_dt, e) for e in np.linspace(0.0, 1.0, 1001)[:-1]]
    print(f"\nomega dt {omega_dt}: energy out / in mean {np.mean(ratios):.4f}")
    assert np.mean(ratios) > 1.05


def platen_omega_dt(scene) -> float:
    """Largest ``omega_c dt`` of a node's platen spring, ``sqrt(kp w / m) dt``."""
    step = scene.time_step
    nodes = scene.contact_nodes
    omega = np.sqrt(scene.platens.stiffness * scene.contact_weights / scene.masses[nodes])
    return float(omega.max() * step.dt)


def test_a_stiff_platen_gets_a_step_that_resolves_its_springs():
    kp = 1000.0 * fdem.SANDSTONE.solid.plane_strain_modulus / SMALL[1]
    stiff = scene_of(SMALL, platens=fdem.Platens(stiffness=kp))
    step = stiff.time_step
    print(f"\nkp x 1000: limit {step.limit:.4g} s, resolution {step.resolution:.4g} s, "
          f"dt {step.dt:.4g} s, omega_c dt {platen_omega_dt(stiff):.4f}")
    assert step.resolved and step.dt == step.resolution < step.safety * step.limit
    assert platen_omega_dt(stiff) == pytest.approx(fdem.timestep.CONTACT_OMEGA_DT, rel=1e-12)
    default = scene_of(SMALL)
    assert not default.time_step.resolved
    assert default.time_step.dt == default.time_step.safety * default.time_step.limit
    assert platen_omega_dt(default) < fdem.timestep.CONTACT_OMEGA_DT


def test_a_stiff_platen_run_keeps_its_energy_balance(monkeypatch):
    """1000 x the default platen penalty on a 4 mm disc (h = 0.25 mm, 0.3 m/s), to a
    platen strain of 1.56 %, before any element fails. With the resolved step the
    balance closes to 3e-5; control: at 0.8 of the stability limit alone (the step
    before the resolution bound, omega_c dt = 1.6) the chattering contact nodes have
    made a balance error of 12 % by then."""
    h = 2.5e-4
    mesh = fdem.mesh_contour(disc(2e-3), h)
    options = dict(mesh_size=h, loading=fdem.Loading(speed=0.3), stop=fdem.Stop(strain=0.0156),
                   platens=fdem.Platens(
                       stiffness=1000.0 * fdem.SANDSTONE.solid.plane_strain_modulus / h),
                   numerics=fdem.Numerics(energy_tolerance=1.0))
    resolved = fdem.crush(mesh, **options)
    monkeypatch.setattr(fdem.timestep, "CONTACT_OMEGA_DT", 100.0)
    unresolved = fdem.crush(mesh, **options)
    for name, result in (("resolved", resolved), ("unresolved", unresolved)):
        print(f"\n{name}: dt {result.dt:.3g} s ({result.dt_limiting}), {result.steps} steps, "
              f"energy error {result.energy_balance_error:.2e}, failed faces "
              f"{int(result.failed.sum())}")
    assert resolved.dt_limiting == "platen resolution"
    assert unresolved.dt == pytest.approx(0.8 * unresolved.dt_limit)
    assert not resolved.failed.any() and not unresolved.failed.any()
    assert resolved.energy_balance_error < 1e-3
    assert unresolved.energy_balance_error > 1e-2
