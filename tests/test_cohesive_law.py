"""One cohesive element between two triangles, driven along prescribed separation paths.

Closed forms: pure-mode onset at tn0 / ts0, final separation 2 G / t0, dissipation G;
mixed-mode onset on the QUADS ellipse and the dissipation of the law as implemented
(eqs 4-6 with path onset components), integrated independently here.
"""

import dataclasses
import math

import numpy as np
import pytest

import fdem
from fdem.kernels.cohesive import cohesive_element, cohesive_energy
from fdem.kernels.columns import DAMAGE, DN0, DS0, FAILED, G_I, G_II, ONSET
from fdem.kernels.law import initial_state
from fdem.kernels.law import law_array as make_law_array

LAW = fdem.SANDSTONE.cohesive
LENGTH = 1e-3


def _element():
    """Two triangles sharing the edge (0, 0)-(L, 0); their cohesive element."""
    tri = fdem.TriMesh(np.array([[0.0, 0.0], [LENGTH, 0.0], [0.5 * LENGTH, LENGTH],
                                 [0.5 * LENGTH, -LENGTH]]),
                       np.array([[0, 1, 2], [1, 0, 3]]))
    return fdem.insert_cohesive(tri)


def drive(path, law=LAW, angle=0.0):
    """Impose separations ``path`` (n, 2) = (normal, shear) on the element, in a frame
    rotated by ``angle``; return tractions (n, 2), the state after each step, failure step."""
    mesh = _element()
    assert mesh.n_cohesive == 1
    side_a, side_b = mesh.cohesive_side_a, mesh.cohesive_side_b
    normal, tangent = mesh.cohesive_normals[0], mesh.cohesive_tangents[0]
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    base = mesh.points @ rotation.T
    n_rot, t_rot = rotation @ normal, rotation @ tangent
    weights = 0.5 * mesh.cohesive_lengths
    law_values = make_law_array(law)
    state = initial_state(1)
    out = np.zeros((4, 2))
    tractions = np.zeros((len(path), 2))
    states = np.zeros((len(path), state.shape[1]))
    failed_at = None
    for i, (dn, ds) in enumerate(path):
        x = base.copy()
        x[side_b[0]] += dn * n_rot + ds * t_rot
        if cohesive_element(0, x, side_a, side_b, weights, law_values, state, out, 0) and (
                failed_at is None):
            failed_at = i
        # side B moves as a whole: the traction is minus the mean force on its two nodes
        # (each also carries the turning frame's share, which cancels in the sum)
        held = -0.5 * (out[2] + out[3])
        tractions[i] = [held @ n_rot / weights[0], held @ t_rot / weights[0]]
        states[i] = state[0]
    return tractions, states, failed_at


def _work(path, tractions):
    """Work of the tractions along the path, trapezoidal, per unit area."""
    increments = np.diff(path, axis=0)
    mean = 0.5 * (tractions[1:] + tractions[:-1])
    return float(np.sum(mean * increments))


@pytest.mark.parametrize("mode", ["I", "II"])
@pytest.mark.parametrize("angle", [0.0, 1.1])
@pytest.mark.parametrize("mixed_mode", ["seed003", "effective"])
def test_pure_mode(mode, angle, mixed_mode):
    if mode == "I":
        t0, final, g_c, column = LAW.tn0, LAW.delta_nf, LAW.GIc, 0
    else:
        t0, final, g_c, column = LAW.ts0, LAW.delta_sf, LAW.GIIc, 1
    opening = np.linspace(0.0, 1.2 * final, 40001)
    path = np.zeros((len(opening), 2))
    path[:, column] = opening
    law = dataclasses.replace(LAW, mixed_mode=mixed_mode)
    tractions, states, failed_at = drive(path, law=law, angle=angle)
    peak = np.abs(tractions[:, column]).max()
    assert peak == pytest.approx(t0, rel=0.01)
    assert np.abs(tractions[:, 1 - column]).max() < 1e-6 * t0  # no coupling in pure mode
    assert failed_at is not None
    assert opening[failed_at] == pytest.approx(final, rel=0.01)
    dissipated = states[-1, G_I] + states[-1, G_II]
    assert dissipated == pytest.approx(g_c, rel=0.01)
    assert states[-1, G_II if mode == "I" else G_I] < 1e-12 * g_c
    # the work done on the element equals what it dissipated (nothing stored after failure)
    assert _work(path, tractions) == pytest.approx(g_c, rel=0.01)
    # only round-off compression (the penalty a failed face keeps) is left
    assert np.abs(tractions[failed_at + 1:]).max() < 1e-6 * t0


