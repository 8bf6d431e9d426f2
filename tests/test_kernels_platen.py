"""The platen and jaw contact kernels equal their slow references in tests/naive/ on
random contacts, with friction, offsets and the platens' sides."""

from __future__ import annotations

import naive
import numpy as np
import pytest
from kernel_support import (  # _report: the largest differences, printed with -s
    PLATEN,
    SIZE,
    _report,  # noqa: F401
    assert_matches,
)

from fdem import SANDSTONE
from fdem.kernels.columns import (
    PLATEN_COLUMNS,
)
from fdem.kernels.platen import platen_contact, platen_energy

# --- platen contact ----------------------------------------------------------------------------


def contact_case(rng, mu):
    """40 contact nodes: penetrating the bottom, the top or neither; sticking and slipping."""
    nc = 40
    y_bottom, y_top = 0.0, 2e-3
    kp = SANDSTONE.solid.plane_strain_modulus / SIZE
    platen = dict.fromkeys(PLATEN_COLUMNS, 0.0)
    # platens 1.5 mm wide about x = 0: the nodes lie within -1 and 1 mm, some beyond
    platen.update(y_bottom=y_bottom, y_top0=y_top + 1e-6, speed=0.1, kp=kp,
                  kt=kp if mu > 0 else 0.0, mu=mu, half_width=0.75e-3)
    platen = np.array([platen[c] for c in PLATEN_COLUMNS])
    where = np.array(["bottom"] * 14 + ["top"] * 14 + ["neither"] * 10 + ["touching"] * 2)
    depth = rng.uniform(0.05, 2.0, nc) * 1e-6
    y = np.select([where == "bottom", where == "top", where == "neither"],
                  [y_bottom - depth, y_top + depth, rng.uniform(1e-4, 1.9e-3, nc)], y_bottom)
    y[-1] = y_top
    n_nodes = nc + 5
    nodes = rng.permutation(n_nodes)[:nc].astype(np.int64)
    x = np.zeros((n_nodes, 2))
    x[:, 0] = rng.uniform(-1e-3, 1e-3, n_nodes)
    x[nodes, 1] = y
    weights = rng.uniform(0.5, 3.0, nc) * 1e-4
    dt = 5e-8
    v = rng.normal(0.0, 1.0, (n_nodes, 2))
    cap = mu * kp * weights * depth
    # springs at 40 %-120 % of the cap with either sign: some stick, some slip
    springs = np.zeros((nc, 2))
    springs[:, 0] = np.where(where == "bottom", 1.0, 0.3) * rng.uniform(0.4, 1.2, nc) * cap
    springs[:, 1] = np.where(where == "top", 1.0, 0.3) * rng.uniform(0.4, 1.2, nc) * cap
    springs *= rng.choice([-1.0, 1.0], (nc, 2))
    springs[where == "neither"] = rng.uniform(-1.0, 1.0, (np.sum(where == "neither"), 2))
    work = rng.uniform(0.0, 1e-6, nc)
    return x, v, dt, y_top, nodes, weights, platen, springs, work


