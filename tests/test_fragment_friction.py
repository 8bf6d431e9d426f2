"""Friction between fragments: the pair springs against the loop-by-loop reference, a
spring leaving contact, static friction below the cone and sliding at mu N, and a closed
crack sliding under load."""


import naive
import numpy as np
import pytest
from contact_support import (
    APART,
    CONTACTOR,
    CORNER,
    TRIANGLE,
    pair_forces,
)

import fdem
from fdem.kernels.fragment_contact import spring_energy
from fdem.kernels.overlap import edge_in_triangle, overlap_energy


def _face_integrals(p1, p2, corners):
    return edge_in_triangle(*p1, *p2, *corners.ravel())


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pair_friction_matches_naive_and_keeps_momentum(seed):
    """Random velocities and springs (one beyond the cone): the kernel equals the
    face-by-face reference in forces, springs and dissipation; momentum and angular
    momentum are kept, and the contact's normal forces are unchanged."""
    rng = np.random.default_rng(seed)
    k, mu, dt = 1e9, 0.6, 2e-8
    x = np.vstack([CONTACTOR, TRIANGLE])
    v = rng.normal(0.0, 10.0 ** rng.uniform(-3, 1), x.shape)
    springs = np.hstack([rng.normal(0.0, 1e3, (1, 3)), rng.uniform(1e11, 1e12, (1, 3))])
    # face 0 (cap mu F_n = 2.8e4 N/m) beyond the cone, the others inside it
    springs[0, 0] = rng.choice([-1.0, 1.0]) * 1e5
    force, depth, friction, new, dissipated = pair_forces(CONTACTOR, TRIANGLE, k, v=v, dt=dt,
                                                           mu=mu, springs=springs)
    assert depth > 0
    expected, expected_springs, expected_loss = naive.pair_friction(
        x, v, dt, mu, k, [0, 1, 2], [3, 4, 5], springs[0], _face_integrals)
    assert abs(expected).max() > 0
    np.testing.assert_allclose(friction, expected, rtol=0, atol=1e-12 * abs(expected).max())
    np.testing.assert_allclose(new, expected_springs, rtol=1e-12, atol=0)
    assert expected_loss > 0
    assert dissipated == pytest.approx(expected_loss, rel=1e-10)
    np.testing.assert_array_equal(force, pair_forces(CONTACTOR, TRIANGLE, k)[0])
    assert abs(friction.sum(axis=0)).max() < 1e-12 * abs(friction).max()
    torque = (x[:, 0] * friction[:, 1] - x[:, 1] * friction[:, 0]).sum()
    assert abs(torque) < 1e-12 * abs(friction).max() * 1e-3


@pytest.mark.parametrize("leaves", ["faded", "apart"])
def test_a_loaded_spring_leaving_contact_is_dissipated(leaves):
    """Loaded tangential springs of a pair whose weight has faded to 0 (a corner-sharing
    pair whose copies are closer than the corner window), or whose contactor has moved
    clear of its target, are dropped: the springs read 0, no friction force acts, and the
    energy they held, ``sum T^2 / (2 k_s)``, is counted as dissipated (no energy leaves
    the account)."""
    k, mu, dt = 1e9, 0.6, 2e-8
    springs = np.array([[3e3, -2e3, 1e3, 2e11, 5e11, 1e12]])
    held = spring_energy(springs)
    assert held > 0
    if leaves == "faded":
        gap = 0.5 * CORNER[0]
        contactor = np.array([[0.2e-3, 0.2e-3], TRIANGLE[1] + [-0.25e-3, 0.0],
                              TRIANGLE[2] + [gap, 0.0]])
        corners = np.array([[5, 6, 7], [3, 4, 7]])
        assert naive.handover(gap, *CORNER)[0] == 0.0
        assert overlap_energy(contactor, TRIANGLE) > 0  # overlapping, but faded out
    else:
        contactor, corners = CONTACTOR + [5e-3, 0.0], APART
        assert overlap_energy(contactor, TRIANGLE) == 0.0
    v = np.full((6, 2), 0.1)
    force, depth, friction, new, dissipated = pair_forces(contactor, TRIANGLE, k, corners,
                                                           v=v, dt=dt, mu=mu, springs=springs)
    assert not force.any() and not friction.any()
    np.testing.assert_array_equal(new, 0.0)
    assert dissipated == pytest.approx(held, rel=1e-14)