def _expected_mixed(beta, law=LAW):
    """Onset and dissipation of the implemented law on the proportional path ds = beta dn.

    With ``delta = lam (c, s)``, ``(c, s) = (1, beta) / sqrt(1 + beta^2)``: onset at
    ``lam0`` on the QUADS ellipse, then ``D_n = dnf (lam - lam0) / (lam (dnf - lam0 c))``,
    ``D_s = dsf (lam - lam0) / (lam (dsf - lam0 s))`` (each 1 beyond its final
    separation), ``D = min(1, sqrt(D_n^2 + D_s^2))``, ``dG_I = kn (lam c)^2 / 2 dD``,
    ``dG_II = ks (lam s)^2 / 2 dD``, failure when ``(G_I/GIc)^2 + (G_II/GIIc)^2 = 1`` or
    ``D = 1``. Integrated on a grid 100 times finer than the element is driven on.
    """
    c, s = 1.0 / math.hypot(1.0, beta), beta / math.hypot(1.0, beta)
    lam0 = 1.0 / math.hypot(law.kn * c / law.tn0, law.ks * s / law.ts0)
    dnf, dsf = law.delta_nf, law.delta_sf

    def damage(lam):
        lam = np.asarray(lam, dtype=float)
        dn = np.where(lam * c >= dnf, 1.0, dnf * (lam - lam0) / (lam * (dnf - lam0 * c)))
        ds = np.where(lam * s >= dsf, 1.0, dsf * (lam - lam0) / (lam * (dsf - lam0 * s)))
        return np.minimum(1.0, np.hypot(dn, ds))

    # D(lam) on a fine grid from onset to D = 1, and the dissipation integrals along it
    lam_one = lam0
    while damage(lam_one) < 1.0:
        lam_one *= 1.01
    lam = np.linspace(lam0, lam_one, 2_000_001)
    d = damage(lam)
    y_mid = 0.5 * (lam[1:] ** 2 + lam[:-1] ** 2) * 0.5
    increments = np.diff(d)
    g1 = np.concatenate([[0.0], np.cumsum(law.kn * c * c * y_mid * increments)])
    g2 = np.concatenate([[0.0], np.cumsum(law.ks * s * s * y_mid * increments)])
    criterion = (g1 / law.GIc) ** 2 + (g2 / law.GIIc) ** 2
    end = int(np.argmax((criterion >= 1.0) | (d >= 1.0)))
    return lam0, (c, s), lam[end], g1[end], g2[end]


@pytest.mark.parametrize("beta", [0.3, 1.0, 3.0])
def test_mixed_mode_onset_on_quads_ellipse_and_dissipation(beta):
    lam0, (c, s), lam_fail, g1, g2 = _expected_mixed(beta)
    lam = np.linspace(0.0, 1.1 * lam_fail, 60001)
    path = np.column_stack([lam * c, lam * s])
    tractions, states, failed_at = drive(path)
    onset = int(np.argmax(states[:, DAMAGE] > 0))
    tn, ts = tractions[onset - 1]
    quads = (tn / LAW.tn0) ** 2 + (ts / LAW.ts0) ** 2
    assert quads == pytest.approx(1.0, abs=0.01)
    assert lam[onset] == pytest.approx(lam0, rel=0.01)
    assert failed_at is not None
    assert lam[failed_at] == pytest.approx(lam_fail, rel=0.01)
    assert states[-1, G_I] == pytest.approx(g1, rel=0.01)
    assert states[-1, G_II] == pytest.approx(g2, rel=0.01)
    assert _work(path, tractions) == pytest.approx(g1 + g2, rel=0.01)


def test_mixed_mode_law_is_not_camanho_davila():
    """The implemented combination D = sqrt(Dn^2 + Ds^2) dissipates less than the
    effective-displacement law at the same mode mix (REFERENCE.md): a documented fact."""
    beta = 1.0
    _, _, _, g1, g2 = _expected_mixed(beta)
    alpha = 2.0
    camanho = (1 + beta**2) * ((1 / LAW.GIc) ** alpha
                               + (beta**2 / LAW.GIIc) ** alpha) ** (-1 / alpha)
    assert g1 + g2 < camanho


