"""Slow, obvious reference implementations of the numba kernels (test use only).

Everything here is written from the mathematics stated in the kernels' module docstrings,
one element / node at a time with plain Python floats, and never mutates its inputs: each
function returns fresh arrays. The kernels are checked against these in tests/test_kernels_*.py.

- :func:`triangle_internal_force`: co-rotational CST with the polar decomposition taken
  from ``U = sqrt(F^T F)`` by an eigen-decomposition (the kernel uses a closed-form angle);
- :func:`cohesive_element`, :func:`cohesive_energy`: the seed 003 law of
  ``fdem/kernels/cohesive.py``;
- :func:`platen_contact`, :func:`platen_energy`: penalty platens with Coulomb friction;
- :func:`energies`: the energy account in the order of ``ENERGY_COLUMNS``;
- :func:`advance_one_step`: one velocity-Verlet step of the whole system.
"""

from __future__ import annotations

import math

import numpy as np

from fdem.kernels.columns import (
    CLOCK_COLUMNS,
    CORNER0,
    CORNER1,
    ENERGY_COLUMNS,
    FADE0,
    FADE1,
    FRICTION,
    GIC,
    GIIC,
    HALF_WIDTH,
    JAW_RADIUS,
    KN,
    KP,
    KS,
    KT,
    MU,
    MU_KN_TS0,
    POWER,
    SPEED,
    STATE_COLUMNS,
    TN0,
    TS0,
    X_CENTRE,
    Y_BOTTOM,
    Y_TOP0,
)

__all__ = [
    "advance_one_step",
    "cohesive_element",
    "cohesive_energy",
    "energies",
    "platen_contact",
    "platen_energy",
    "polar_decomposition",
    "triangle_internal_force",
    "triangle_jacobian",
]


# --- small 2 x 2 helpers on nested lists ------------------------------------------------

def _matmul(p, q):
    return [[sum(p[i][k] * q[k][j] for k in range(2)) for j in range(2)] for i in range(2)]


def _transpose(p):
    return [[p[j][i] for j in range(2)] for i in range(2)]


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1]


# --- triangles ----------------------------------------------------------------------------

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


# --- cohesive elements -------------------------------------------------------------------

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


# --- platens -------------------------------------------------------------------------------

def _platen_gap(point, side, surface, platen):
    """(penetration, direction of the force on the node) for platen ``side`` (0 bottom)."""
    radius = float(platen[JAW_RADIUS])
    if radius <= 0.0:
        # a block: pushed out through the nearer of its face and its side
        across = point[0] - float(platen[X_CENTRE])
        to_side = float(platen[HALF_WIDTH]) - abs(across)
        if to_side < 0.0:
            return -1.0, (0.0, 0.0)  # beyond the platens' edges
        to_face, normal = ((surface - point[1], (0.0, 1.0)) if side == 0
                           else (point[1] - surface, (0.0, -1.0)))
        if to_face > to_side:
            return to_side, (1.0 if across > 0.0 else -1.0, 0.0)
        return to_face, normal
    centre = (float(platen[X_CENTRE]), surface + radius if side == 0 else surface - radius)
    inside_half = point[1] < centre[1] if side == 0 else point[1] > centre[1]
    if not inside_half:
        return -1.0, (0.0, 0.0)
    offset = (point[0] - centre[0], point[1] - centre[1])
    distance = math.hypot(*offset)
    return distance - radius, (-offset[0] / distance, -offset[1] / distance)


