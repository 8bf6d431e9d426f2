"""What the fragment-contact tests share: two triangles, a contactor inside a target, the
windows, the pair's state and its forces, and the check of forces against central
differences of the energy."""

import math

import naive
import numpy as np
import pytest

from fdem.kernels.columns import N_PAIR, OFFSET
from fdem.kernels.fragment_contact import fragment_contact
from fdem.kernels.search import shared_copies

TRIANGLE = np.array([[0.0, 0.0], [1.0e-3, 0.1e-3], [0.3e-3, 0.9e-3]])


def barycentric(points, corners):
    """(n, 3) barycentric coordinates of points in the triangle ``corners``."""
    a, b, c = corners
    matrix = np.column_stack([b - a, c - a])
    l23 = np.linalg.solve(matrix, (points - a).T).T
    return np.column_stack([1.0 - l23.sum(axis=1), l23])


def potential(points, corners):
    """Munjiza's potential 3 min(lambda), 0 outside the triangle."""
    return 3.0 * np.maximum(barycentric(points, corners).min(axis=1), 0.0)


CONTACTOR = np.array([[0.2e-3, -0.3e-3], [0.9e-3, 0.25e-3], [0.25e-3, 0.3e-3]])


TWO = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int64)


PAIR = np.array([[0, 1]], dtype=np.int64)  # contactor 0 in target 1


APART = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int64)   # no shared corner


WINDOW = (0.1e-3, 0.4e-3)  # triangles sharing an edge


CORNER = (0.03e-3, 0.15e-3)  # triangles sharing one corner only


WINDOWS = np.array([*WINDOW, *CORNER])


def pair_state(springs=None, offset=math.inf):
    """One pair's state row: its face springs (tensions, stiffnesses) and its offset."""
    row = np.zeros((1, N_PAIR))
    if springs is not None:
        row[0, :6] = np.ravel(springs)
    row[0, OFFSET] = offset
    return row


def pair_forces(contactor, target, k, corners=APART, v=None, dt=1e-8, mu=0.0, springs=None,
                 kv=0.0, offset=math.inf):
    """Forces of the pair (contactor 0, target 1) on the six nodes (and with ``mu > 0``
    their friction forces, the pair's updated springs and the energy they dissipated);
    ``k`` the area penalty ``k_t``, ``kv`` the corner penalty ``k_v``, ``offset`` the
    pair's ``Phi_0``."""
    x = np.vstack([contactor, target])
    force = np.zeros_like(x)
    friction = np.zeros_like(x)
    v = np.zeros_like(x) if v is None else v
    state = pair_state(springs, offset)
    depth, dissipated = fragment_contact(x, PAIR, TWO, shared_copies(PAIR, TWO, corners),
                                         np.array([[k, kv], [k, kv]]), WINDOWS, force, v, dt,
                                         mu, state, friction)
    if mu > 0.0:
        return force, depth, friction, state[0, :6], dissipated
    return force, depth


def central_difference(function, x, step):
    """``d function / dx`` by central differences, shaped ``x.shape + function(x).shape``."""
    out = None
    for index in np.ndindex(x.shape):
        plus, minus = x.copy(), x.copy()
        plus[index] += step
        minus[index] -= step
        slope = (np.asarray(function(plus)) - np.asarray(function(minus))) / (2 * step)
        if out is None:
            out = np.empty(x.shape + slope.shape)
        out[index] = slope
    return out


def assert_forces_are_minus_gradient(force, energy, x, step):
    """``force == -d energy / dx`` on every coordinate, by central differences."""
    gradient = central_difference(energy, x, step)
    for index in np.ndindex(x.shape):
        assert force[index] == pytest.approx(-gradient[index], rel=1e-5,
                                             abs=1e-6 * abs(force).max())


def pair_energy(y, k, kv):
    """``k U + kv V`` of the pair (contactor ``y[:3]``, target ``y[3:]``) from tests/naive/."""
    return k * naive.overlap_energy(y[:3], y[3:]) + kv * naive.vertex_energy(y[:3], y[3:])