def test_any_shear_at_onset_makes_the_law_brittle():
    """Eqs 4-6 with path onset components: a 1e-4 shear ratio already ends the element
    near 3.3 onset separations with 7 % of GIc dissipated (pure mode I: 45, 100 %). This
    documents the law as read (module notes of fdem.kernels.cohesive); it is not a fit."""
    lam0, _, lam_fail, g1, g2 = _expected_mixed(1e-4)
    assert lam_fail / lam0 == pytest.approx(3.3, abs=0.1)
    assert g1 / LAW.GIc == pytest.approx(0.073, abs=0.002)
    opening = np.linspace(0, 4 * lam0, 20001)
    path = np.column_stack([opening, 1e-4 * opening])
    _, states, failed_at = drive(path)
    assert failed_at is not None
    assert states[-1, G_I] == pytest.approx(g1, rel=0.01)


@pytest.mark.parametrize("beta", [0.3, 1.0, 3.0])
def test_effective_law_dissipates_the_power_law_toughness(beta):
    """Abaqus-style effective separation: on a proportional path the element dissipates
    G_c = ((m_I / GIc)^2 + (m_II / GIIc)^2)^(-1/2), m the onset energy fractions, and
    fails where eq 11 is met."""
    law = dataclasses.replace(LAW, mixed_mode="effective")
    c, s = 1.0 / math.hypot(1.0, beta), beta / math.hypot(1.0, beta)
    lam0 = 1.0 / math.hypot(law.kn * c / law.tn0, law.ks * s / law.ts0)
    e_i, e_ii = law.kn * (lam0 * c) ** 2, law.ks * (lam0 * s) ** 2
    g_c = ((e_i / (e_i + e_ii) / law.GIc) ** 2 + (e_ii / (e_i + e_ii) / law.GIIc) ** 2) ** -0.5
    lam_f = 2.0 * g_c * lam0 / (e_i + e_ii)
    lam = np.linspace(0.0, 1.1 * lam_f, 60001)
    path = np.column_stack([lam * c, lam * s])
    tractions, states, failed_at = drive(path, law=law)
    onset = int(np.argmax(states[:, DAMAGE] > 0))
    tn, ts = tractions[onset - 1]
    assert (tn / law.tn0) ** 2 + (ts / law.ts0) ** 2 == pytest.approx(1.0, abs=0.01)
    assert failed_at is not None
    assert lam[failed_at] == pytest.approx(lam_f, rel=0.01)
    g1, g2 = states[-1, G_I], states[-1, G_II]
    assert g1 + g2 == pytest.approx(g_c, rel=0.01)
    assert (g1 / law.GIc) ** 2 + (g2 / law.GIIc) ** 2 == pytest.approx(1.0, abs=0.02)
    assert _work(path, tractions) == pytest.approx(g_c, rel=0.01)


def test_unknown_mixed_mode_is_refused():
    with pytest.raises(fdem.InvalidInputError, match="mixed_mode"):
        dataclasses.replace(LAW, mixed_mode="abaqus")


def test_unloading_and_reloading_follow_the_degraded_stiffness():
    peak_opening = 0.3 * LAW.delta_nf
    up = np.linspace(0.0, peak_opening, 4001)
    down = np.linspace(peak_opening, 0.0, 2001)[1:]
    again = np.linspace(0.0, 0.5 * LAW.delta_nf, 4001)[1:]
    opening = np.concatenate([up, down, again])
    path = np.column_stack([opening, np.zeros_like(opening)])
    tractions, states, _ = drive(path)
    d_at_peak = states[len(up) - 1, DAMAGE]
    assert 0.0 < d_at_peak < 1.0
    unload = slice(len(up), len(up) + len(down) - 1)
    np.testing.assert_allclose(states[unload, DAMAGE], d_at_peak, rtol=0, atol=0)
    secant = (1.0 - d_at_peak) * LAW.kn
    np.testing.assert_allclose(tractions[unload, 0], secant * opening[unload], rtol=1e-9)
    # reloading: same secant until the previous maximum, then softening resumes
    reload = len(up) + len(down)
    below = reload + np.flatnonzero(opening[reload:] < peak_opening * (1 - 1e-9))
    np.testing.assert_allclose(tractions[below, 0], secant * opening[below], rtol=1e-9)
    assert states[-1, DAMAGE] > d_at_peak


