"""The reference triangle and cohesive element, the handover weights and the failed pair's
faded penalty, one element at a time (see the package docstring)."""

from __future__ import annotations

import math

import numpy as np

from fdem.kernels.columns import (
    FADE0,
    FADE1,
    FRICTION,
    GIC,
    GIIC,
    KN,
    KS,
    MU_KN_TS0,
    POWER,
    STATE_COLUMNS,
    TN0,
    TS0,
)


def _matmul(p, q):
    return [[sum(p[i][k] * q[k][j] for k in range(2)) for j in range(2)] for i in range(2)]


def _transpose(p):
    return [[p[j][i] for j in range(2)] for i in range(2)]


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1]


def deformation_gradient(x, triangle, gradient):
    """``F_iJ = sum_a x_a,i g_a,J`` as a nested list."""
    f = [[0.0, 0.0], [0.0, 0.0]]
    for a in range(3):
        node = int(triangle[a])
        for i in range(2):
            for j in range(2):
                f[i][j] += float(x[node][i]) * float(gradient[a][j])
    return f


def polar_decomposition(f):
    """``F = R U`` with ``U = sqrt(F^T F)`` (eigen-decomposition) and ``R = F U^-1``."""
    c = np.array(_matmul(_transpose(f), f))
    eigenvalues, vectors = np.linalg.eigh(c)
    root = np.sqrt(eigenvalues)
    u = (vectors * root) @ vectors.T
    u_inverse = (vectors / root) @ vectors.T
    r = np.array(f) @ u_inverse
    return r.tolist(), u.tolist()


def triangle_jacobian(x, triangles, gradients):
    """``det F`` of every triangle, shape (m,)."""
    result = np.empty(len(triangles))
    for t in range(len(triangles)):
        f = deformation_gradient(x, triangles[t], gradients[t])
        result[t] = f[0][0] * f[1][1] - f[0][1] * f[1][0]
    return result


def triangle_internal_force(x, triangles, gradients, areas, lam, mu):
    """Resisting nodal forces (m, 3, 2) and strain energies (m,) of co-rotational CSTs."""
    m = len(triangles)
    forces = np.zeros((m, 3, 2))
    energy = np.zeros(m)
    lam = float(lam)
    mu = float(mu)
    for t in range(m):
        g = [[float(v) for v in row] for row in gradients[t]]
        area = float(areas[t])
        f = deformation_gradient(x, triangles[t], g)
        r, u = polar_decomposition(f)
        # Biot strain, symmetric because U is
        e = [[u[i][j] - (1.0 if i == j else 0.0) for j in range(2)] for i in range(2)]
        e = [[0.5 * (e[i][j] + e[j][i]) for j in range(2)] for i in range(2)]
        trace = e[0][0] + e[1][1]
        stress = [[lam * trace * (1.0 if i == j else 0.0) + 2.0 * mu * e[i][j]
                   for j in range(2)] for i in range(2)]
        piola = _matmul(r, stress)
        for a in range(3):
            for i in range(2):
                forces[t, a, i] = area * sum(piola[i][j] * g[a][j] for j in range(2))
        double_dot = sum(e[i][j] * e[i][j] for i in range(2) for j in range(2))
        energy[t] = area * (0.5 * lam * trace * trace + mu * double_dot)
    return forces, energy


def cohesive_frame(x, side_a, side_b, k):
    """Tangent, normal and ``[(dn_a, ds_a), (dn_b, ds_b)]`` of element ``k``."""
    node_a_a, node_b_a = int(side_a[k][0]), int(side_a[k][1])
    node_a_b, node_b_b = int(side_b[k][0]), int(side_b[k][1])
    mid_a = [0.5 * (float(x[node_a_a][i]) + float(x[node_a_b][i])) for i in range(2)]
    mid_b = [0.5 * (float(x[node_b_a][i]) + float(x[node_b_b][i])) for i in range(2)]
    chord = [mid_b[i] - mid_a[i] for i in range(2)]
    length = math.hypot(chord[0], chord[1])
    tangent = [chord[0] / length, chord[1] / length]
    normal = [tangent[1], -tangent[0]]
    pairs = []
    for on_a, on_b in ((node_a_a, node_a_b), (node_b_a, node_b_b)):
        separation = [float(x[on_b][i]) - float(x[on_a][i]) for i in range(2)]
        pairs.append((_dot(separation, normal), _dot(separation, tangent)))
    return tangent, normal, pairs


