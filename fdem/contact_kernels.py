"""Penalty contact of particle nodes with two rigid flat platens (numba kernels).

Notes
-----
The bottom platen is the line ``y = y_b`` (fixed), the top one ``y = y_t(t)`` moving
down at constant speed. A node ``i`` of tributary length ``w_i`` (half the reference
lengths of its boundary edges) that penetrates by ``g > 0`` receives the normal force
``kp w_i g`` out of the platen and stores ``kp w_i g^2 / 2``. With friction
coefficient ``mu > 0`` a tangential spring ``kt w_i`` follows the node's slip along the
platen (elastic predictor) and is capped at ``mu`` times the normal force (Coulomb
return mapping); the capped part of the trial force times the slip it cancels is the
friction dissipation. Platens do not move sideways.
"""

from __future__ import annotations

from .config import kernel

__all__ = ["PLATEN_COLUMNS", "platen_contact"]

#: Entries of the platen parameter array.
PLATEN_COLUMNS = ("y_bottom", "y_top0", "speed", "kp", "kt", "mu")
Y_BOTTOM, Y_TOP0, SPEED, KP, KT, MU = range(6)


@kernel
def _friction(j, side, slip, normal_force, kt_w, mu, friction_state, friction_work):
    """Coulomb return mapping on the tangential spring of contact ``j``; return its force."""
    trial = friction_state[j, side] - kt_w * slip
    limit = mu * normal_force
    # dissipation = cap force x plastic slip (the part of the slip the spring cancels)
    if trial > limit:
        friction_work[j] += limit * (trial - limit) / kt_w
        trial = limit
    elif trial < -limit:
        friction_work[j] += limit * (-limit - trial) / kt_w
        trial = -limit
    friction_state[j, side] = trial
    return trial


@kernel
def platen_contact(x, v_half, dt, y_top, contact_nodes, contact_weights, platen,
                   friction_state, friction_work, out, row):
    """Write platen contact forces of every contact node to ``out[row + j]``.

    Returns ``(F_top, F_bottom)``, the compressive normal forces per unit thickness that
    the top and the bottom platen exert on the particle (both positive in compression).

    The friction dissipation of a step is the capped force ``mu f_n`` times the plastic
    slip ``(|trial| - mu f_n) / (kt w)``.
    """
    kp = platen[KP]
    kt = platen[KT]
    mu = platen[MU]
    y_bottom = platen[Y_BOTTOM]
    force_top = 0.0
    force_bottom = 0.0
    for j in range(len(contact_nodes)):
        i = contact_nodes[j]
        w = contact_weights[j]
        fx = 0.0
        fy = 0.0
        gap = y_bottom - x[i, 1]
        if gap > 0.0:
            fn = kp * w * gap
            fy += fn
            force_bottom += fn
            if mu > 0.0:
                fx += _friction(j, 0, v_half[i, 0] * dt, fn, kt * w, mu, friction_state,
                                friction_work)
        elif mu > 0.0:
            friction_state[j, 0] = 0.0
        gap = x[i, 1] - y_top
        if gap > 0.0:
            fn = kp * w * gap
            fy -= fn
            force_top += fn
            if mu > 0.0:
                fx += _friction(j, 1, v_half[i, 0] * dt, fn, kt * w, mu, friction_state,
                                friction_work)
        elif mu > 0.0:
            friction_state[j, 1] = 0.0
        out[row + j, 0] = fx
        out[row + j, 1] = fy
    return force_top, force_bottom


@kernel
def platen_energy(x, y_top, contact_nodes, contact_weights, platen, friction_state):
    """Energy stored in the normal and tangential contact springs, and the deepest penetration."""
    kp = platen[KP]
    kt = platen[KT]
    energy = 0.0
    deepest = 0.0
    for j in range(len(contact_nodes)):
        i = contact_nodes[j]
        w = contact_weights[j]
        for gap in (platen[Y_BOTTOM] - x[i, 1], x[i, 1] - y_top):
            if gap > 0.0:
                energy += 0.5 * kp * w * gap * gap
                deepest = max(deepest, gap)
        if kt > 0.0:
            for side in range(2):
                f = friction_state[j, side]
                energy += 0.5 * f * f / (kt * w)
    return energy, deepest