def test_pure_compression_causes_no_damage():
    closing = -np.linspace(0.0, 50 * LAW.delta_n0, 2001)
    path = np.column_stack([closing, np.zeros_like(closing)])
    tractions, states, failed_at = drive(path)
    assert failed_at is None
    assert np.all(states[:, DAMAGE] == 0.0)
    assert np.all(states[:, FAILED] == 0.0)
    np.testing.assert_allclose(tractions[:, 0], LAW.kn * closing, rtol=1e-12, atol=1e-6)


def test_failed_element_keeps_its_compression_penalty():
    opening = np.concatenate([np.linspace(0.0, 1.1 * LAW.delta_nf, 20001),
                              np.linspace(1.1 * LAW.delta_nf, -LAW.delta_n0, 2001)])
    path = np.column_stack([opening, np.zeros_like(opening)])
    tractions, states, failed_at = drive(path)
    assert failed_at is not None
    after = np.arange(failed_at + 1, len(opening))
    expected = np.where(opening[after] < 0, LAW.kn * opening[after], 0.0)
    np.testing.assert_allclose(tractions[after, 0], expected, rtol=1e-12, atol=1e-6)


def test_inadmissible_laws_are_refused_with_the_allowed_range():
    with pytest.raises(fdem.InadmissibleLawError, match="mode I softening"):
        fdem.CohesiveLaw(kn=1e12, ks=1e12, tn0=5e6, ts0=1e6, GIc=5.0, GIIc=165.0)
    # delta_f == delta_0 exactly is refused as well
    kn = 1e12
    tn0 = 5e6
    with pytest.raises(fdem.InadmissibleLawError, match="GIc >"):
        fdem.CohesiveLaw(kn=kn, ks=1e13, tn0=tn0, ts0=18e6, GIc=tn0**2 / (2 * kn), GIIc=165.0)
    with pytest.raises(fdem.InadmissibleLawError, match="mode II"):
        fdem.CohesiveLaw(kn=9.5e12, ks=1e10, tn0=5e6, ts0=18e6, GIc=60.0, GIIc=1.0)
    with pytest.raises(fdem.InvalidInputError, match="positive"):
        fdem.CohesiveLaw(kn=-1.0, ks=1e13, tn0=5e6, ts0=18e6, GIc=60.0, GIIc=165.0)


def test_sandstone_is_table1_in_si():
    rock = fdem.SANDSTONE
    assert (rock.solid.E, rock.solid.nu, rock.solid.density) == (15e9, 0.3, 2500.0)
    assert (rock.platen.E, rock.platen.nu, rock.platen.density) == (210e9, 0.3, 7800.0)
    law = rock.cohesive
    assert (law.kn, law.ks, law.tn0, law.ts0, law.GIc, law.GIIc, law.power) == (
        9.5e12, 1.76e13, 5e6, 18e6, 60.0, 165.0, 2.0)


def test_mesh_objective_penalty():
    law = LAW.mesh_objective(15e9, 1e-3, alpha=50.0)
    assert law.kn == pytest.approx(50 * 15e9 / 1e-3)
    assert law.ks / law.kn == pytest.approx(LAW.ks / LAW.kn)
    assert (law.tn0, law.GIc) == (LAW.tn0, LAW.GIc)


@pytest.mark.parametrize("beta", [0.05, 0.3, 1.0, 3.0])
@pytest.mark.parametrize("mixed_mode", ["seed003", "effective"])
def test_work_to_failure_equals_the_fracture_energy(beta, mixed_mode):
    """Along a proportional path to failure and beyond, the work of the tractions equals
    G_I + G_II of the failed element."""
    law = dataclasses.replace(LAW, mixed_mode=mixed_mode)
    lam0 = 1.0 / math.hypot(law.kn / law.tn0, beta * law.ks / law.ts0)
    opening = np.linspace(0, 60 * lam0, 60001)
    path = np.column_stack([opening, beta * opening])
    tractions, states, failed_at = drive(path, law)
    assert failed_at is not None
    assert states[-1, G_I] + states[-1, G_II] == pytest.approx(_work(path, tractions),
                                                               rel=2e-3)