def platen_contact(x, v_half, dt, y_top, contact_nodes, contact_weights, platen,
                   friction_state, friction_work, offsets=None):
    """Platen contact forces on every contact node.

    Returns ``(forces (nc, 2), force_top, force_bottom, friction_state, friction_work)``
    with new copies of the two friction arrays. The platen forces are the vertical
    components of what each platen exerts (normal and friction), positive in compression.
    """
    kp, kt, mu = float(platen[KP]), float(platen[KT]), float(platen[MU])
    y_bottom = float(platen[Y_BOTTOM])
    jaws = float(platen[JAW_RADIUS]) > 0.0
    nc = len(contact_nodes)
    forces = np.zeros((nc, 2))
    springs = np.array(friction_state, dtype=np.float64, copy=True)
    work = np.array(friction_work, dtype=np.float64, copy=True)
    totals = {"top": 0.0, "bottom": 0.0}
    for j in range(nc):
        node = int(contact_nodes[j])
        w = float(contact_weights[j])
        point = (float(x[node][0]), float(x[node][1]))
        for side, name, surface in ((0, "bottom", y_bottom), (1, "top", y_top)):
            penetration, direction = _platen_gap(point, side, surface, platen)
            # a contact's offset: its spring acts on the penetration beyond it
            if offsets is not None:
                penetration -= float(offsets[j][side])
            if penetration <= 0.0:
                if mu > 0.0:
                    springs[j, side] = 0.0  # out of contact: the spring is released
                continue
            normal = kp * w * penetration
            on_node = [direction[0] * normal, direction[1] * normal]
            if mu > 0.0 and not jaws and direction[0] != 0.0:
                # a block's side is frictionless: the spring lets go, dissipating what
                # it held
                work[j] += 0.5 * float(springs[j, side]) ** 2 / (kt * w)
                springs[j, side] = 0.0
            elif mu > 0.0:
                # the platen's velocity: the top one moves down, neither moves sideways
                platen_velocity = (0.0, -float(platen[SPEED]) if side == 1 else 0.0)
                relative = [float(v_half[node][d]) - platen_velocity[d] for d in range(2)]
                # the direction the spring acts along: x on a flat platen, the arc's
                # tangent (normal turned by +90 degrees) on a jaw
                tangent = (-direction[1], direction[0]) if jaws else (1.0, 0.0)
                slip = (relative[0] * tangent[0] + relative[1] * tangent[1]) * dt
                stiffness = kt * w
                trial = float(springs[j, side]) - stiffness * slip
                cap = mu * normal
                if abs(trial) > cap:
                    plastic_slip = (abs(trial) - cap) / stiffness
                    work[j] += cap * plastic_slip
                    trial = math.copysign(cap, trial)
                springs[j, side] = trial
                on_node[0] += trial * tangent[0]
                on_node[1] += trial * tangent[1]
            forces[j, 0] += on_node[0]
            forces[j, 1] += on_node[1]
            # the force the platen exerts on the particle, along its push (+y bottom)
            totals[name] += on_node[1] if side == 0 else -on_node[1]
    return forces, totals["top"], totals["bottom"], springs, work


def platen_energy(x, y_top, contact_nodes, contact_weights, platen, friction_state,
                  offsets=None):
    """``(stored energy of the springs, deepest penetration, contact half-widths top and
    bottom)``; a contact's spring holds the penetration beyond its offset."""
    kp, kt = float(platen[KP]), float(platen[KT])
    energy = 0.0
    deepest = 0.0
    half = [0.0, 0.0]  # bottom, top
    for j in range(len(contact_nodes)):
        node = int(contact_nodes[j])
        w = float(contact_weights[j])
        point = (float(x[node][0]), float(x[node][1]))
        for side, surface in ((0, float(platen[Y_BOTTOM])), (1, y_top)):
            penetration, _ = _platen_gap(point, side, surface, platen)
            deepest = max(deepest, penetration)
            if offsets is not None:
                penetration -= float(offsets[j][side])
            if penetration > 0.0:
                energy += 0.5 * kp * w * penetration ** 2
                half[side] = max(half[side], abs(point[0] - float(platen[X_CENTRE])))
        if kt > 0.0:
            for side in range(2):
                energy += 0.5 * float(friction_state[j][side]) ** 2 / (kt * w)
    return energy, deepest, half[1], half[0]


# --- the whole system ----------------------------------------------------------------------

