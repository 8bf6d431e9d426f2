"""Every numba kernel equals its slow reference in tests/naive.py on random inputs.

The agreement asked for is ``max |kernel - naive| <= 1e-12 max |naive|`` for each output
array (each state column on its own). The inputs are small real meshes (a 2 mm disc at
0.5 mm with cohesive elements) with randomly perturbed and rotated nodes, and synthetic
cohesive elements and platen contacts built to reach every branch of the laws. A last
group checks that rigid rotations of a meshed particle produce no force.
"""

from __future__ import annotations

import math
from dataclasses import replace

import naive
import numpy as np
import pytest

import fdem
import shapes
from fdem import SANDSTONE
from fdem.kernels.account import energies
from fdem.kernels.cohesive import cohesive_element, cohesive_energy, failed_face_gaps, onset_measure
from fdem.kernels.columns import (
    CLOCK_COLUMNS,
    ENERGY_COLUMNS,
    FRAGMENT_SLIDING,
    MU_KN_TS0,
    N_PAIR,
    OFFSET,
    PLATEN_COLUMNS,
    STATE_COLUMNS,
)
from fdem.kernels.groups import (
    Assembly,
    Cohesive,
    Damping,
    FragmentContact,
    Nodes,
    Platens,
    Solid,
)
from fdem.kernels.law import initial_state, law_array
from fdem.kernels.platen import platen_contact, platen_energy
from fdem.kernels.search import shared_copies
from fdem.kernels.step import advance
from fdem.kernels.triangle import reference_gradients, triangle_internal_force, triangle_jacobian
from fdem.solver import State

RTOL = 1e-12
RADIUS = 1e-3  # a 2 mm particle
SIZE = 5e-4  # meshed at 0.5 mm
LAM = SANDSTONE.solid.lame_lambda
MU = SANDSTONE.solid.shear_modulus
LAW = SANDSTONE.cohesive
KN, KS, TN0, TS0 = LAW.kn, LAW.ks, LAW.tn0, LAW.ts0
DN0, DS0 = LAW.delta_n0, LAW.delta_s0  # pure-mode onset separations
DNF, DSF_ = LAW.delta_nf, LAW.delta_sf  # pure-mode final separations
COLUMN = {name: i for i, name in enumerate(STATE_COLUMNS)}
PLATEN = {name: i for i, name in enumerate(PLATEN_COLUMNS)}

#: Largest relative difference seen per compared quantity (printed with ``pytest -s``).
MEASURED: dict[str, float] = {}


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    if MEASURED:
        width = max(map(len, MEASURED))
        print("\nlargest relative differences kernel vs naive:")
        for name, value in sorted(MEASURED.items()):
            print(f"  {name:<{width}}  {value:.2e}")


def assert_matches(name, got, expected, rtol=RTOL):
    """``max |got - expected| <= rtol max |expected|`` (exact equality if expected is 0)."""
    got = np.asarray(got, dtype=np.float64)
    expected = np.asarray(expected, dtype=np.float64)
    assert got.shape == expected.shape, name
    assert np.all(np.isfinite(got)) and np.all(np.isfinite(expected)), name
    if not expected.size:
        return
    scale = float(np.max(np.abs(expected)))
    diff = float(np.max(np.abs(got - expected)))
    relative = diff / scale if scale > 0.0 else diff
    MEASURED[name] = max(MEASURED.get(name, 0.0), relative)
    assert diff <= rtol * scale, f"{name}: max |diff| = {diff:.3g} > {rtol:g} x {scale:.3g}"


def assert_states_match(name, got, expected):
    for column, label in enumerate(STATE_COLUMNS):
        assert_matches(f"{name}.state.{label}", got[:, column], expected[:, column])