def onset_measure(x, side_a, side_b, law, state):
    """Largest QUADS measure over the elements at their mid-element separation, 1 once
    any element is past onset."""
    kn, ks, tn0 = (float(law[i]) for i in range(3))
    largest = 0.0
    for k in range(len(side_a)):
        if state[k][0] != 0.0:
            return 1.0
        (dn_a, ds_a), (dn_b, ds_b) = cohesive_frame(x, side_a, side_b, k)[2]
        dn = 0.5 * (dn_a + dn_b)
        ds = 0.5 * (ds_a + ds_b)
        largest = max(largest, (kn * max(dn, 0.0) / tn0) ** 2
                      + (ks * ds / shear_strength(law, kn * dn)) ** 2)
    return largest


def shear_strength(law, normal_traction):
    """Mohr-Coulomb onset shear strength ``ts0 + mu_i <-tn>`` (``mu_i`` the law's
    shear_friction, recovered from its column)."""
    ts0 = float(law[TS0])
    mu = float(law[MU_KN_TS0]) * ts0 / float(law[KN])
    return ts0 + mu * max(-normal_traction, 0.0)


#: A mode whose onset component is below this fraction of its pure-mode onset separation
#: is absent from the onset (pure-mode onset of the other mode, to round-off).


ABSENT_FRACTION = 1e-9


def _mode_damage(d_max, d0, d_final):
    """Eqs 5-6; a mode absent at onset (``d0 = 0``) keeps 0."""
    if d0 == 0.0:
        return 0.0
    if d_max <= d0:
        return 0.0
    if d_max >= d_final:
        return 1.0
    return d_final * (d_max - d0) / (d_max * (d_final - d0))