def test_removal_by_eq11_before_full_damage_keeps_the_energy():
    """An element half damaged with G_I just short of eq 11: the next opening step removes
    it at D < 1. Stored energy plus fracture energy is continuous across that step (to the
    work of the step): the elastic energy (1 - D) Y it still held is counted as fracture
    energy, not lost."""
    from fdem.kernels.cohesive import cohesive_energy
    from fdem.kernels.columns import DN0, DN_MAX, ONSET, Y_I

    mesh = _element()
    side_a, side_b = mesh.cohesive_side_a, mesh.cohesive_side_b
    weights = 0.5 * mesh.cohesive_lengths
    normal = mesh.cohesive_normals[0]
    law = make_law_array(LAW)
    dn0 = LAW.tn0 / LAW.kn
    state = initial_state(1)
    opening = 10 * dn0
    state[0, ONSET] = 1.0
    state[0, DN0] = dn0
    state[0, DN_MAX] = opening
    dnf = LAW.delta_nf
    damage = dnf * (opening - dn0) / (opening * (dnf - dn0))
    state[0, DAMAGE] = damage
    state[0, G_I] = 0.9999 * LAW.GIc
    state[0, Y_I] = 0.5 * LAW.kn * opening**2
    x0 = mesh.points.copy()
    x0[side_b[0]] += opening * normal
    before = cohesive_energy(0, x0, side_a, side_b, weights, law, state) + 2 * weights[0] * (
        state[0, G_I] + state[0, G_II])
    out = np.zeros((4, 2))
    cohesive_element(0, x0, side_a, side_b, weights, law, state, out, 0)
    force_before = out[2].copy()  # on side B of pair a, the pair that moves
    x1 = x0.copy()
    x1[side_b[0]] += 0.02 * dn0 * normal
    failed = cohesive_element(0, x1, side_a, side_b, weights, law, state, out, 0)
    assert failed == 1 and damage < 0.95
    after = cohesive_energy(0, x1, side_a, side_b, weights, law, state) + 2 * weights[0] * (
        state[0, G_I] + state[0, G_II])
    # work done on the element over the step: -(force it exerts on the moving node) . dx
    work = -0.5 * (force_before + out[2]) @ (0.02 * dn0 * normal)
    assert after == pytest.approx(before + work, rel=1e-3)
    assert cohesive_energy(0, x1, side_a, side_b, weights, law, state) == 0.0


@pytest.mark.parametrize("mixed_mode", ["seed003", "effective"])
@pytest.mark.parametrize("mu", [0.0, 0.6])
def test_shear_friction_raises_the_onset_shear_strength_in_compression(mu, mixed_mode):
    """Mohr-Coulomb onset: closed to ``dn = -c`` and then slid, the element starts to
    soften at ``ts = ts0 + mu kn c`` (ds0 = ts / ks). Then, pure mode II from ds0:

    - seed003: ``D = dsf (ds - ds0) / (ds (dsf - ds0))``, ``dG_II = ks ds^2 / 2 dD``, so
      ``G_II(ds) = ks dsf ds0 (ds - ds0) / (2 (dsf - ds0))``; eq 11 (G_II = GIIc) fails it
      at ``ds0 + (ts0 / ts) (dsf - ds0)``, where it holds ``(1 - D) ks ds^2 / 2`` more;
    - effective: it fails at ``dmf = 2 GIIc / ts`` with GIIc dissipated.

    The work done on the element is the compression energy ``kn c^2 / 2`` it still stores
    (the failed faces' penalty) plus what it dissipated."""
    law = dataclasses.replace(LAW, shear_friction=mu, mixed_mode=mixed_mode)
    c = 0.5 * LAW.ts0 / (0.6 * LAW.kn)  # mu kn c = ts0 / 2 at mu = 0.6
    strength = LAW.ts0 + mu * LAW.kn * c
    ds0, dsf = strength / LAW.ks, LAW.delta_sf
    if mixed_mode == "seed003":
        ds_fail = ds0 + LAW.ts0 / strength * (dsf - ds0)
        damage = dsf * (ds_fail - ds0) / (ds_fail * (dsf - ds0))
        dissipated = LAW.GIIc + (1.0 - damage) * 0.5 * LAW.ks * ds_fail**2
    else:
        ds_fail = 2.0 * LAW.GIIc / strength
        dissipated = LAW.GIIc
    closing = np.column_stack([np.linspace(0.0, -c, 201), np.zeros(201)])
    sliding = np.column_stack([np.full(60000, -c), np.linspace(0.0, 1.2 * ds_fail, 60000)])
    path = np.vstack([closing, sliding[1:]])
    tractions, states, failed_at = drive(path, law=law, angle=0.4)
    onset = int(np.argmax(states[:, DAMAGE] > 0))
    assert onset > len(closing)
    assert tractions[onset - 1, 0] == pytest.approx(-LAW.kn * c, rel=1e-9)
    assert tractions[onset - 1, 1] == pytest.approx(strength, rel=1e-3)
    assert np.abs(tractions[:, 1]).max() == pytest.approx(strength, rel=1e-3)
    assert path[failed_at, 1] == pytest.approx(ds_fail, rel=1e-3)
    assert states[-1, G_I] == 0.0
    assert states[-1, G_II] == pytest.approx(dissipated, rel=1e-3)
    assert _work(path, tractions) == pytest.approx(0.5 * LAW.kn * c * c + dissipated, rel=1e-3)