def energies(x, v, a, dt, mass, triangles, gradients, areas, lam, mu, side_a, side_b,
             weights, law, state, contact_nodes, contact_weights, contact_offsets, platen,
             friction_state,
             friction_work, damping_work, y_top, pairs=(), corners=None, contact_stiffness=(),
             springs=(), sliding=0.0):
    """The energy account as an array in the order of ``ENERGY_COLUMNS``.

    ``kinetic_shadow = -dt^2 / 8 sum m |a|^2`` (with ``kinetic``, the leapfrog kinetic
    energy ``m v_{n-1/2} . v_{n+1/2} / 2``).
    """
    columns = {name: i for i, name in enumerate(STATE_COLUMNS)}
    account = dict.fromkeys(ENERGY_COLUMNS, 0.0)
    account["kinetic"] = sum(0.5 * float(mass[i]) * (float(v[i][0]) ** 2 + float(v[i][1]) ** 2)
                             for i in range(len(x)))
    # m v_{n-1/2} . v_{n+1/2} / 2 - m v_n . v_n / 2 with v_{n -+ 1/2} = v_n -+ dt a_n / 2
    account["kinetic_shadow"] = sum(
        -0.5 * float(mass[i]) * (0.5 * dt) ** 2 * (float(a[i][0]) ** 2 + float(a[i][1]) ** 2)
        for i in range(len(x)))
    account["strain"] = float(sum(triangle_internal_force(x, triangles, gradients, areas,
                                                          lam, mu)[1].tolist()))
    account["min_jacobian"] = float(min(triangle_jacobian(x, triangles, gradients).tolist()))
    account["cohesive_elastic"] = float(sum(
        cohesive_energy(x, side_a, side_b, weights, law, state).tolist()))
    for k in range(len(side_a)):
        length = 2.0 * float(weights[k])
        account["fracture_I"] += length * float(state[k][columns["G_I"]])
        account["fracture_II"] += length * float(state[k][columns["G_II"]])
        account["n_failed"] += 1.0 if state[k][columns["failed"]] != 0.0 else 0.0
        account["max_damage"] = max(account["max_damage"], float(state[k][columns["damage"]]))
    account["damping"] = float(sum(float(value) for value in damping_work))
    (account["contact"], account["max_penetration"], account["contact_half_width_top"],
     account["contact_half_width_bottom"]) = platen_energy(
        x, y_top, contact_nodes, contact_weights, platen, friction_state, contact_offsets)
    account["friction"] = float(sum(float(value) for value in friction_work))
    account["fragment_friction"] = sliding + sum(
        float(state[k][columns["W_f"]]) for k in range(len(side_a)))
    account["fragment_contact"] = sum(
        pair_energy(x, triangles, corners, c, t, law, contact_stiffness,
                    float(springs[p][6]) if len(springs) and len(springs[p]) > 6 else np.inf)
        for p, (c, t) in enumerate(pairs))
    # the tangential springs of the pairs' faces: T^2 / (2 k_s), tensions then stiffnesses
    account["fragment_contact"] += sum(
        0.5 * float(row[e]) ** 2 / float(row[3 + e]) for row in springs for e in range(3)
        if row[3 + e] > 0)
    for k in range(len(side_a)):
        if state[k][columns["failed"]] == 0.0:
            continue
        pa = [np.array(x[i], dtype=float) for i in side_a[k]]
        pb = [np.array(x[i], dtype=float) for i in side_b[k]]
        tangent = 0.5 * ((pa[1] + pb[1]) - (pa[0] + pb[0]))
        tangent /= np.hypot(*tangent)
        normal = np.array([tangent[1], -tangent[0]])
        # faces that face each other: the midline at half its reference length at least
        guarded = midline_guard(x, side_a, side_b, k, weights)[0] >= 1.0
        for p in range(2):
            gap = pb[p] - pa[p]
            # faces that still face each other, held by the penalty (inside the window)
            if (abs(float(gap @ tangent)) < float(weights[k])
                    and float(np.hypot(*gap)) < float(law[FADE0]) and guarded):
                account["failed_overlap"] = max(account["failed_overlap"], -float(gap @ normal))
            account["failed_slip"] = max(account["failed_slip"],
                                         abs(float(gap @ tangent)) / (2.0 * float(weights[k])))
    return np.array([account[name] for name in ENERGY_COLUMNS])