def cohesive_element(x, side_a, side_b, weights, law, state):
    """One update of every cohesive element.

    Returns ``(forces, new_state, failed_now)``: forces (k, 4, 2) acting on the nodes
    ``a_A, b_A, a_B, b_B``, the updated copy of ``state`` and (k,) 1 where the element
    failed in this update. ``state`` is not modified.
    """
    kn, ks = float(law[KN]), float(law[KS])
    tn0, ts0 = float(law[TN0]), float(law[TS0])
    gic, giic, power = float(law[GIC]), float(law[GIIC]), float(law[POWER])
    dnf = 2.0 * gic / tn0  # eq 7
    dsf = 2.0 * giic / ts0  # eq 8
    n_elements = len(side_a)
    forces = np.zeros((n_elements, 4, 2))
    new_state = np.array(state, dtype=np.float64, copy=True)
    failed_now = np.zeros(n_elements, dtype=np.int64)
    for k in range(n_elements):
        s = dict(zip(STATE_COLUMNS, (float(v) for v in state[k]), strict=True))
        _, _, pairs = cohesive_frame(x, side_a, side_b, k)
        if s["failed"] == 0.0:
            dn = 0.5 * (pairs[0][0] + pairs[1][0])
            ds = 0.5 * (pairs[0][1] + pairs[1][1])
            opening = max(dn, 0.0)  # Macaulay bracket <dn>
            sliding = abs(ds)
            if s["onset"] == 0.0:
                strength = shear_strength(law, kn * dn)
                quads = (kn * opening / tn0) ** 2 + (ks * sliding / strength) ** 2  # eq 3
                if quads >= 1.0:
                    # project the crossing point back onto the ellipse along the path
                    back = 1.0 / math.sqrt(quads)
                    s["onset"] = 1.0
                    s["dn0"] = opening * back
                    s["ds0"] = sliding * back
                    # a round-off component is an absent mode
                    if s["dn0"] < ABSENT_FRACTION * (tn0 / kn):
                        s["dn0"] = 0.0
                    if s["ds0"] < ABSENT_FRACTION * (ts0 / ks):
                        s["ds0"] = 0.0
                    s["dn_max"] = opening
                    s["ds_max"] = sliding
            old_damage = s["damage"]
            if s["onset"] != 0.0:
                s["dn_max"] = max(s["dn_max"], opening)
                s["ds_max"] = max(s["ds_max"], sliding)
                damage_n = _mode_damage(s["dn_max"], s["dn0"], dnf)
                damage_s = _mode_damage(s["ds_max"], s["ds0"], dsf)
                damage = min(1.0, math.hypot(damage_n, damage_s))  # eq 4
                s["damage"] = max(old_damage, damage)  # irreversible
            # Y is stored from the onset on; the onset step's trapezoid starts from its Y
            y_i = y_ii = 0.0
            if s["onset"] != 0.0:
                y_i = sum(0.5 * kn * max(p[0], 0.0) ** 2 for p in pairs) / 2.0
                y_ii = sum(0.5 * ks * p[1] ** 2 for p in pairs) / 2.0
                if old_damage == 0.0 and s["Y_I"] == 0.0 and s["Y_II"] == 0.0:
                    s["Y_I"], s["Y_II"] = y_i, y_ii
            change = s["damage"] - old_damage
            s["G_I"] += 0.5 * (s["Y_I"] + y_i) * change  # trapezoid in D
            s["G_II"] += 0.5 * (s["Y_II"] + y_ii) * change
            if s["onset"] != 0.0:
                s["Y_I"] = y_i
                s["Y_II"] = y_ii
            criterion = (s["G_I"] / gic) ** power + (s["G_II"] / giic) ** power  # eq 11
            if criterion >= 1.0 or s["damage"] >= 1.0:
                # removal takes the elastic energy left in the element with it
                s["G_I"] += (1.0 - s["damage"]) * y_i
                s["G_II"] += (1.0 - s["damage"]) * y_ii
                s["failed"] = 1.0
                s["damage"] = 1.0
                # friction starts from the separation at failure
                s["slip_a"], s["slip_b"] = pairs[0][1], pairs[1][1]
                failed_now[k] = 1
        intact = 0.0 if s["failed"] != 0.0 else 1.0 - s["damage"]
        w = float(weights[k])
        if s["failed"] != 0.0:
            forces[k], (s["slip_a"], s["slip_b"]), lost = _failed_element_forces(
                x, side_a[k], side_b[k], w, law, (s["slip_a"], s["slip_b"]))
            if float(law[FRICTION]) != 0.0:
                s["W_f"] += lost
        else:
            forces[k] = _intact_element_forces(x, side_a[k], side_b[k], w, law, intact,
                                               turning=s["onset"] != 0.0
                                               and s["dn0"] != math.inf)
        new_state[k] = [s[name] for name in STATE_COLUMNS]
    return forces, new_state, failed_now


def midline_guard(x, side_a, side_b, k, weights):
    """Guard ``H`` of failed element ``k``'s penalty and ``dH/d|m|``: the smooth step of
    its midline's length ``|m|`` from 0 at a quarter of its reference length to 1 at half
    of it (``m`` joins the midpoints of its two node pairs)."""
    a = [np.array(x[i], dtype=float) for i in side_a[k]]
    b = [np.array(x[i], dtype=float) for i in side_b[k]]
    midline = 0.5 * ((a[1] + b[1]) - (a[0] + b[0]))
    length = 2.0 * float(weights[k])
    return handover(float(np.hypot(*midline)), 0.25 * length, 0.5 * length)