@pytest.mark.parametrize("mu", [0.0, 0.3])
@pytest.mark.parametrize("seed", [51, 52])
def test_platen_contact_matches_naive(seed, mu):
    rng = np.random.default_rng(seed)
    x, v, dt, y_top, nodes, weights, platen, springs, work = contact_case(rng, mu)
    expected = naive.platen_contact(x, v, dt, y_top, nodes, weights, platen, springs, work)
    got_springs, got_work = springs.copy(), work.copy()
    out = np.full((len(nodes) + 9, 2), np.nan)
    top, bottom = platen_contact(x, v, dt, y_top, nodes, weights, np.zeros((len(nodes), 2)),
                                 platen, got_springs, got_work, out, 4)
    assert np.all(np.isnan(out[:4])) and np.all(np.isnan(out[-5:]))
    name = f"platen(mu={mu:g})"
    assert_matches(f"{name}.forces", out[4:-5], expected[0])
    assert_matches(f"{name}.force_top", top, expected[1])
    assert_matches(f"{name}.force_bottom", bottom, expected[2])
    assert_matches(f"{name}.friction_state", got_springs, expected[3])
    assert_matches(f"{name}.friction_work", got_work, expected[4])
    # nodes beyond the platens' edges touch neither
    beyond = np.abs(x[nodes, 0]) > platen[PLATEN["half_width"]]
    assert beyond.any() and not out[4:-5][beyond].any()
    # the case covers sticking and slipping contacts on both platens
    if mu > 0:
        new = expected[3]
        penetration = np.column_stack([platen[PLATEN["y_bottom"]] - x[nodes, 1],
                                       x[nodes, 1] - y_top])
        penetration[beyond] = -1.0
        cap = mu * platen[PLATEN["kp"]] * weights[:, None] * np.maximum(penetration, 0.0)
        touching = cap > 0
        slipping = touching & np.isclose(np.abs(new), cap, rtol=1e-14, atol=0)
        assert np.sum(slipping[:, 0]) > 0 and np.sum(slipping[:, 1]) > 0
        assert np.sum(touching & ~slipping) > 2
        assert np.all(new[~touching] == 0.0) and np.all(expected[4] >= work)
    else:
        assert np.array_equal(expected[3], springs)


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_platen_energy_matches_naive(mu):
    rng = np.random.default_rng(61)
    x, _, _, y_top, nodes, weights, platen, springs, _ = contact_case(rng, mu)
    got = platen_energy(x, y_top, nodes, weights, np.zeros((len(nodes), 2)), platen, springs)
    expected = naive.platen_energy(x, y_top, nodes, weights, platen, springs)
    for i, name in enumerate(("energy", "deepest", "half_top", "half_bottom")):
        assert_matches(f"platen_energy(mu={mu:g}).{name}", got[i], expected[i])


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_platen_contacts_with_offsets_act_beyond_them_and_drop_them_outside(mu):
    """Contacts with offsets into the platens (the ends of freed faces): forces, springs,
    work and energy are the naive ones on the penetration beyond the offset; a contact
    within its offset carries nothing, and a node out of a platen loses its offset there."""
    rng = np.random.default_rng(62)
    x, v, dt, y_top, nodes, weights, platen, springs, work = contact_case(rng, mu)
    penetration = np.column_stack([platen[PLATEN["y_bottom"]] - x[nodes, 1],
                                   x[nodes, 1] - y_top])
    # offsets of 0-150 % of each penetration (some contacts within theirs), and on nodes
    # out of a platen
    offsets = np.abs(penetration) * rng.uniform(0.0, 1.5, penetration.shape)
    penetration[np.abs(x[nodes, 0]) > platen[PLATEN["half_width"]]] = -1.0  # beyond the edge
    expected = naive.platen_contact(x, v, dt, y_top, nodes, weights, platen, springs, work,
                                    offsets)
    got_offsets, got_springs, got_work = offsets.copy(), springs.copy(), work.copy()
    out = np.zeros((len(nodes), 2))
    top, bottom = platen_contact(x, v, dt, y_top, nodes, weights, got_offsets, platen,
                                 got_springs, got_work, out, 0)
    name = f"offsets(mu={mu:g})"
    assert_matches(f"{name}.forces", out, expected[0])
    assert_matches(f"{name}.force_top", top, expected[1])
    assert_matches(f"{name}.force_bottom", bottom, expected[2])
    assert_matches(f"{name}.friction_state", got_springs, expected[3])
    assert_matches(f"{name}.friction_work", got_work, expected[4])
    within = (penetration > 0) & (offsets >= penetration)
    assert within.any() and ((penetration > 0) & ~within).any()
    assert np.all(out[within.any(axis=1) & ~((penetration > 0) & ~within).any(axis=1)] == 0.0)
    np.testing.assert_array_equal(got_offsets, np.where(penetration <= 0, 0.0, offsets))
    got = platen_energy(x, y_top, nodes, weights, offsets, platen, springs)
    want = naive.platen_energy(x, y_top, nodes, weights, platen, springs, offsets)
    for i, column in enumerate(("energy", "deepest", "half_top", "half_bottom")):
        assert_matches(f"{name}.{column}", got[i], want[i])