def advance_one_step(dt, clock, x, v, a, mass, free, triangles, gradients, areas, lam, mu,
                     side_a, side_b, weights, law, state, contact_nodes, contact_weights, platen,
                     friction_state, friction_work, alpha, tau, reference, damping_force,
                     damping_work):
    """One velocity-Verlet step of the whole system (the inputs are not modified).

    ``damping_force`` (n, 2) is the damping force that acted on each node in the previous
    step (``-f_damp``); ``tau > 0`` damps relative to each node's running mean velocity
    ``reference`` (updated as ``r += (v_half - r) dt / tau``), ``tau = 0`` relative to the
    platens' affine field. Returns a dict with the new ``clock, x, v, a, state,
    friction_state, friction_work, reference, damping_force, damping_work`` and ``n_failed``
    (elements that failed in this step).
    """
    n_nodes = len(x)
    clock_in = dict(zip(CLOCK_COLUMNS, (float(c) for c in clock), strict=True))
    speed = float(platen[SPEED])
    y_bottom = float(platen[Y_BOTTOM])

    # half-step velocity and new positions
    v_half = np.array([[float(v[i][d]) + 0.5 * dt * float(a[i][d]) for d in range(2)]
                       for i in range(n_nodes)])
    x_new = np.array([[float(x[i][d]) + dt * v_half[i][d] for d in range(2)]
                      for i in range(n_nodes)])
    time = clock_in["time"] + dt
    y_top = float(platen[Y_TOP0]) - speed * time

    # nodal forces at the new positions
    force = [[0.0, 0.0] for _ in range(n_nodes)]
    internal, _ = triangle_internal_force(x_new, triangles, gradients, areas, lam, mu)
    for t in range(len(triangles)):
        for corner in range(3):
            node = int(triangles[t][corner])
            for d in range(2):
                force[node][d] -= internal[t, corner, d]
    cohesive, new_state, failed_now = cohesive_element(x_new, side_a, side_b, weights, law,
                                                       state)
    for k in range(len(side_a)):
        nodes = (side_a[k][0], side_a[k][1], side_b[k][0], side_b[k][1])
        for row, node in enumerate(nodes):
            for d in range(2):
                force[int(node)][d] += cohesive[k, row, d]
    contact, force_top, force_bottom, springs, friction = platen_contact(
        x_new, v_half, dt, y_top, contact_nodes, contact_weights, platen, friction_state,
        friction_work)
    for j in range(len(contact_nodes)):
        for d in range(2):
            force[int(contact_nodes[j])][d] += contact[j, d]

    # external work of the moving (top) platen, trapezoidal in its force
    clock_out = dict(clock_in)
    clock_out["external_work"] += 0.5 * (clock_in["force_top"] + force_top) * speed * dt
    # the platens' impulses, by the same trapezoid (the history's mean forces)
    clock_out["impulse_top"] += 0.5 * (clock_in["force_top"] + force_top) * dt
    clock_out["impulse_bottom"] += 0.5 * (clock_in["force_bottom"] + force_bottom) * dt
    clock_out["time"] = time
    clock_out["force_top"] = force_top
    clock_out["force_bottom"] = force_bottom
    clock_out["y_top"] = y_top

    # damping on the half-step velocity relative to the platens' affine field; its work is
    # the trapezoid of the old and new damping forces over the drift dt v_{n+1/2}
    damping = np.array(damping_work, dtype=np.float64, copy=True)
    damping_new = np.array(damping_force, dtype=np.float64, copy=True)
    reference_new = np.array(reference, dtype=np.float64, copy=True)
    a_new = np.zeros((n_nodes, 2))
    v_new = np.zeros((n_nodes, 2))
    for i in range(n_nodes):
        m = float(mass[i])
        on_node = [0.0, 0.0]  # the damping force acting on the node, -f_damp
        if alpha > 0.0:
            if tau > 0.0:
                target = [float(reference[i][d]) for d in range(2)]
                for d in range(2):
                    reference_new[i, d] = target[d] + (v_half[i][d] - target[d]) * dt / tau
            else:
                target = [0.0, -speed * (x_new[i][1] - y_bottom) / (y_top - y_bottom)]
            on_node = [-alpha * m * (v_half[i][d] - target[d]) for d in range(2)]
            drift = [dt * v_half[i][d] for d in range(2)]
            old = [float(damping_force[i][d]) for d in range(2)]
            damping[i] -= 0.5 * _dot([old[d] + on_node[d] for d in range(2)], drift)
            damping_new[i] = on_node
        for d in range(2):
            a_new[i, d] = float(free[i][d]) * (force[i][d] + on_node[d]) / m
            v_new[i, d] = float(free[i][d]) * (v_half[i][d] + 0.5 * dt * a_new[i, d])
    return {
        "clock": np.array([clock_out[name] for name in CLOCK_COLUMNS]),
        "x": x_new,
        "v": v_new,
        "a": a_new,
        "state": new_state,
        "friction_state": springs,
        "friction_work": friction,
        "reference": reference_new,
        "damping_force": damping_new,
        "damping_work": damping,
        "n_failed": int(failed_now.sum()),
    }


