"""The triangle and cohesive kernels equal their slow references in tests/naive/ on
random inputs: ``max |kernel - naive| <= 1e-12 max |naive|`` for each output array, on
small perturbed and rotated meshes and on synthetic elements that reach every branch of
the law (tests/kernel_support.py)."""

from __future__ import annotations

import math
from dataclasses import replace

import naive
import numpy as np
import pytest
from kernel_support import (  # _report: the largest differences, printed with -s
    CASES,
    COLUMN,
    DN0,
    DNF,
    DS0,
    DSF_,
    KN,
    KS,
    LAM,
    LAW,
    MU,
    RADIUS,
    SIZE,
    _report,  # noqa: F401
    assert_matches,
    assert_states_match,
    compare_cohesive,
    damage_of,
    element_nodes,
    kernel_cohesive,
    kernel_triangles,
    quads,
    rotation,
    small_mesh,
    synthetic_elements,
    writeable,
)

import fdem
from fdem.kernels.cohesive import cohesive_energy, failed_face_gaps, onset_measure
from fdem.kernels.columns import (
    STATE_COLUMNS,
)
from fdem.kernels.law import initial_state, law_array
from fdem.kernels.triangle import reference_gradients


@pytest.fixture(scope="module")
def mesh() -> fdem.CohesiveMesh:
    return small_mesh()


# --- triangles -------------------------------------------------------------------------------


def test_naive_polar_decomposition_is_the_polar_decomposition():
    from scipy.linalg import polar

    rng = np.random.default_rng(11)
    for _ in range(50):
        f = rotation(rng.uniform(-np.pi, np.pi)) @ (np.eye(2) + rng.uniform(-0.3, 0.3, (2, 2)))
        r, u = naive.polar_decomposition(f.tolist())
        r_ref, u_ref = polar(f, side="right")
        assert np.allclose(r, r_ref, rtol=0, atol=1e-14)
        assert np.allclose(u, u_ref, rtol=0, atol=1e-14)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_triangle_internal_force_matches_naive(mesh, seed):
    rng = np.random.default_rng(seed)
    triangles = writeable(mesh.triangles, np.int64)
    areas, gradients = reference_gradients(mesh.points, triangles)
    x = writeable(mesh.points)
    m = len(triangles)
    # perturb by up to 1e-3 of the particle size; a few triangles strained by up to ~10 %
    x += rng.uniform(-1.0, 1.0, x.shape) * 1e-3 * 2.0 * RADIUS
    for t in rng.choice(m, 5, replace=False):
        x[triangles[t]] += rng.uniform(-1.0, 1.0, (3, 2)) * 0.05 * SIZE
    # rotate most triangles rigidly by large angles, including across the atan2 cut at pi
    angles = rng.uniform(-np.pi, np.pi, m)
    angles[:6] = [np.pi - 1e-9, -np.pi + 1e-9, np.pi, 0.5 * np.pi, -0.5 * np.pi, 0.0]
    for t in range(m - 5):
        corners = x[triangles[t]]
        centre = corners.mean(axis=0)
        x[triangles[t]] = centre + (corners - centre) @ rotation(angles[t]).T
    forces, energy, jacobian = kernel_triangles(x, triangles, gradients, areas)
    expected_forces, expected_energy = naive.triangle_internal_force(x, triangles, gradients,
                                                                    areas, LAM, MU)
    assert_matches("triangle.forces", forces, expected_forces)
    assert_matches("triangle.energy", energy, expected_energy)
    assert_matches("triangle.jacobian", jacobian,
                   naive.triangle_jacobian(x, triangles, gradients))


# --- cohesive elements: tests ------------------------------------------------------------------