def _flat_platen(mu, half_width=1e-3):
    """Flat platens 2 mm apart, ``half_width`` about x = 0."""
    platen = dict.fromkeys(PLATEN_COLUMNS, 0.0)
    kp = SANDSTONE.solid.plane_strain_modulus / SIZE
    platen.update(y_bottom=0.0, y_top0=2e-3, speed=0.1, kp=kp, kt=kp if mu > 0 else 0.0,
                  mu=mu, half_width=half_width)
    return np.array([platen[c] for c in PLATEN_COLUMNS])


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_a_node_coming_round_a_platens_edge_meets_its_side_from_zero(mu):
    """A node 0.3 mm below the bottom face that moves in past the edge (x from 1.002 to
    0.998 mm, half-width 1 mm; two places beyond it, two within): it meets the block's
    side, so its energy starts from zero, and it is pushed out sideways; deep in the block
    (nearer the face) it is pushed up. The energy of the spring is ``kp w e^2 / 2`` with
    ``e`` the depth past the side (the face alone put ``kp w (0.3 mm)^2 / 2`` on it at
    once, the blow-up of a crushed particle). With friction, the spring a face-held node
    carries lets go onto the side with its energy as friction work. Kernel and naive
    reference agree."""
    platen = _flat_platen(mu)
    kp = platen[PLATEN["kp"]]
    w = 2e-4
    depth = 3e-4
    xs = 1e-3 + np.array([2e-6, 1e-9, -1e-9, -2e-6, -1e-3 + 1e-5])
    x = np.column_stack([xs, np.full(len(xs), -depth)])
    nodes = np.arange(len(xs), dtype=np.int64)
    weights = np.full(len(xs), w)
    springs = np.zeros((len(xs), 2))
    springs[:, 0] = 0.5 * mu * kp * w * depth  # a face-held spring, half its cap
    work = np.zeros(len(xs))
    v = np.zeros_like(x)
    y_top = 2e-3
    got_springs, got_work = springs.copy(), work.copy()
    out = np.zeros((len(xs), 2))
    platen_contact(x, v, 5e-8, y_top, nodes, weights, np.zeros((len(xs), 2)), platen,
                   got_springs, got_work, out, 0)
    expected = naive.platen_contact(x, v, 5e-8, y_top, nodes, weights, platen, springs, work)
    for name, got, want in zip(("forces", "friction_state", "friction_work"),
                               (out, got_springs, got_work),
                               (expected[0], expected[3], expected[4]), strict=True):
        assert_matches(f"side(mu={mu:g}).{name}", got, want)
    inside = np.maximum(1e-3 - xs, 0.0)
    np.testing.assert_allclose(out[:4, 0], kp * w * inside[:4], rtol=1e-12, atol=0)
    np.testing.assert_array_equal(out[:4, 1], 0.0)
    # deep in the block, nearer the face: pushed up by the face (and held by its spring)
    assert out[4, 1] == pytest.approx(kp * w * depth, rel=1e-12)
    assert out[4, 0] == springs[4, 0]
    energies = [platen_energy(x[[i]], y_top, nodes[:1], weights[:1], np.zeros((1, 2)),
                              platen, np.zeros((1, 2)))[0] for i in range(len(xs))]
    np.testing.assert_allclose(energies[:4], 0.5 * kp * w * inside[:4] ** 2, rtol=1e-12,
                               atol=0)
    assert energies[2] < 1e-10 * 0.5 * kp * w * depth**2  # (1 nm / 0.3 mm)^2 of it
    if mu > 0:
        # on the side the face's spring let go, its energy now friction work; the node
        # deep in the block kept it (no slip); beyond the edge it is out of contact
        assert np.all(got_springs[:4, 0] == 0.0) and got_springs[4, 0] == springs[4, 0]
        np.testing.assert_allclose(got_work[2:4], springs[2:4, 0] ** 2 / (2 * kp * w),
                                   rtol=1e-12)
        assert np.all(got_work[[0, 1, 4]] == 0.0)


def _jaw_platen(radius, mu, speed=0.1):
    """Jaws of radius 1.5 ``radius`` around a disc of that radius centred at (0, radius)."""
    platen = dict.fromkeys(PLATEN_COLUMNS, 0.0)
    kp = SANDSTONE.solid.plane_strain_modulus / SIZE
    platen.update(y_bottom=0.0, y_top0=2 * radius, speed=speed, kp=kp,
                  kt=kp if mu > 0 else 0.0, mu=mu, jaw_radius=1.5 * radius, x_centre=0.0)
    return np.array([platen[c] for c in PLATEN_COLUMNS])