# --- fragment contact ------------------------------------------------------------------------

def _clip_left(polygon, a, b):
    """Part of a convex polygon on the left of the line a -> b (Sutherland-Hodgman)."""
    def side(p):
        return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])

    out = []
    for i in range(len(polygon)):
        p, q = polygon[i], polygon[(i + 1) % len(polygon)]
        sp, sq = side(p), side(q)
        if sp >= 0:
            out.append(p)
        if sp * sq < 0:
            out.append(p + sp / (sp - sq) * (q - p))
    return out


def overlap_energy(contactor, target):
    """integral over (contactor & target) of Munjiza's potential 3 min(lambda) of the
    target: on each of its sub-triangles (edge, centroid) the potential is linear, so the
    integral over the clipped polygon is its area times the potential at its centroid."""
    target = np.asarray(target, dtype=float)
    centroid = target.mean(axis=0)
    a, b, c = target
    area2 = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    total = 0.0
    for j in range(3):
        sub = [target[j], target[(j + 1) % 3], centroid]
        polygon = [np.asarray(p, dtype=float) for p in contactor]
        for m in range(3):
            if len(polygon) < 3:
                break
            polygon = _clip_left(polygon, sub[m], sub[(m + 1) % 3])
        if len(polygon) < 3:
            continue
        poly = np.array(polygon)
        x, y = poly[:, 0], poly[:, 1]
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        area = 0.5 * cross.sum()
        cx = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
        cy = ((y + np.roll(y, -1)) * cross).sum() / (6 * area)
        p, q = target[j], target[(j + 1) % 3]
        lam = ((p[0] - cx) * (q[1] - cy) - (q[0] - cx) * (p[1] - cy)) / area2
        total += area * 3.0 * lam
    return float(total)


def vertex_distances(point, target):
    """Distances of ``point`` from the three edge lines of ``target`` (its foot on each
    line by projection), or None if it is not inside."""
    target = np.asarray(target, dtype=float)
    a, b, c = target
    l23 = np.linalg.solve(np.column_stack([b - a, c - a]), np.asarray(point, float) - a)
    if min(1.0 - l23.sum(), *l23) <= 0.0:
        return None
    distances = []
    for j in range(3):
        p, q = target[j], target[(j + 1) % 3]
        foot = p + (point - p) @ (q - p) / ((q - p) @ (q - p)) * (q - p)
        distances.append(float(np.hypot(*(point - foot))))
    return np.array(distances)


def vertex_energy(contactor, target):
    """sum over the contactor's corners inside the target of d^2 / 2, with d the harmonic
    sum 1 / (sum_j 1 / d_j) of the corner's distances from the target's edge lines."""
    total = 0.0
    for point in np.asarray(contactor, dtype=float):
        distances = vertex_distances(point, target)
        if distances is not None:
            total += 0.5 / (1.0 / distances).sum() ** 2
    return total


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


def pair_energy(x, triangles, corners, c, t, law, contact_stiffness, offset=np.inf):
    """``W Phi + (1 - W) B(Phi)`` of the pair (contactor c, target t), with
    ``Phi = k_t U + k_v V`` and ``Phi_0`` its ``offset`` (:func:`beyond`)."""
    weight = pair_weight(x, triangles, corners, c, t, float(law[FADE0]), float(law[FADE1]),
                         float(law[CORNER0]), float(law[CORNER1]))
    potential = (float(contact_stiffness[t][0]) * overlap_energy(x[triangles[c]], x[triangles[t]])
                 + float(contact_stiffness[t][1]) * vertex_energy(x[triangles[c]],
                                                                  x[triangles[t]]))
    return weight * potential + (1.0 - weight) * beyond(potential, offset)