@pytest.mark.parametrize("power", [2.0, 1.0, 3.0])
def test_cohesive_element_matches_naive_in_every_branch(power):
    rng = np.random.default_rng(int(power * 10))
    law = law_array(replace(LAW, power=power))
    specs = [case[:4] for case in CASES.values()]
    x, side_a, side_b, weights, state = synthetic_elements(specs, rng)
    forces, new, failed = compare_cohesive(f"cohesive.branches(p={power:g})", x, side_a,
                                           side_b, weights, law, state)
    # each case really exercises its branch (checks the reference as much as the inputs)
    for e, (name, case) in enumerate(CASES.items()):
        dn, ds, _, _, branch = case
        old = dict(zip(STATE_COLUMNS, state[e], strict=True))
        now = dict(zip(STATE_COLUMNS, new[e], strict=True))
        if branch == "elastic":
            assert now["onset"] == 0.0 and now["damage"] == 0.0, name
        if branch in ("initiating", "failing") and old["onset"] == 0.0:
            assert now["onset"] == 1.0, name
            assert quads(now["dn0"], now["ds0"]) == pytest.approx(1.0, abs=1e-12), name
        if branch == "initiating":
            assert 0.0 < now["damage"] < 1.0 and not failed[e], name
            # a component below 1e-9 of its pure-mode onset separation is an absent mode
            assert (now["ds0"] == 0.0) == (abs(ds) < 1e-9 * DS0), name
            assert (now["dn0"] == 0.0) == (dn < 1e-9 * DN0), name
        if branch == "softening":
            assert old["damage"] < now["damage"] < 1.0 and not failed[e], name
        if branch == "unloading":
            assert now["damage"] == old["damage"] and not failed[e], name
            assert now["G_I"] == old["G_I"] and now["G_II"] == old["G_II"], name
        if branch == "failing":
            assert failed[e] == 1 and now["failed"] == 1.0 and now["damage"] == 1.0, name
        if name == "near_failure_by_energy":  # failed by eq 11 with D < 1
            pairs = naive.cohesive_frame(x, side_a, side_b, e)[2]
            mid = [0.5 * (pairs[0][i] + pairs[1][i]) for i in range(2)]
            assert damage_of(mid[0], abs(mid[1]), old["dn0"], old["ds0"]) < 0.9
        if branch == "failed":
            assert failed[e] == 0 and np.array_equal(new[e], state[e]), name
        if branch in ("failing", "failed"):
            _, normal, pairs = naive.cohesive_frame(x, side_a, side_b, e)
            slip = max(abs(p[1]) for p in pairs) / (2.0 * weights[e])
            for p, (dn_p, _) in enumerate(pairs):
                # only the compression penalty is left, along the normal; the rotation of
                # the frame moves a fraction ~ slip / L of it between the pairs
                f = forces[e, p]
                assert abs(f[0] * normal[1] - f[1] * normal[0]) <= 1e-12 * np.linalg.norm(f)
                assert np.linalg.norm(f) == pytest.approx(
                    weights[e] * KN * max(-dn_p, 0.0), rel=2 * slip, abs=1e-300), name
        if name.startswith("compression"):
            assert dn < 0.0


def test_the_failed_face_overlap_is_read_where_the_faces_face_each_other():
    """A failed element of 1 mm faces: with face B 0.1 mm into face A its overlap is 0.1
    mm; opened like a hinge by 150 degrees about pair b (whose copies are 0.135 mm apart)
    the midline has shrunk to 0.26 of its length, the guard is below 1, and the turned
    frame reads no overlap (fragment contact between the two triangles is on there and
    measures its own)."""
    L0, reach = 1e-3, 0.2e-3
    side_a = np.array([[0, 1]], dtype=np.int32)
    side_b = np.array([[2, 3]], dtype=np.int32)
    weights = np.array([0.5 * L0])
    state = initial_state(1)
    state[0, STATE_COLUMNS.index("failed")] = 1.0
    face_a = np.array([[0.0, 0.0], [L0, 0.0]])
    facing = np.vstack([face_a, face_a + [0.0, 1e-4]])
    overlap, slip = failed_face_gaps(facing, side_a, side_b, weights, state, reach)
    assert overlap == pytest.approx(1e-4, rel=1e-12) and slip == 0.0
    hinge_b = face_a[1] + [0.0, 1.35e-4]
    angle = np.radians(150.0)
    hinge = np.vstack([face_a, hinge_b + L0 * np.array([np.cos(angle), -np.sin(angle)])
                       * [-1.0, 1.0], hinge_b])
    midline = 0.5 * ((hinge[1] - hinge[0]) + (hinge[3] - hinge[2]))
    assert 0.25 < np.hypot(*midline) / L0 < 0.3
    assert failed_face_gaps(hinge, side_a, side_b, weights, state, reach)[0] == 0.0