@pytest.mark.parametrize("mu", [0.0, 0.3])
@pytest.mark.parametrize("seed", [81, 82])
def test_jaw_contact_matches_naive_and_geometry(seed, mu):
    """Curved jaws of radius 1.5 R on a disc of radius R whose rim nodes are moved radially
    by +-2 um: kernel and naive reference agree (with friction: random velocities and
    springs, some sticking, some slipping); without friction an outward node feels a
    radial force."""
    rng = np.random.default_rng(seed)
    radius, nc = 1e-3, 60
    platen = _jaw_platen(radius, mu)
    kp = platen[PLATEN["kp"]]
    angle = np.sort(rng.uniform(-np.pi, np.pi, nc))
    angle[:6] = [-0.5 * np.pi, -0.5 * np.pi + 0.01, -0.5 * np.pi - 0.02,
                 0.5 * np.pi, 0.5 * np.pi + 0.01, 0.5 * np.pi - 0.02]
    r = radius + rng.uniform(-2e-6, 2e-6, nc)
    r[:6] = radius + 2e-6
    x = np.column_stack([r * np.cos(angle), radius + r * np.sin(angle)])
    nodes = np.arange(nc, dtype=np.int64)
    weights = rng.uniform(0.5, 3.0, nc) * 1e-5
    y_top = 2 * radius - 1e-6
    v = rng.normal(0.0, 0.05, (nc, 2)) if mu > 0 else np.zeros_like(x)
    # springs at 40 %-120 % of a cap of about the largest penetration, either sign
    springs = (mu * kp * weights[:, None] * 3e-6 * rng.uniform(0.4, 1.2, (nc, 2))
               * rng.choice([-1.0, 1.0], (nc, 2)))
    work = rng.uniform(0.0, 1e-9, nc)
    expected = naive.platen_contact(x, v, 5e-8, y_top, nodes, weights, platen, springs, work)
    out = np.zeros((nc, 2))
    top, bottom = platen_contact(x, v, 5e-8, y_top, nodes, weights, np.zeros((nc, 2)), platen,
                                 springs, work, out, 0)
    assert_matches(f"jaws(mu={mu:g}).forces", out, expected[0])
    assert_matches(f"jaws(mu={mu:g}).force_top", top, expected[1])
    assert_matches(f"jaws(mu={mu:g}).force_bottom", bottom, expected[2])
    assert_matches(f"jaws(mu={mu:g}).springs", springs, expected[3])
    assert_matches(f"jaws(mu={mu:g}).work", work, expected[4])
    assert top > 0 and bottom > 0
    touching = np.flatnonzero(np.any(out != 0.0, axis=1))
    assert len(touching) >= 2
    if mu > 0:
        assert np.any(expected[4] > work + 1e-30), "no contact slipped"
    for j in touching if mu == 0 else ():
        # the force points from the node towards the jaw's centre
        below = x[j, 1] < radius
        centre = np.array([0.0, 1.5 * radius if below else y_top - 1.5 * radius])
        towards = centre - x[j]
        cross = out[j, 0] * towards[1] - out[j, 1] * towards[0]
        assert abs(cross) < 1e-9 * np.linalg.norm(out[j]) * np.linalg.norm(towards)
        assert out[j] @ towards > 0
    got = platen_energy(x, y_top, nodes, weights, np.zeros((nc, 2)), platen, springs)
    want = naive.platen_energy(x, y_top, nodes, weights, platen, springs)
    for i, name in enumerate(("energy", "deepest", "half_top", "half_bottom")):
        assert_matches(f"jaws(mu={mu:g}).{name}", got[i], want[i])


def test_jaw_friction_slides_a_node_along_the_arc_at_mu_times_the_normal_force():
    """A node held 1 um deep in the top jaw, 20 degrees off its axis, moved along the arc:
    the tangential force grows with the spring ``kt w`` and stays at ``mu f_n`` once it
    slides; the dissipation is ``mu f_n`` times the slip beyond the elastic part; the
    top platen's force is the vertical part of the normal and the friction forces. A node
    that moves down with the jaw does not slip."""
    radius, mu, depth, w, dt, steps = 1e-3, 0.4, 1e-6, 2e-5, 1e-8, 400
    platen = _jaw_platen(radius, mu, speed=0.0)
    kp = platen[PLATEN["kp"]]
    y_top = 2 * radius
    centre = np.array([0.0, y_top - 1.5 * radius])
    arm = 1.5 * radius + depth
    nodes = np.zeros(1, dtype=np.int64)
    springs = np.zeros((1, 2))
    work = np.zeros(1)
    out = np.zeros((1, 2))
    angle = np.deg2rad(20.0)
    # 20 nm of arc a step, 8 um in all: 20 x the elastic slip mu f_n / (kt w) = mu depth
    step = 2e-8 / arm
    previous = centre + arm * np.array([np.sin(angle), np.cos(angle)])
    fn = kp * w * depth
    slid = 0.0
    for _ in range(steps):
        angle += step
        point = centre + arm * np.array([np.sin(angle), np.cos(angle)])
        velocity = (point - previous) / dt
        top, _ = platen_contact(point[None], velocity[None], dt, y_top, nodes, np.array([w]),
                                np.zeros((1, 2)), platen, springs, work, out, 0)
        slid += arm * step
        previous = point
    inward = -np.array([np.sin(angle), np.cos(angle)])
    tangent = np.array([-inward[1], inward[0]])
    assert np.isclose(out[0] @ inward, fn, rtol=1e-9)
    # the node moved along +tangent (towards larger angles): the spring holds it back
    assert np.isclose(out[0] @ tangent, -mu * fn, rtol=1e-9)
    elastic = mu * fn / (kp * w)
    assert np.isclose(work[0], mu * fn * (slid - elastic), rtol=1e-9)
    assert np.isclose(top, -out[0, 1], rtol=1e-12)
    # moving with a jaw that descends at 0.5 m/s: no slip, the spring keeps its force
    moving = _jaw_platen(radius, mu, speed=0.5)
    before = springs.copy()
    platen_contact(point[None], np.array([[0.0, -0.5]]), dt, y_top, nodes, np.array([w]),
                   np.zeros((1, 2)), moving, springs, work, out, 0)
    assert np.array_equal(springs, before)
