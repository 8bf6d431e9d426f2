"""The reference energy account and one velocity-Verlet step of the whole system (see the
package docstring)."""

from __future__ import annotations

import numpy as np

from fdem.kernels.columns import (
    CLOCK_COLUMNS,
    ENERGY_COLUMNS,
    FADE0,
    SPEED,
    STATE_COLUMNS,
    Y_BOTTOM,
    Y_TOP0,
)

from .contact import pair_energy, platen_contact, platen_energy
from .elements import (
    _dot,
    cohesive_element,
    cohesive_energy,
    midline_guard,
    triangle_internal_force,
    triangle_jacobian,
)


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