@pytest.mark.parametrize("beta", [0.3, 3.0])
def test_shear_friction_leaves_the_law_in_tension_unchanged(beta):
    """On an opening path the normal traction is never compressive: the element with
    shear_friction follows the seed 003 law to the bit."""
    lam = np.linspace(0.0, 2.0 * LAW.delta_nf, 20001)
    path = np.column_stack([lam, beta * lam])
    plain = drive(path)
    frictional = drive(path, law=dataclasses.replace(LAW, shear_friction=0.6))
    assert plain[2] is not None and plain[2] == frictional[2]
    assert np.array_equal(plain[0], frictional[0]) and np.array_equal(plain[1], frictional[1])


@pytest.mark.parametrize("bad", [-0.1, math.inf, math.nan, "0.6"])
def test_inadmissible_shear_friction_is_refused(bad):
    with pytest.raises(fdem.InvalidInputError, match="shear_friction.*>= 0"):
        dataclasses.replace(LAW, shear_friction=bad)


# --- the turning frame: intact elements conserve energy and angular momentum -------------

def _prestressed(damage, angle=0.0, onset=True):
    """The element's four nodes (a_A, b_A, a_B, b_B) with pair a opened and slid and pair
    b closed and slid the other way (Table 1's kn and ks, 9.5e12 and 1.76e13 Pa/m,
    differ), the whole turned by ``angle``; a state held at ``damage`` past onset (with
    onset separations of 1 m, so the damage cannot grow), or before onset."""
    mesh = _element()
    side_a, side_b = mesh.cohesive_side_a, mesh.cohesive_side_b
    normal, tangent = mesh.cohesive_normals[0], mesh.cohesive_tangents[0]
    x = mesh.points.copy()
    scale = LAW.tn0 / LAW.kn
    x[side_b[0, 0]] += 0.4 * scale * normal + 0.5 * scale * tangent
    x[side_b[0, 1]] += -0.3 * scale * normal - 0.2 * scale * tangent
    rotation = np.array([[math.cos(angle), -math.sin(angle)],
                         [math.sin(angle), math.cos(angle)]])
    state = initial_state(1)
    if onset:
        state[0, ONSET] = 1.0
        state[0, DN0] = state[0, DS0] = 1.0
        state[0, DAMAGE] = damage
    return x @ rotation.T, side_a, side_b, 0.5 * mesh.cohesive_lengths, state


def _pair_torque(x, side_a, side_b, pair):
    """Torque of the pair forces ``pair`` (2, 2) on side A, their negatives on side B."""
    arms = x[side_a[0]] - x[side_b[0]]  # -d_p: the side-A node seen from side B
    return float(np.sum(arms[:, 0] * pair[:, 1] - arms[:, 1] * pair[:, 0]))


def _pair_torque_closed_form(x, side_a, side_b, weights, damage):
    """``w sum_p (kn_p - ks_p) dn_p ds_p`` in the current frame of the midline."""
    a, b = x[side_a[0]], x[side_b[0]]
    midline = 0.5 * (a[1] + b[1] - a[0] - b[0])
    tangent = midline / np.linalg.norm(midline)
    dn = (b - a) @ np.array([tangent[1], -tangent[0]])
    ds = (b - a) @ tangent
    remaining = 1.0 - damage
    kn = LAW.kn * np.where(dn >= 0, remaining, 1.0)
    return weights[0] * np.sum((kn - remaining * LAW.ks) * dn * ds)