def test_pair_friction_holds_below_the_cone_and_slides_at_mu_n():
    """A contactor whose one face crosses a resting target is moved along that face and
    back. Within the cone the face's spring returns what it took (zero work round the
    loop, no force left: static friction); moved further, the force is mu times the normal
    force at each turn, and the loop's work is what mu F_n does over the path less the
    elastic part of each leg."""
    # a small mu keeps the elastic slip mu depth, and so the path, short against the face
    k, mu, dt = 1e9, 0.05, 1e-9
    # counter-clockwise; only the face 2 -> 0 (along -x, at y = 0.3 mm) meets the target
    contactor = np.array([[-0.5e-3, 0.3e-3], [0.5e-3, -1.0e-3], [1.5e-3, 0.3e-3]])
    *_, depth = _face_integrals(contactor[2], contactor[0], TRIANGLE)
    elastic = mu * depth  # the slip the spring F_n / depth takes before sliding

    def loop(amplitude, steps=400):
        """Move the contactor by +amplitude along x and back. Returns the work done
        against the friction (trapezoid), the largest |friction| / (mu F_n) at the two
        turns, the integral of mu F_n |dx| and the force left at the end; checks that the
        work equals the kernel's dissipation plus the energy left in the spring."""
        springs = np.zeros((1, 6))
        work = 0.0
        dissipated = 0.0
        coulomb = 0.0
        turns = []
        previous = np.zeros((6, 2))
        offset = 0.0
        speed = amplitude / (steps * dt)
        for step in range(2 * steps):
            sign = 1.0 if step < steps else -1.0
            v = np.zeros((6, 2))
            v[:3, 0] = sign * speed
            offset += sign * speed * dt
            shifted = contactor + [offset, 0.0]
            force, _, friction, springs[0], lost = pair_forces(shifted, TRIANGLE, k, v=v,
                                                                dt=dt, mu=mu, springs=springs)
            dissipated += lost
            work -= 0.5 * (previous[:3, 0] + friction[:3, 0]).sum() * sign * speed * dt
            previous = friction
            normal = abs(force[:3, 1].sum())
            coulomb += mu * normal * speed * dt
            if step in (steps - 1, 2 * steps - 1):
                turns.append(abs(friction[:3, 0].sum()) / (mu * normal))
        held = spring_energy(springs)
        assert dissipated >= 0.0
        assert work == pytest.approx(dissipated + held, rel=1e-9, abs=1e-9 * coulomb)
        return work, max(turns), coulomb, abs(previous).max()

    work, turn, coulomb, left = loop(0.5 * elastic)
    assert turn < 0.55
    assert abs(work) < 1e-3 * coulomb
    assert left < 1e-6 * coulomb / elastic
    work, turn, coulomb, left = loop(5.0 * elastic)
    assert turn == pytest.approx(1.0, rel=1e-12)
    # each leg slides all but (at most) two elastic lengths of its five
    assert 0.55 * coulomb < work < coulomb


def test_a_closed_crack_sliding_under_load_dissipates_mu_n_times_the_slip():
    """A failed element held shut by a normal force N and slid along its faces: the shear
    force rises along ks to mu N and stays there, the work done on it equals the energy it
    stores plus its friction dissipation, and past the elastic part the dissipation grows
    by mu N per unit slip."""
    from fdem.kernels.cohesive import cohesive_element, cohesive_energy
    from fdem.kernels.columns import DAMAGE, FAILED, W_F
    from fdem.kernels.law import initial_state, law_array

    mu = 0.5
    law = law_array(fdem.SANDSTONE.cohesive, friction=mu)
    kn, ks = fdem.SANDSTONE.cohesive.kn, fdem.SANDSTONE.cohesive.ks
    length = 1e-3
    weights = np.array([0.5 * length])
    side_a, side_b = np.array([[0, 1]]), np.array([[2, 3]])
    state = initial_state(1)
    state[0, DAMAGE] = 1.0
    state[0, FAILED] = 1.0
    closure = 2e-7  # side B pushed into side A: dn = -closure at both pairs
    normal_force = kn * closure * length
    stick = mu * kn * closure / ks  # the elastic slip before Coulomb sliding
    slips = np.linspace(0.0, 20 * stick, 4001)

    def positions(s):
        return np.array([[0.0, 0.0], [length, 0.0], [s, closure], [length + s, closure]])

    def forces(s):
        out = np.zeros((5, 2))
        cohesive_element(0, positions(s), side_a, side_b, weights, law, state, out, 0)
        return out[:4]

    work = 0.0
    previous = forces(0.0)
    shear = []
    for s0, s1 in zip(slips[:-1], slips[1:], strict=True):
        current = forces(s1)
        # the work done on the element by whoever moves side B: minus the element's forces
        work -= 0.5 * (previous[2:, 0] + current[2:, 0]).sum() * (s1 - s0)
        previous = current
        shear.append(-current[2:, 0].sum())
    shear = np.array(shear)
    stored = cohesive_energy(0, positions(slips[-1]), side_a, side_b, weights, law, state)
    normal_energy = 0.5 * kn * closure ** 2 * length
    assert shear.max() == pytest.approx(mu * normal_force, rel=1e-12)
    assert shear[np.searchsorted(slips[1:], 0.5 * stick)] == pytest.approx(
        0.5 * mu * normal_force, rel=1e-2)
    dissipated = state[0, W_F]
    assert dissipated > 0
    assert work == pytest.approx(stored - normal_energy + dissipated, rel=1e-4)
    assert dissipated == pytest.approx(mu * normal_force * (slips[-1] - stick), rel=1e-3)