def pair_weight(x, triangles, corners, c, t, s0, s1, c0=None, c1=None):
    """Handover weight of a contact pair: by the largest distance between the copies of
    a corner the two triangles share (1 if they share none), over ``(s0, s1)`` if they
    share an edge, over ``(c0, c1)`` (default the same) if one corner only."""
    distances = [float(np.hypot(*(x[triangles[t][u]] - x[triangles[c][w]])))
                 for u in range(3) for w in range(3) if corners[t][u] == corners[c][w]]
    if not distances:
        return 1.0
    if len(distances) == 1 and c0 is not None:
        s0, s1 = c0, c1
    return handover(max(distances), s0, s1)[0]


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


# --- fragments -------------------------------------------------------------------------------

def flood_fill(mesh, failed):
    """Fragment label per triangle: breadth-first search over intact cohesive elements."""
    from collections import deque

    neighbours = [[] for _ in range(mesh.n_triangles)]
    for (a, b), broken in zip(mesh.cohesive_triangles, failed, strict=True):
        if not broken:
            neighbours[a].append(b)
            neighbours[b].append(a)
    labels = np.full(mesh.n_triangles, -1)
    current = 0
    for start in range(mesh.n_triangles):
        if labels[start] >= 0:
            continue
        labels[start] = current
        queue = deque([start])
        while queue:
            t = queue.popleft()
            for u in neighbours[t]:
                if labels[u] < 0:
                    labels[u] = current
                    queue.append(u)
        current += 1
    return labels


def same_partition(a, b):
    """True if two labellings split the triangles into the same parts (names aside)."""
    pairs = set(zip(a.tolist(), b.tolist(), strict=True))
    return len(pairs) == len(set(a.tolist())) == len(set(b.tolist()))


def pair_friction(x, v, dt, mu, k, contactor, target, springs, face_integrals):
    """Friction of contactor triangle ``contactor`` in ``target`` (node triples), face by
    face, from the integrals ``face_integrals(p1, p2, corners)`` -> ``(I_1, I_2, J_1, J_2,
    J_3, depth)``: the face's normal force ``F_n = k L (I_1 + I_2)`` acts at points its
    nodes carry with weights ``I_a / sum I`` and the target's with ``J_j / sum I``; their
    sliding ``v_t dt`` along the face loads its spring ``T + k_s v_t dt``, ``k_s = F_n /
    depth``, kept within ``mu F_n``; ``-T e`` acts on the contactor, ``T e`` on the target.
    The return dissipates the cap times the slip it cancels; a face out of the target
    drops its spring, and the energy ``T^2 / (2 k_s)`` it held is dissipated.

    ``springs`` is (6,): the three tensions, then the three stiffnesses. Returns the forces
    (n, 2), the new springs (6,) (0 for a face out of the target) and the dissipation.
    """
    force = np.zeros((len(x), 2))
    new = [0.0] * 6
    dissipated = 0.0
    corners = np.array([x[i] for i in target], dtype=float)
    for e in range(3):
        a, b = int(contactor[e]), int(contactor[(e + 1) % 3])
        p1, p2 = np.asarray(x[a], dtype=float), np.asarray(x[b], dtype=float)
        *integrals, depth = face_integrals(p1, p2, corners)
        total = integrals[0] + integrals[1]
        if depth <= 0.0 or total <= 0.0:
            if springs[3 + e] > 0:
                dissipated += 0.5 * float(springs[e]) ** 2 / float(springs[3 + e])
            continue
        length = float(np.linalg.norm(p2 - p1))
        direction = (p2 - p1) / length
        normal = k * length * total
        stiffness = normal / depth
        carriers = [(a, integrals[0] / total), (b, integrals[1] / total)]
        carriers += [(int(target[j]), -integrals[2 + j] / total) for j in range(3)]
        relative = sum(w * np.asarray(v[i], dtype=float) for i, w in carriers)
        trial = float(springs[e]) + stiffness * float(relative @ direction) * dt
        tension = max(-mu * normal, min(mu * normal, trial))  # the Coulomb cone
        dissipated += abs(tension) * (abs(trial) - abs(tension)) / stiffness
        new[e], new[3 + e] = tension, stiffness
        for i, w in carriers:
            force[i] -= w * tension * direction
    return force, np.array(new), dissipated