def test_failed_elements_with_friction_match_naive():
    """Friction between the faces of failed elements (mu = 0.5): a closed pair inside the
    Coulomb cone keeps its slip and carries ks (ds - p) along the face; one beyond it slips
    back onto the cone, its tangential force mu times its normal force, and dissipates the
    cap times its slip increment; an open pair slides freely."""
    mu = 0.5
    law = law_array(LAW, friction=mu)
    names = ("failed_closed", "failed_closed_sticking", "failed_open_after_slip")
    specs = [CASES[name][:4] for name in names]
    x, side_a, side_b, weights, state = synthetic_elements(specs, np.random.default_rng(5))
    forces, new, failed = compare_cohesive("cohesive.friction", x, side_a, side_b, weights,
                                           law, state)
    assert not failed.any()
    for e, name in enumerate(names):
        old = dict(zip(STATE_COLUMNS, state[e], strict=True))
        now = dict(zip(STATE_COLUMNS, new[e], strict=True))
        tangent, normal, pairs = naive.cohesive_frame(x, side_a, side_b, e)
        slip_fraction = max(abs(p[1]) for p in pairs) / (2.0 * weights[e])
        for p, (dn_p, ds_p) in enumerate(pairs):
            f = forces[e, p]
            along = abs(f @ tangent)
            across = abs(f @ normal)
            slip = now[("slip_a", "slip_b")[p]]
            if name == "failed_closed_sticking":
                assert slip == old[("slip_a", "slip_b")[p]]
                assert along == pytest.approx(weights[e] * KS * abs(ds_p - slip),
                                              rel=2 * slip_fraction)
                assert along < mu * across
            elif name == "failed_closed":
                # the frame's rotation moves a fraction ~ slip / L between the pairs
                assert along == pytest.approx(mu * weights[e] * KN * -dn_p,
                                              rel=2 * slip_fraction)
                assert KS * abs(ds_p - slip) == pytest.approx(mu * KN * -dn_p, rel=1e-12)
            else:
                assert dn_p > 0 and slip == ds_p and not f.any()
        # the plastic work of sliding on the cone; none while stuck or open
        if name == "failed_closed":
            work = sum(mu * KN * -dn_p * abs(new[e, COLUMN[c]] - state[e, COLUMN[c]])
                       for (dn_p, _), c in zip(pairs, ("slip_a", "slip_b"), strict=True))
            assert now["W_f"] - old["W_f"] == pytest.approx(weights[e] * work, rel=1e-12)
            assert work > 0
        else:
            assert now["W_f"] == old["W_f"]


@pytest.mark.parametrize("seed, relative", [(21, 1e-5), (22, 1e-4), (23, 1e-3), (24, 1e-2)])
def test_cohesive_element_matches_naive_on_a_perturbed_rotated_mesh(mesh, law, seed, relative):
    rng = np.random.default_rng(seed)
    side_a = writeable(mesh.cohesive_side_a, np.int64)
    side_b = writeable(mesh.cohesive_side_b, np.int64)
    weights = 0.5 * writeable(mesh.cohesive_lengths)
    x = writeable(mesh.points) + rng.uniform(-1.0, 1.0, mesh.points.shape) * relative * 2 * RADIUS
    x = x @ rotation(rng.uniform(-np.pi, np.pi)).T
    state = initial_state(mesh.n_cohesive)
    name = f"cohesive.mesh({relative:g})"
    _, state, _ = compare_cohesive(name, x, side_a, side_b, weights, law, state)
    # a second, larger perturbation from the state the first one left
    x = x + rng.uniform(-1.0, 1.0, x.shape) * relative * 2 * RADIUS
    compare_cohesive(name, x, side_a, side_b, weights, law, state)


