"""What the kernel tests share (tests/test_kernels_*.py): the agreement asked for, the
small meshes, the kernels run element by element, and the synthetic cohesive elements
that reach every branch of the law."""

from __future__ import annotations

import math

import naive
import numpy as np
import pytest

import fdem
from fdem import SANDSTONE
from fdem.kernels.cohesive import cohesive_element
from fdem.kernels.columns import (
    PLATEN_COLUMNS,
    STATE_COLUMNS,
)
from fdem.kernels.law import initial_state
from fdem.kernels.triangle import triangle_internal_force, triangle_jacobian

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


def small_mesh() -> fdem.CohesiveMesh:
    """The 2 mm disc at 0.5 mm with a cohesive element on every internal edge."""
    return fdem.insert_cohesive(fdem.mesh_contour(disc(), SIZE))


# --- triangles and cohesive elements -------------------------------------------------------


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