def cohesive_energy(x, side_a, side_b, weights, law, state):
    """Stored energy of every element, ``L_0 * mean over pairs of psi`` (k,)."""
    kn, ks = float(law[KN]), float(law[KS])
    result = np.zeros(len(side_a))
    columns = {name: i for i, name in enumerate(STATE_COLUMNS)}
    for k in range(len(side_a)):
        intact = 1.0 - float(state[k][columns["damage"]])
        _, _, pairs = cohesive_frame(x, side_a, side_b, k)
        psi = []
        failed = state[k][columns["failed"]] != 0.0
        slips = (float(state[k][columns["slip_a"]]), float(state[k][columns["slip_b"]]))
        guard = midline_guard(x, side_a, side_b, k, weights)[0] if failed else 1.0
        for (dn, ds), slip in zip(pairs, slips, strict=True):
            free_energy = intact * (0.5 * kn * max(dn, 0.0) ** 2 + 0.5 * ks * ds * ds)
            weight = 0.0
            spring = 0.0
            if failed:
                weight = handover(float(np.hypot(dn, ds)), float(law[FADE0]),
                                  float(law[FADE1]))[0]
                if float(law[FRICTION]) != 0.0:
                    spring = 0.5 * ks * (ds - slip) ** 2  # friction's tangential spring
            psi.append(free_energy
                       + guard * (1.0 - weight) * (0.5 * kn * max(-dn, 0.0) ** 2 + spring))
        length = 2.0 * float(weights[k])
        result[k] = length * 0.5 * (psi[0] + psi[1])
    return result


def handover(s, s0, s1):
    """Smooth step 0 -> 1 over [s0, s1] (u^2 (3 - 2u)) and its slope."""
    if s <= s0:
        return 0.0, 0.0
    if s >= s1:
        return 1.0, 0.0
    u = (s - s0) / (s1 - s0)
    return u * u * (3 - 2 * u), 6 * u * (1 - u) / (s1 - s0)


def beyond(potential, offset):
    """``Phi_0 b(Phi / Phi_0)``: 0 up to ``Phi_0``, ``(Phi - Phi_0)^2 / (2 Phi_0)`` up to
    ``2 Phi_0``, ``Phi - 3 Phi_0 / 2`` beyond (``Phi`` for a zero offset, 0 for an infinite
    one)."""
    if np.isinf(offset):
        return 0.0
    if offset == 0.0:
        return potential
    if potential <= offset:
        return 0.0
    if potential <= 2.0 * offset:
        return (potential - offset) ** 2 / (2.0 * offset)
    return potential - 1.5 * offset


def _component_gradient(a_node, b_node, axis, frame, dm_dx):
    """(4, 2) gradient of ``d . axis`` (d = x_b - x_a of one node pair) by the element's
    four nodes: ``-+ axis`` on the pair, plus ``frame`` (its derivative by the midline m)
    times m's derivative by each node."""
    gradient = np.zeros((4, 2))
    gradient[a_node] -= axis
    gradient[b_node] += axis
    for j in range(4):
        gradient[j] += dm_dx[j] * frame
    return gradient


def _frame_derivatives(x, side_a, side_b):
    """Corner positions (4, 2) of (a_A, b_A, a_B, b_B), the frame t, n, and the
    derivatives of ``d . t`` and ``d . n`` by the midline m for unit d, and m's by the
    nodes: ``t = m / |m|``, ``dt/dm = (I - t t^T) / |m|``, ``n = R t``."""
    nodes = [int(side_a[0]), int(side_a[1]), int(side_b[0]), int(side_b[1])]
    p = np.array([np.asarray(x[i], dtype=float) for i in nodes])
    m = 0.5 * ((p[1] + p[3]) - (p[0] + p[2]))
    length = np.linalg.norm(m)
    t = m / length
    rotate = np.array([[0.0, 1.0], [-1.0, 0.0]])  # n = (t_y, -t_x)
    dt_dm = (np.eye(2) - np.outer(t, t)) / length
    return p, t, rotate @ t, dt_dm, dt_dm.T @ rotate.T, np.array([-0.5, 0.5, -0.5, 0.5])