def _forces(x, side_a, side_b, weights, state):
    """(n, 2) forces of the element on the mesh nodes, and its stored energy."""
    out = np.zeros((4, 2))
    cohesive_element(0, x, side_a, side_b, weights, make_law_array(LAW), state, out, 0)
    forces = np.zeros_like(x)
    np.add.at(forces, [*side_a[0], *side_b[0]], out)
    return forces, cohesive_energy(0, x, side_a, side_b, weights, make_law_array(LAW), state)


@pytest.mark.parametrize("damage", [0.0, 0.6])
@pytest.mark.parametrize("angle", [0.0, 2.3])
def test_intact_element_forces_are_minus_the_energy_gradient(damage, angle):
    """Central differences of the stored energy (at fixed damage) give the forces on all
    four nodes, the turning frame included."""
    x, side_a, side_b, weights, state = _prestressed(damage, angle)
    forces, _ = _forces(x, side_a, side_b, weights, state.copy())
    step = 1e-11
    expected = np.zeros_like(x)
    for node in (*side_a[0], *side_b[0]):
        for d in range(2):
            shifted = [x.copy(), x.copy()]
            shifted[0][node, d] += step
            shifted[1][node, d] -= step
            energy = [_forces(s, side_a, side_b, weights, state.copy())[1] for s in shifted]
            expected[node, d] = -(energy[0] - energy[1]) / (2 * step)
    assert np.abs(forces - expected).max() < 1e-6 * np.abs(forces).max()


@pytest.mark.parametrize("damage", [0.0, 0.6])
def test_rigid_rotation_of_a_prestressed_element_does_no_work(damage):
    """Turning the prestressed element rigidly through a full turn: the forces have no net
    force and no net torque at any angle, and do no work, because the stored energy does
    not depend on the rotation. The pair forces alone, ``w (tn_p n + ts_p t)`` on pair p's
    side-A node and its negative on side B (the forces before the frame's share), exert
    the torque ``w sum_p (kn_p - ks_p) dn_p ds_p``: over a quarter of the stored energy
    per radian here."""
    x0, side_a, side_b, weights, state = _prestressed(damage)
    forces, stored = _forces(x0, side_a, side_b, weights, state.copy())
    out = np.zeros((4, 2))
    cohesive_element(0, x0, side_a, side_b, weights, make_law_array(LAW), state.copy(), out, 0)
    pair_torque = _pair_torque(x0, side_a, side_b, 0.5 * (out[:2] - out[2:]))
    assert pair_torque == pytest.approx(_pair_torque_closed_form(x0, side_a, side_b, weights,
                                                                 damage), rel=1e-6)
    assert abs(pair_torque) > 0.25 * stored

    angles = np.linspace(0.0, 2.0 * math.pi, 721)
    work = 0.0
    before = None
    scale = np.abs(forces).max() * LENGTH
    for angle in angles:
        rotation = np.array([[math.cos(angle), -math.sin(angle)],
                             [math.sin(angle), math.cos(angle)]])
        x = x0 @ rotation.T
        forces, energy = _forces(x, side_a, side_b, weights, state.copy())
        assert energy == pytest.approx(stored, rel=1e-9)
        assert np.abs(forces.sum(axis=0)).max() < 1e-9 * np.abs(forces).max()
        torque = np.sum(x[:, 0] * forces[:, 1] - x[:, 1] * forces[:, 0])
        assert abs(torque) < 1e-9 * scale
        if before is not None:
            work += 0.5 * np.sum((forces + before[1]) * (x - before[0]))
        before = (x, forces)
    assert abs(work) < 1e-9 * stored


def test_element_before_onset_carries_its_pair_forces_only():
    """Before onset the frame's share is left out (the solver's side-B nodes read the
    side-A rows negated): side B's forces are exactly minus side A's, and their torque is
    the second-order ``w sum_p (kn - ks) dn_p ds_p`` (fdem.kernels.cohesive)."""
    x, side_a, side_b, weights, state = _prestressed(0.0, angle=0.4, onset=False)
    out = np.zeros((4, 2))
    cohesive_element(0, x, side_a, side_b, weights, make_law_array(LAW), state, out, 0)
    assert state[0, ONSET] == 0.0
    np.testing.assert_array_equal(out[2:], -out[:2])
    assert _pair_torque(x, side_a, side_b, out[:2]) == pytest.approx(
        _pair_torque_closed_form(x, side_a, side_b, weights, 0.0), rel=1e-6)