@pytest.mark.parametrize("mu", [0.0, 0.6])
def test_cohesive_element_matches_naive_along_random_loading_paths(mu):
    """30 elements driven through 80 steps of loading, unloading, compression and rotation,
    with and without the Mohr-Coulomb ``shear_friction``.

    Kernel and reference each carry their own state; the test asserts that the paths
    reached onset, softening, unloading, compression and failure (and, with friction,
    onsets in compression).
    """
    law = law_array(replace(LAW, shear_friction=mu))
    rng = np.random.default_rng(31)
    k, steps = 30, 80
    kinds = ["I"] * 8 + ["II"] * 6 + ["mixed"] * 16
    exact = np.array([kind != "mixed" for kind in kinds])
    direction = rng.uniform(-np.pi, np.pi, k)
    direction[np.array(kinds) == "I"] = 0.0
    direction[np.array(kinds) == "II"] = 0.5 * np.pi
    scale = rng.uniform(0.3, 1.5, k) * np.where(np.array(kinds) == "II", DSF_, DNF) / 25.0
    amplitude = np.zeros(k)
    angle = rng.uniform(-np.pi, np.pi, k)
    spin = rng.uniform(-0.2, 0.2, k)
    lengths = rng.uniform(0.2, 1.0, k) * SIZE
    origins = rng.uniform(-2e-3, 2e-3, (k, 2))
    side_a = np.array([[4 * e, 4 * e + 1] for e in range(k)], dtype=np.int64)
    side_b = np.array([[4 * e + 2, 4 * e + 3] for e in range(k)], dtype=np.int64)
    weights = 0.5 * lengths
    kernel_state = initial_state(k)
    naive_state = initial_state(k)
    seen = dict.fromkeys(("onset", "softening", "unloading", "compression", "failure",
                          "compressed onset"), 0)
    for _ in range(steps):
        amplitude += scale * rng.uniform(-0.9, 1.0, k)
        angle += spin
        x = np.empty((4 * k, 2))
        for e in range(k):
            dn = amplitude[e] * math.cos(direction[e])
            ds = amplitude[e] * math.sin(direction[e])
            if exact[e]:
                dn, ds = (dn, 0.0) if kinds[e] == "I" else (0.0, ds)
            spread = rng.uniform(-0.3, 0.3, 2)
            pairs = [(dn * (1 + spread[0]), ds * (1 + spread[1])),
                     (dn * (1 - spread[0]), ds * (1 - spread[1]))]
            x[4 * e:4 * e + 4] = element_nodes(pairs, angle[e], origins[e], lengths[e],
                                               exact[e])
        old = naive_state
        forces, naive_state, failed = naive.cohesive_element(x, side_a, side_b, weights, law,
                                                             old)
        got = kernel_cohesive(x, side_a, side_b, weights, law, kernel_state)
        kernel_state = got[1]
        assert_matches("cohesive.paths.forces", got[0], forces)
        assert_states_match("cohesive.paths", kernel_state, naive_state)
        assert np.array_equal(got[2], failed)
        live = old[:, COLUMN["failed"]] == 0.0
        d_old, d_new = old[:, COLUMN["damage"]], naive_state[:, COLUMN["damage"]]
        started = (old[:, 0] == 0.0) & (naive_state[:, 0] == 1.0)
        seen["onset"] += int(np.sum(started))
        seen["compressed onset"] += int(np.sum(started & (amplitude * np.cos(direction) < 0)))
        seen["softening"] += int(np.sum(live & (d_new > d_old) & (failed == 0)))
        seen["unloading"] += int(np.sum(live & (old[:, 0] == 1.0) & (d_new == d_old)))
        seen["compression"] += int(np.sum(amplitude * np.cos(direction) < 0.0))
        seen["failure"] += int(failed.sum())
    assert all(count > 0 for count in seen.values()), seen


@pytest.mark.parametrize("mu", [0.0, 0.6])
@pytest.mark.parametrize("seed", [0, 1])
def test_onset_measure_matches_naive(mesh, seed, mu):
    """The largest QUADS measure of a randomly deformed, rotated mesh (with and without
    the Mohr-Coulomb ``shear_friction``); 1 once one element is past onset."""
    law = law_array(replace(LAW, shear_friction=mu))
    rng = np.random.default_rng(seed)
    side_a = writeable(mesh.cohesive_side_a, np.int64)
    side_b = writeable(mesh.cohesive_side_b, np.int64)
    x = writeable(mesh.points) + rng.uniform(-1.0, 1.0, mesh.points.shape) * 1e-7
    x = x @ rotation(rng.uniform(-np.pi, np.pi)).T
    state = initial_state(mesh.n_cohesive)
    got = onset_measure(x, side_a, side_b, law, state)
    assert 0.0 < got < 1.0
    assert_matches("cohesive.onset_measure", np.array([got]),
                   np.array([naive.onset_measure(x, side_a, side_b, law, state)]))
    state[rng.integers(mesh.n_cohesive), 0] = 1.0
    assert onset_measure(x, side_a, side_b, law, state) == 1.0


def test_cohesive_energy_matches_naive(law):
    rng = np.random.default_rng(41)
    specs = [case[:4] for case in CASES.values()]
    x, side_a, side_b, weights, state = synthetic_elements(specs, rng)
    got = np.array([cohesive_energy(e, x, side_a, side_b, weights, law, state)
                    for e in range(len(side_a))])
    assert_matches("cohesive.energy", got,
                   naive.cohesive_energy(x, side_a, side_b, weights, law, state))