def rotation(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def disc(radius=RADIUS, n=200):
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


def writeable(array, dtype=np.float64):
    return np.array(array, dtype=dtype, order="C", copy=True)


@pytest.fixture(scope="module")
def mesh() -> fdem.CohesiveMesh:
    return fdem.insert_cohesive(fdem.mesh_contour(disc(), SIZE))


@pytest.fixture(scope="module")
def law() -> np.ndarray:
    return law_array(LAW)


# --- triangles -------------------------------------------------------------------------------


def kernel_triangles(x, triangles, gradients, areas):
    m = len(triangles)
    out = np.full((3 * m + 2, 2), np.nan)
    energy = np.empty(m)
    jacobian = np.empty(m)
    for t in range(m):
        energy[t] = triangle_internal_force(t, x, triangles, gradients, areas, LAM, MU, out,
                                            3 * t + 1)
        jacobian[t] = triangle_jacobian(t, x, triangles, gradients)
    assert np.all(np.isnan(out[[0, -1]])), "rows outside the triangle's own were written"
    # the kernel writes the forces on the nodes, -f_int
    return -out[1:-1].reshape(m, 3, 2), energy, jacobian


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


# --- cohesive elements: helpers ----------------------------------------------------------------


def kernel_cohesive(x, side_a, side_b, weights, law, state):
    """Run the kernel on every element; return forces (k, 4, 2), new state, failed_now."""
    state = writeable(state)
    k = len(side_a)
    out = np.full((4 * k + 3, 2), np.nan)
    failed = np.zeros(k, dtype=np.int64)
    for e in range(k):
        failed[e] = cohesive_element(e, x, side_a, side_b, weights, law, state, out, 4 * e + 3)
    assert np.all(np.isnan(out[:3])), "rows outside the element's own were written"
    return out[3:].reshape(k, 4, 2), state, failed


def compare_cohesive(name, x, side_a, side_b, weights, law, state):
    before = state.copy()
    expected = naive.cohesive_element(x, side_a, side_b, weights, law, state)
    assert np.array_equal(state, before), "the naive reference mutated its input state"
    got = kernel_cohesive(x, side_a, side_b, weights, law, state)
    assert_matches(f"{name}.forces", got[0], expected[0])
    assert_states_match(name, got[1], expected[1])
    assert np.array_equal(got[2], expected[2]), f"{name}: failed_now differs"
    return expected


def quads(dn, ds):
    return (KN * max(dn, 0.0) / TN0) ** 2 + (KS * abs(ds) / TS0) ** 2


def on_ellipse(angle):
    """Onset separations ``(dn0, ds0)`` on the QUADS ellipse in direction ``angle``."""
    dn, ds = math.cos(angle), math.sin(angle)
    r = 1.0 / math.sqrt(quads(abs(dn), ds))
    return abs(dn) * r, abs(ds) * r


def damage_of(dn_max, ds_max, dn0, ds0):
    def mode(d_max, d0, d_f):
        if d0 == 0.0:  # a mode absent at onset
            return 0.0
        return min(1.0, max(0.0, d_f * (d_max - d0) / (d_max * (d_f - d0))))

    return min(1.0, math.hypot(mode(dn_max, dn0, DNF), mode(ds_max, ds0, DSF_)))


def element_nodes(pairs, angle, origin, length, exact):
    """Node positions ``a_A, b_A, a_B, b_B`` with separations ``pairs = [(dn, ds)] * 2``.

    ``exact`` puts the element on the x axis (tangent (1, 0), normal (0, -1)) with the
    node pairs symmetric about y = 0, so that a zero separation component comes out as an
    exact zero (pure-mode paths must not pick up round-off of the other mode).
    """
    if exact:
        origin = np.array([origin[0], 0.0])
        angle = 0.0
    t = np.array([math.cos(angle), math.sin(angle)]) if not exact else np.array([1.0, 0.0])
    n = np.array([t[1], -t[0]])
    nodes = np.empty((4, 2))
    for p, (dn, ds) in enumerate(pairs):
        base = origin + p * length * t if not exact else np.array([origin[0] + p * length, 0.0])
        half = 0.5 * (dn * n + ds * t) if not exact else np.array([0.5 * ds, -0.5 * dn])
        nodes[p] = base - half  # side A
        nodes[2 + p] = base + half  # side B
    return nodes


def synthetic_elements(specs, rng):
    """Elements from ``specs``: (mid dn, mid ds, exact, state overrides) each."""
    k = len(specs)
    x = np.empty((4 * k, 2))
    side_a = np.empty((k, 2), dtype=np.int64)
    side_b = np.empty((k, 2), dtype=np.int64)
    state = initial_state(k)
    lengths = rng.uniform(0.2, 1.0, k) * SIZE
    for e, (dn, ds, exact, overrides) in enumerate(specs):
        spread = rng.uniform(-0.2, 0.2, 2)  # the two pairs differ, the mean is (dn, ds)
        pairs = [(dn * (1.0 + spread[0]), ds * (1.0 + spread[1])),
                 (dn * (1.0 - spread[0]), ds * (1.0 - spread[1]))]
        x[4 * e:4 * e + 4] = element_nodes(pairs, rng.uniform(-np.pi, np.pi),
                                           rng.uniform(-2e-3, 2e-3, 2), lengths[e], exact)
        # node order in x: a_A, b_A, a_B, b_B
        side_a[e] = [4 * e, 4 * e + 1]
        side_b[e] = [4 * e + 2, 4 * e + 3]
        for column, value in overrides.items():
            state[e, COLUMN[column]] = value
    return x, side_a, side_b, 0.5 * lengths, state


def softened(dn0, ds0, dn_max, ds_max, **extra):
    """State of an initiated element that has reached ``dn_max, ds_max``."""
    damage = damage_of(dn_max, ds_max, dn0, ds0)
    state = {"onset": 1.0, "dn0": dn0, "ds0": ds0, "dn_max": dn_max, "ds_max": ds_max,
             "damage": damage, "G_I": 0.3 * LAW.GIc * damage, "G_II": 0.2 * LAW.GIIc * damage,
             "Y_I": 0.5 * KN * dn_max ** 2, "Y_II": 0.5 * KS * ds_max ** 2,
             "slip_a": 0.0, "slip_b": 0.0, "W_f": 0.0}
    state.update(extra)
    return state


def failed_state(slip=0.0):
    return {"onset": 1.0, "dn0": 0.4 * DN0, "ds0": 0.7 * DS0, "dn_max": 30 * DN0,
            "ds_max": 2 * DS0, "damage": 1.0, "G_I": 0.9 * LAW.GIc, "G_II": 0.4 * LAW.GIIc,
            "Y_I": 1.0, "Y_II": 2.0, "failed": 1.0, "slip_a": slip, "slip_b": slip,
            "W_f": 1e-9}


MIX = on_ellipse(0.6)  # a mixed-mode onset point (dn0, ds0)

#: name -> (mid dn, mid ds, exact axis-aligned geometry, state overrides, expected branch)
CASES = {
    "elastic_mixed": (0.7 * MIX[0], -0.7 * MIX[1], False, {}, "elastic"),
    "elastic_shear_in_compression": (-3.0 * DN0, 0.5 * DS0, False, {}, "elastic"),
    "just_below_onset": (0.9995 * MIX[0], 0.9995 * MIX[1], False, {}, "elastic"),
    "just_above_onset": (1.0005 * MIX[0], -1.0005 * MIX[1], False, {}, "initiating"),
    "initiating_mode_I": (1.3 * DN0, 0.0, True, {}, "initiating"),
    "initiating_mode_II": (0.0, -1.4 * DS0, True, {}, "initiating"),
    "initiating_mixed": (1.2 * MIX[0], 1.2 * MIX[1], False, {}, "initiating"),
    "initiating_shear_in_compression": (-2.0 * DN0, 1.1 * DS0, False, {}, "initiating"),
    "initiating_beyond_final": (1.5 * DNF, 0.0, True, {}, "failing"),
    "softening_mixed": (1.8 * MIX[0], 1.8 * MIX[1], False,
                        softened(MIX[0], MIX[1], 1.5 * MIX[0], 1.5 * MIX[1]), "softening"),
    "softening_mode_I": (6.0 * DN0, 0.0, True, softened(DN0, 0.0, 4.0 * DN0, 0.0),
                         "softening"),
    "softening_mode_II": (0.0, 4.0 * DS0, True, softened(0.0, DS0, 0.0, 3.0 * DS0),
                          "softening"),
    "softening_shear_only_of_mixed": (0.5 * MIX[0], -1.8 * MIX[1], False,
                                      softened(MIX[0], MIX[1], 1.5 * MIX[0], 1.5 * MIX[1]),
                                      "softening"),
    "unloading_mixed": (1.2 * MIX[0], 1.5 * MIX[1], False,
                        softened(MIX[0], MIX[1], 1.8 * MIX[0], 1.8 * MIX[1]), "unloading"),
    # a damage above what the history gives (not reachable, but D must never decrease)
    "irreversible_against_history": (1.6 * MIX[0], 1.6 * MIX[1], False,
                                     softened(MIX[0], MIX[1], 1.5 * MIX[0], 1.5 * MIX[1],
                                              damage=0.9), "unloading"),
    "unloading_mode_I": (3.0 * DN0, 0.0, True, softened(DN0, 0.0, 8.0 * DN0, 0.0),
                         "unloading"),
    "compression_after_softening": (-2.0 * DN0, 0.5 * MIX[1], False,
                                    softened(MIX[0], MIX[1], 1.8 * MIX[0], 1.8 * MIX[1]),
                                    "unloading"),
    "initiating_mode_I_roundoff_shear": (1.3 * DN0, 1e-11 * DS0, False, {}, "initiating"),
    # onset shear component 5e-10 and 2e-9 of DS0: absent and present (threshold 1e-9)
    "initiating_mode_I_absent_shear": (1.3 * DN0, 6.5e-10 * DS0, False, {}, "initiating"),
    "initiating_mode_I_present_shear": (1.3 * DN0, -2.6e-9 * DS0, False, {}, "initiating"),
    "initiating_mode_I_small_shear": (1.3 * DN0, 1e-6 * DS0, False, {}, "initiating"),
    "initiating_mode_II_absent_opening": (6.5e-10 * DN0, 1.3 * DS0, False, {}, "initiating"),
    "initiating_mode_II_present_opening": (2.6e-9 * DN0, -1.3 * DS0, False, {},
                                           "initiating"),
    "mode_I_onset_then_shear_unloading": (3.0 * DN0, 0.3 * DS0, False,
                                          softened(DN0, 0.0, 4.0 * DN0, 0.0), "unloading"),
    "mode_I_onset_then_shear_reloading": (6.0 * DN0, -0.5 * DS0, False,
                                          softened(DN0, 0.0, 4.0 * DN0, 0.0), "softening"),
    "tiny_shear_onset_then_shear": (3.0 * DN0, 0.3 * DS0, False,
                                    softened(DN0, 1e-6 * DS0, 4.0 * DN0, 1e-6 * DS0),
                                    "failing"),
    "near_failure_by_energy": (1.8 * MIX[0], 1.8 * MIX[1], False,
                               softened(MIX[0], MIX[1], 1.5 * MIX[0], 1.5 * MIX[1],
                                        G_I=0.995 * LAW.GIc, G_II=0.001 * LAW.GIIc),
                               "failing"),
    "near_failure_unloading": (1.2 * MIX[0], 1.2 * MIX[1], False,
                               softened(MIX[0], MIX[1], 1.8 * MIX[0], 1.8 * MIX[1],
                                        G_I=0.999 * LAW.GIc, G_II=0.0005 * LAW.GIIc),
                               "unloading"),
    "near_failure_by_damage": (1.1 * DNF, 0.0, True, softened(DN0, 0.0, 0.9 * DNF, 0.0),
                               "failing"),
    "failed_open": (5.0 * DN0, 3.0 * DS0, False, failed_state(), "failed"),
    "failed_closed": (-2.0 * DN0, -3.0 * DS0, False, failed_state(), "failed"),
    # with friction: within the Coulomb cone (no slip), beyond it, and open with a slip
    "failed_closed_sticking": (-2.0 * DN0, 0.05 * DS0, False, failed_state(0.1 * DS0),
                               "failed"),
    "failed_open_after_slip": (3.0 * DN0, 1.0 * DS0, False, failed_state(0.5 * DS0),
                               "failed"),
}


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


# --- the explicit driver and the energy account ---------------------------------------------


@pytest.fixture(scope="module")
def square() -> fdem.CohesiveMesh:
    side = 2.0 * RADIUS
    corners = np.array([[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]) - RADIUS
    return fdem.insert_cohesive(fdem.mesh_contour(corners, SIZE))


@pytest.fixture(scope="module")
def system(square):
    """Every argument of ``advance`` for a perturbed, damped, frictional cohesive square.

    Some dofs fixed, both platens penetrating, friction springs near their caps, one
    element about to fail by energy, one softened, one failed.
    """
    rng = np.random.default_rng(71)
    scene = fdem.compression_scene(square, mesh_size=SIZE, platens=fdem.Platens(friction=0.3),
                                   loading=fdem.Loading(speed=0.1),
                                   contact=fdem.FragmentContact(friction=0.4),
                                   damping=fdem.Damping(ratio=0.05))
    s = State(scene)
    n = scene.n_nodes
    centre = s.x.mean(axis=0)
    x = centre + (s.x - centre) @ rotation(0.5 * np.pi + 1e-4).T
    x += rng.uniform(-1.0, 1.0, x.shape) * 1e-3 * 2 * RADIUS
    free = np.ones((n, 2))
    free[rng.choice(n, 12, replace=False), rng.integers(0, 2, 12)] = 0.0
    v = rng.normal(0.0, 0.05, (n, 2)) * free
    a = rng.normal(0.0, 1e6, (n, 2)) * free
    platen = s.platen.copy()
    time = 1e-7
    # both platens inside the contact nodes (which the rotation moved): four or more
    # penetrate each
    heights = np.sort(x[s.contact_nodes, 1])
    y_top = heights[-4] - 4e-6
    platen[PLATEN["y_bottom"]] = heights[3] + 4e-6
    platen[PLATEN["y_top0"]] = y_top + platen[PLATEN["speed"]] * time
    clock = np.array([dict(time=time, external_work=1e-4, force_top=2e3, force_bottom=1.9e3,
                           y_top=y_top, fragment_created=0.0, fragment_depth=0.0,
                           fragment_sliding=0.0, impulse_top=3e-4, impulse_bottom=2e-4)[name]
                      for name in CLOCK_COLUMNS])
    nodes, w = s.contact_nodes, s.contact_weights
    depth = np.column_stack([platen[PLATEN["y_bottom"]] - x[nodes, 1], x[nodes, 1] - y_top])
    cap = platen[PLATEN["mu"]] * platen[PLATEN["kp"]] * w[:, None] * np.maximum(depth, 2e-7)
    friction_state = rng.uniform(-1.1, 1.1, cap.shape) * cap
    # the springs of penetrating nodes beyond their caps, so that friction slips
    inside = depth > 0.0
    friction_state[inside] = 1.05 * np.copysign(cap, friction_state)[inside]
    state = initial_state(scene.n_cohesive)
    state[0] = [softened(1e-9, 1e-9, 1e-9, 1e-9, G_I=0.9999 * LAW.GIc)[c]
                if c != "failed" else 0.0 for c in STATE_COLUMNS]
    state[1] = [softened(MIX[0], MIX[1], 2 * MIX[0], 2 * MIX[1]).get(c, 0.0)
                for c in STATE_COLUMNS]
    state[2] = [failed_state()[c] for c in STATE_COLUMNS]
    # more failed elements, with slips that leave some of their pairs inside the Coulomb
    # cone (friction between fragments) and push others beyond it
    for k in range(3, 15):
        state[k] = [failed_state(rng.uniform(-2.0, 2.0) * 1e-3 * 2 * RADIUS)[c]
                    for c in STATE_COLUMNS]
    return {
        "dt": scene.time_step.dt, "clock": clock, "x": x, "v": v, "a": a,
        "mass": writeable(scene.masses), "free": free, "triangles": s.triangles,
        "gradients": writeable(scene.gradients), "areas": writeable(scene.areas),
        "lam": LAM, "mu": MU, "side_a": s.side_a, "side_b": s.side_b, "weights": s.weights,
        "law": s.law, "state": state, "contact_nodes": nodes, "contact_weights": w,
        "contact_offsets": np.zeros((len(nodes), 2)), "platen": platen,
        "friction_state": friction_state,
        "friction_work": rng.uniform(0.0, 1e-9, len(nodes)), "alpha": scene.damping_coefficient,
        "tau": 0.0, "reference": v + rng.normal(0.0, 1e-3, (n, 2)),
        "damping_force": rng.normal(0.0, 1.0, (n, 2)) * scene.damping_coefficient
        * writeable(scene.masses)[:, None] * 0.05,
        "damping_work": rng.uniform(0.0, 1e-9, n), "slot_table": s.table,
        "buffer": s.buffer,
    }


def NO_FRAGMENT_CONTACT(n):
    """The fragment-contact group of ``advance`` for a scene without free faces."""
    return FragmentContact(False, np.zeros((0, 2), dtype=np.int64),
                           np.zeros((0, 3), dtype=np.int64), np.zeros((0, 2)),
                           np.zeros((n, 2)), np.zeros(0, dtype=np.int64), np.zeros((0, 2)), 1.0,
                           np.zeros((0, N_PAIR)), np.zeros((n, 2)))


def kernel_groups(arrays, contact):
    """The named groups of ``advance`` and ``energies`` from a system's arrays."""
    return (Nodes(arrays["x"], arrays["v"], arrays["a"], arrays["mass"],
                  arrays["free"] / arrays["mass"][:, None]),
            Solid(arrays["triangles"], arrays["gradients"], arrays["areas"], arrays["lam"],
                  arrays["mu"]),
            Cohesive(arrays["side_a"], arrays["side_b"], arrays["weights"], arrays["law"],
                     arrays["state"]),
            Platens(arrays["contact_nodes"], arrays["contact_weights"],
                    arrays["contact_offsets"], arrays["platen"], arrays["friction_state"],
                    arrays["friction_work"]),
            Damping(arrays["alpha"], arrays["tau"], arrays["reference"],
                    arrays["damping_force"], arrays["damping_work"]),
            Assembly(arrays["slot_table"], arrays["buffer"]), contact)


NAIVE_STEP_ARGS = ("dt", "clock", "x", "v", "a", "mass", "free", "triangles", "gradients",
                   "areas", "lam", "mu", "side_a", "side_b", "weights", "law", "state",
                   "contact_nodes", "contact_weights", "platen", "friction_state",
                   "friction_work", "alpha", "tau", "reference", "damping_force",
                   "damping_work")
MUTATED = ("clock", "x", "v", "a", "state", "friction_state", "friction_work", "reference",
           "damping_force", "damping_work")


def run_kernel(system, n_steps, stop_on_failure=False):
    arrays = {name: writeable(value) if isinstance(value, np.ndarray)
              and value.dtype == np.float64 else value for name, value in system.items()}
    # advance points the table's rows of the elements that fail
    arrays["slot_table"] = np.copy(system["slot_table"])
    status, done = advance(n_steps, arrays["dt"], arrays["clock"],
                           *kernel_groups(arrays, NO_FRAGMENT_CONTACT(len(arrays["x"]))),
                           stop_on_failure)
    return status, done, {name: arrays[name] for name in MUTATED}


def run_naive(system, n_steps, stop_on_failure=False):
    current = dict(system)
    done = 0
    failed = 0
    for _ in range(n_steps):
        result = naive.advance_one_step(*(current[name] for name in NAIVE_STEP_ARGS))
        failed_now = result.pop("n_failed")
        failed += failed_now
        current.update(result)
        done += 1
        if stop_on_failure and failed_now > 0:
            break
    return done, failed, {name: current[name] for name in MUTATED}


def compare_systems(name, got, expected):
    for label in MUTATED:
        if label == "state":
            assert_states_match(name, got[label], expected[label])
        elif label == "clock":
            for i, column in enumerate(CLOCK_COLUMNS):
                assert_matches(f"{name}.clock.{column}", got[label][i], expected[label][i])
        else:
            assert_matches(f"{name}.{label}", got[label], expected[label])


@pytest.mark.parametrize("n_steps", [1, 5])
@pytest.mark.parametrize("tau", [0.0, 3e-6])
def test_advance_matches_naive_steps(system, n_steps, tau):
    system = {**system, "tau": tau}
    before = {name: np.copy(value) for name, value in system.items()}
    status, done, got = run_kernel(system, n_steps)
    done_naive, failed, expected = run_naive(system, n_steps)
    for name, value in system.items():
        assert np.array_equal(value, before[name]), f"{name} of the fixture was modified"
    assert (status, done) == (0, n_steps) and done_naive == n_steps
    compare_systems(f"advance(N={n_steps})", got, expected)
    # the steps exercised what they should
    assert failed >= 1 and np.all(got["v"][system["free"] == 0.0] == 0.0)
    assert np.all(expected["friction_work"] >= system["friction_work"])
    assert np.any(expected["friction_work"] > system["friction_work"])
    clock = dict(zip(CLOCK_COLUMNS, expected["clock"], strict=True))
    assert clock["force_top"] > 0.0 and clock["force_bottom"] > 0.0


def test_advance_matches_naive_steps_with_shear_friction(system):
    """The block path's linear pass picks the elements for the full law by the QUADS
    measure: with the Mohr-Coulomb shear strength it must pick every element the
    reference starts (the perturbed square has elements sliding in compression)."""
    law = system["law"].copy()
    assert law[MU_KN_TS0] == 0.0
    law[MU_KN_TS0] = 0.6 * LAW.kn / LAW.ts0
    status, done, got = run_kernel({**system, "law": law}, 5)
    done_naive, failed, expected = run_naive({**system, "law": law}, 5)
    assert (status, done) == (0, 5) and done_naive == 5
    compare_systems("advance(shear_friction)", got, expected)
    # friction held some of the onsets of the plain law back
    plain = run_naive(system, 5)[2]
    assert np.sum(expected["state"][:, 0]) < np.sum(plain["state"][:, 0])


def renumbered(mesh: fdem.CohesiveMesh, order: np.ndarray) -> fdem.CohesiveMesh:
    """``mesh`` with node ``i`` renamed ``order[i]``."""
    points = np.empty_like(mesh.points)
    points[order] = mesh.points
    original = np.empty_like(mesh.original_node)
    original[order] = mesh.original_node
    return replace(mesh, points=points, triangles=order[mesh.triangles],
                   original_node=original, cohesive_side_a=order[mesh.cohesive_side_a],
                   cohesive_side_b=order[mesh.cohesive_side_b],
                   boundary_nodes=order[mesh.boundary_nodes])


def test_advance_does_not_depend_on_the_node_numbering(square):
    """The corner-major mesh of insert_cohesive runs through the in-place path; the same
    mesh numbered triangle by triangle (3 t + a) runs through the gathered one."""
    m = square.n_triangles
    corner, triangle = np.divmod(np.arange(square.n_nodes), m)
    order = 3 * triangle + corner
    states = []
    for mesh in (square, renumbered(square, order)):
        scene = fdem.compression_scene(mesh, mesh_size=SIZE, platens=fdem.Platens(friction=0.3),
                                       loading=fdem.Loading(speed=0.1))
        state = State(scene)
        status, done = state.advance(scene, 50_000, scene.time_step.dt, True)
        assert status == 1  # ran to its first failed element
        states.append(state)
    corner_major, by_triangle = states
    assert done > 100
    assert_matches("x", by_triangle.x[order], corner_major.x)
    assert_matches("v", by_triangle.v[order], corner_major.v)
    assert np.array_equal(by_triangle.state, corner_major.state)


def test_advance_stops_after_the_failing_step_like_naive(system):
    status, done, got = run_kernel(system, 5, stop_on_failure=True)
    done_naive, failed, expected = run_naive(system, 5, stop_on_failure=True)
    assert (status, done) == (1, done_naive) and failed >= 1
    compare_systems("advance(stop_on_failure)", got, expected)


def test_energies_match_naive_in_every_column(system):
    _, _, after = run_kernel(system, 3)
    args = dict(system, **after)
    names = ("x", "v", "a", "dt", "mass", "triangles", "gradients", "areas", "lam", "mu", "side_a",
             "side_b", "weights", "law", "state", "contact_nodes", "contact_weights",
             "contact_offsets", "platen",
             "friction_state", "friction_work", "damping_work")
    clock = np.array(after["clock"])
    y_top = after["clock"][CLOCK_COLUMNS.index("y_top")]
    # two neighbouring triangles overlap after the random perturbation of the system
    overlapping = [(c, t) for c in range(len(args["triangles"])) for t in range(c)
                   if naive.overlap_energy(args["x"][args["triangles"][c]],
                                           args["x"][args["triangles"][t]]) > 0]
    pairs = np.array(overlapping[:4], dtype=np.int64).reshape(-1, 2)
    # (k_t, k_v) per triangle
    stiffness = np.full((len(args["triangles"]), 2), 1e9)
    # corners as if no two triangles shared one (the handover weight is tested elsewhere)
    corners = np.arange(3 * len(args["triangles"])).reshape(-1, 3)
    # tangential springs on the pairs' faces, one of them unloaded (stiffness 0), and no
    # offsets
    springs = np.zeros((len(pairs), N_PAIR))
    springs[:, :3] = 1e3
    springs[:, 3:6] = 1e11
    springs[0, 4] = 0.0
    springs[:, OFFSET] = np.inf
    copies = shared_copies(pairs, args["triangles"], corners)
    clock[FRAGMENT_SLIDING] = 2e-9
    contact = NO_FRAGMENT_CONTACT(len(args["x"]))._replace(
        pairs=pairs, copies=copies, stiffness=stiffness, state=springs)
    nodes, solid, cohesive, platens, damping, _, contact = kernel_groups(
        {**args, "slot_table": None, "buffer": None}, contact)
    got = energies(nodes, args["dt"], solid, cohesive, platens, damping, contact, clock)
    expected = naive.energies(*(args[name] for name in names), y_top, pairs, corners,
                              stiffness, springs, 2e-9)
    assert len(got) == len(ENERGY_COLUMNS)
    for i, column in enumerate(ENERGY_COLUMNS):
        assert expected[i] != 0.0, f"{column} is zero: the case does not exercise it"
        # the overlaps are slivers about 1e-3 of a triangle wide: clipping them loses about
        # three digits to cancellation in either implementation
        rtol = 1e3 * RTOL if column == "fragment_contact" else RTOL
        assert_matches(f"energies.{column}", got[i], expected[i], rtol)


# --- rigid rotation of a meshed particle -----------------------------------------------------


@pytest.fixture(scope="module")
def particle():
    """A rough Fourier particle of 2 mm area-equivalent diameter, meshed at 0.5 mm."""
    contour = shapes.synthesize(shapes.amplitudes_from_controls(0.15, 0.06, 0.05), 7, 512,
                                area=np.pi * RADIUS ** 2)
    return fdem.insert_cohesive(fdem.mesh_contour(contour, SIZE))


def nodal_forces(x, mesh, law, gradients, areas, state=None):
    """(n, 2) assembled triangle (resisting) forces and cohesive forces, from the kernels."""
    triangles = writeable(mesh.triangles, np.int64)
    side_a = writeable(mesh.cohesive_side_a, np.int64)
    side_b = writeable(mesh.cohesive_side_b, np.int64)
    weights = 0.5 * writeable(mesh.cohesive_lengths)
    per_triangle = kernel_triangles(x, triangles, gradients, areas)[0]
    solid = np.zeros_like(x)
    np.add.at(solid, triangles, per_triangle)
    state = initial_state(mesh.n_cohesive) if state is None else state
    per_element, new_state, _ = kernel_cohesive(x, side_a, side_b, weights, law, state)
    cohesive = np.zeros_like(x)
    np.add.at(cohesive, np.column_stack([side_a, side_b]), per_element)
    return solid, cohesive, new_state


def centroid(mesh, areas):
    return (areas[:, None] * mesh.points[mesh.triangles].mean(axis=1)).sum(0) / areas.sum()


def test_rigid_rotation_by_90_degrees_gives_no_force(particle, law):
    areas, gradients = reference_gradients(particle.points, particle.triangles)
    reference = writeable(particle.points)
    centre = centroid(particle, areas)
    strained = reference.copy()
    strained[:, 0] = centre[0] + 1.001 * (reference[:, 0] - centre[0])  # 0.1 % uniaxial
    # (the strain moves both nodes of a pair alike, so only the triangles carry force)
    scale = np.abs(nodal_forces(strained, particle, law, gradients, areas)[0]).max()
    assert scale > 0.0
    worst = 0.0
    for step in range(1, 91):
        x = centre + (reference - centre) @ rotation(0.5 * np.pi * step / 90).T
        solid, cohesive, state = nodal_forces(x, particle, law, gradients, areas)
        worst = max(worst, np.abs(solid).max() / scale, np.abs(cohesive).max() / scale)
        assert np.abs(solid).max() <= 1e-9 * scale, step
        assert np.abs(cohesive).max() <= 1e-9 * scale, step
        assert np.all(state == 0.0), step
    MEASURED["rotation.force_over_0.1%_strain_force"] = worst


def test_rotated_deformed_particle_gives_rotated_forces(particle, law):
    """Co-rotation: forces of a rigidly rotated deformed state are the rotated forces."""
    rng = np.random.default_rng(81)
    areas, gradients = reference_gradients(particle.points, particle.triangles)
    centre = centroid(particle, areas)
    deformed = writeable(particle.points)
    deformed += rng.uniform(-1.0, 1.0, deformed.shape) * 5e-4 * 2 * RADIUS
    solid, cohesive, state = nodal_forces(deformed, particle, law, gradients, areas)
    assert np.any(state[:, COLUMN["onset"]] == 1.0) and np.any(state[:, COLUMN["onset"]] == 0)
    for angle in (0.3, 1.0, 0.5 * np.pi, 2.0, np.pi - 1e-3, -2.5):
        turn = rotation(angle)
        x = centre + (deformed - centre) @ turn.T
        rotated = nodal_forces(x, particle, law, gradients, areas)
        name = "corotation"
        assert_matches(f"{name}.solid", rotated[0], solid @ turn.T, rtol=1e-9)
        assert_matches(f"{name}.cohesive", rotated[1], cohesive @ turn.T, rtol=1e-9)
        for column, label in enumerate(STATE_COLUMNS):
            assert_matches(f"{name}.state.{label}", rotated[2][:, column], state[:, column],
                           rtol=1e-9)