def _intact_element_forces(x, side_a, side_b, w, law, intact, turning):
    """Forces (4, 2) on (a_A, b_A, a_B, b_B) of an intact element: minus the gradient of
    sum_p w ((1 - D) kn <dn_p>^2 / 2 + kn <-dn_p>^2 / 2 + (1 - D) ks ds_p^2 / 2) at fixed
    damage, by the chain rule through the turning frame (``intact`` is 1 - D); without
    ``turning`` (an element before onset, or locked in the elastic zone) the frame is
    held fixed."""
    kn, ks = float(law[KN]), float(law[KS])
    p, t, n, dt_dm, dn_dm, dm_dx = _frame_derivatives(x, side_a, side_b)
    if not turning:
        dt_dm = dn_dm = np.zeros((2, 2))
    forces = np.zeros((4, 2))
    for a_node, b_node in ((0, 2), (1, 3)):
        d = p[b_node] - p[a_node]
        dn, ds = float(d @ n), float(d @ t)
        normal_stiffness = kn * (intact if dn > 0.0 else 1.0)
        forces -= w * normal_stiffness * dn * _component_gradient(a_node, b_node, n,
                                                                  dn_dm @ d, dm_dx)
        forces -= w * intact * ks * ds * _component_gradient(a_node, b_node, t, dt_dm @ d,
                                                             dm_dx)
    return forces


def _failed_element_forces(x, side_a, side_b, w, law, slips):
    """Forces (4, 2) on (a_A, b_A, a_B, b_B) of a failed element, its pairs' slips after
    the Coulomb return, and the plastic work of the return (cap times slip increment).

    The forces are minus the gradient of H(|m|) sum_p (1 - W(|d_p|)) w (kn <-dn_p>^2 / 2
    + ks (ds_p - p_p)^2 / 2) (the second term with friction only, p_p returned first onto
    ks |ds - p| <= mu kn <-dn>), by the chain rule in matrix form (n = R t,
    t = m / |m|, dt/dm = (I - t t^T) / |m|, m the midline, H its guard)."""
    kn, ks, friction = float(law[KN]), float(law[KS]), float(law[FRICTION])
    p, t, n, dt_dm, dn_dm, dm_dx = _frame_derivatives(x, side_a, side_b)
    guard, guard_slope = midline_guard(p, [(0, 1)], [(2, 3)], 0, [w])
    forces = np.zeros((4, 2))
    new_slips = list(slips)
    lost = 0.0
    energy = 0.0
    for pair, (a_node, b_node) in enumerate(((0, 2), (1, 3))):
        d = p[b_node] - p[a_node]
        dn, ds = float(d @ n), float(d @ t)
        distance = float(np.hypot(dn, ds))
        weight, slope = handover(distance, float(law[FADE0]), float(law[FADE1]))
        e0 = 0.0
        grad = np.zeros((4, 2))
        if dn < 0.0:
            e0 = 0.5 * w * kn * dn * dn
            grad += (1.0 - weight) * w * kn * dn * _component_gradient(
                a_node, b_node, n, dn_dm @ d, dm_dx)
        if friction != 0.0:
            slip = float(slips[pair])
            cap = friction * kn * max(-dn, 0.0)
            if abs(ks * (ds - slip)) > cap:
                returned = ds - math.copysign(cap / ks, ds - slip)
                # plastic work
                lost += guard * (1.0 - weight) * w * cap * abs(returned - slip)
                slip = returned
            new_slips[pair] = slip
            e0 += 0.5 * w * ks * (ds - slip) ** 2
            grad += (1.0 - weight) * w * ks * (ds - slip) * _component_gradient(
                a_node, b_node, t, dt_dm @ d, dm_dx)
        if e0 == 0.0:
            continue
        # (1 - W) E_0: its gradient gets -W' E_0 d|d|/dx, d|d|/dx_A = -d / |d|
        grad[a_node] += slope * e0 * d / distance
        grad[b_node] -= slope * e0 * d / distance
        energy += (1.0 - weight) * e0
        forces -= guard * grad
    # H(|m|): its gradient H' d|m|/dx = H' t dm/dx, dm/dx = -1/2 on pair a, +1/2 on pair b
    for node in range(4):
        forces[node] -= guard_slope * energy * dm_dx[node] * t
    return forces, tuple(new_slips), lost
