"""Penalty contact of particle nodes with two rigid platens (numba kernels).

Notes
-----
Flat platens: rigid blocks whose faces are the lines ``y = y_b`` (bottom, fixed) and
``y = y_t(t)`` (top, moving down at constant speed), both of half-width ``half_width``
about ``x_c``. A node beyond their edges touches neither; a node inside a block
penetrates by the nearer of its face and its side, ``g = min(g_face, half_width - |x -
x_c|)``, and is pushed out through that one. The side matters once fragments hang over a
platen's edge: with the face alone, a node that had passed below the face beyond the
edge would come back within it at its full depth, its spring's energy appearing in one
step (``docs/validation/stability/crushing``); with the side it meets the block from zero. The
sides are frictionless: a face's tangential spring that a node takes onto a side lets
go, and its energy counts as friction dissipation. Curved jaws (``jaw_radius > 0``, the
ISRM Brazilian arrangement): concave circular arcs of radius ``R_j`` wrapped around the
particle, whose innermost point (the highest of the top jaw's arc, the lowest of the
bottom one's) is at ``y_t(t)`` or ``y_b`` above ``x_c``; a node in the jaw's half plane
penetrates by ``g = |x - c| - R_j`` and is pushed back towards the centre ``c``. A node
``i`` of tributary length ``w_i`` (half the reference lengths of its boundary edges)
that penetrates by ``g > 0`` receives the normal force ``kp w_i g`` out of the platen and
stores ``kp w_i g^2 / 2``. With friction
coefficient ``mu > 0`` a tangential spring ``kt w_i`` follows the node's slip along the
platen (elastic predictor) and is capped at ``mu`` times the normal force (Coulomb
return mapping); the capped part of the trial force times the slip it cancels is the
friction dissipation. Platens do not move sideways: on a flat platen the slip is
``v_x dt``; on a jaw it is ``(v - v_jaw) . t dt`` along the arc's tangent
``t = (-u_y, u_x)`` at the node (``u`` the normal force's direction, ``v_jaw`` is
``(0, -speed)`` for the top jaw and 0 for the bottom one), and the spring's force acts
along ``t``. The platen forces are the vertical components of the normal and the friction
forces together, so that the external work ``F_top speed dt`` is what the top platen
does.

Contact ``j`` may carry an offset ``g0_j`` per platen (``contact_offsets``, 0 for the
boundary's nodes): its spring acts on ``g - g0`` only. A face that a failure frees while
its node lies in a platen (a copy of a corner under a loaded platen, pressed in with the
boundary beside it) starts its contact at the penetration it has, so that freeing it adds
no energy (what such a node held: ``docs/validation/measurements.md``); the offset is
dropped once the node is out of that platen.
"""

from __future__ import annotations

import math

from ..config import kernel, outlined
from .columns import (
    HALF_WIDTH,
    JAW_RADIUS,
    KP,
    KT,
    MU,
    SPEED,
    X_CENTRE,
    Y_BOTTOM,
)

__all__ = ["penetrations", "platen_contact", "platen_energy"]



@kernel
def _penetration(px, py, side, y_surface, platen):
    """Penetration of a node into the bottom (side 0) or top (side 1) platen, and the unit
    direction of the force on the node."""
    radius = platen[JAW_RADIUS]
    if radius <= 0.0:
        dx = px - platen[X_CENTRE]
        inside = platen[HALF_WIDTH] - abs(dx)
        if inside < 0.0:
            return -1.0, 0.0, 0.0  # beyond the platen's edge
        gap = y_surface - py if side == 0 else py - y_surface
        if gap > inside:
            # nearer the platen's side than its face (module notes)
            return inside, 1.0 if dx > 0.0 else -1.0, 0.0
        return gap, 0.0, 1.0 if side == 0 else -1.0
    cx = platen[X_CENTRE]
    cy = y_surface + radius if side == 0 else y_surface - radius
    if (side == 0 and py >= cy) or (side == 1 and py <= cy):
        return -1.0, 0.0, 0.0
    dx = px - cx
    dy = py - cy
    r = math.sqrt(dx * dx + dy * dy)
    return r - radius, -dx / r, -dy / r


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
def platen_contact(x, v_half, dt, y_top, contact_nodes, contact_weights, contact_offsets,
                   platen, friction_state, friction_work, out, row):
    """Write platen contact forces of every contact node to ``out[row + j]``.

    Returns ``(F_top, F_bottom)``, the compressive normal forces per unit thickness that
    the top and the bottom platen exert on the particle (both positive in compression).
    ``contact_offsets`` (nc, 2) holds each contact's offset into the bottom and the top
    platen (module notes); an offset is set to 0 once its node is out of that platen.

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
        for side in range(2):
            surface = y_bottom if side == 0 else y_top
            gap, ux, uy = _penetration(x[i, 0], x[i, 1], side, surface, platen)
            if gap <= 0.0:
                contact_offsets[j, side] = 0.0
            gap -= contact_offsets[j, side]
            if gap > 0.0:
                fn = kp * w * gap
                fx += fn * ux
                fy += fn * uy
                vertical = fn * uy
                if mu > 0.0:
                    if platen[JAW_RADIUS] <= 0.0 and uy == 0.0:
                        # on a flat platen's side, frictionless: the spring the face
                        # held lets go, and its energy is dissipated (module notes)
                        f = friction_state[j, side]
                        friction_work[j] += 0.5 * f * f / (kt * w)
                        friction_state[j, side] = 0.0
                    elif platen[JAW_RADIUS] <= 0.0:
                        fx += _friction(j, side, v_half[i, 0] * dt, fn, kt * w, mu,
                                        friction_state, friction_work)
                    else:
                        # along the jaw's tangent, relative to the jaw (top: (0, -speed))
                        tx = -uy
                        ty = ux
                        relative_y = v_half[i, 1] + (platen[SPEED] if side == 1 else 0.0)
                        ft = _friction(j, side, (v_half[i, 0] * tx + relative_y * ty) * dt,
                                       fn, kt * w, mu, friction_state, friction_work)
                        fx += ft * tx
                        fy += ft * ty
                        vertical += ft * ty
                if side == 0:
                    force_bottom += vertical
                else:
                    force_top -= vertical
            elif mu > 0.0:
                friction_state[j, side] = 0.0
        out[row + j, 0] = fx
        out[row + j, 1] = fy
    return force_top, force_bottom


@outlined
def penetrations(x, nodes, y_top, platen, out):
    """``out[j] = (g_bottom, g_top)``: how far node ``nodes[j]`` lies in each platen (<= 0
    outside)."""
    for j in range(len(nodes)):
        for side in range(2):
            surface = platen[Y_BOTTOM] if side == 0 else y_top
            out[j, side] = _penetration(x[nodes[j], 0], x[nodes[j], 1], side, surface,
                                        platen)[0]


@kernel
def platen_energy(x, y_top, contact_nodes, contact_weights, contact_offsets, platen,
                  friction_state):
    """Energy of the normal and tangential contact springs (``kp w <g - g0>^2 / 2``), the
    deepest penetration ``g``, and the half-widths ``max |x - x_c|`` of the top and bottom
    contact sets (0 if none)."""
    kp = platen[KP]
    kt = platen[KT]
    energy = 0.0
    deepest = 0.0
    half_top = 0.0
    half_bottom = 0.0
    for j in range(len(contact_nodes)):
        i = contact_nodes[j]
        w = contact_weights[j]
        for side in range(2):
            surface = platen[Y_BOTTOM] if side == 0 else y_top
            gap, ux, uy = _penetration(x[i, 0], x[i, 1], side, surface, platen)
            deepest = max(deepest, gap)
            gap -= contact_offsets[j, side]
            if gap > 0.0:
                energy += 0.5 * kp * w * gap * gap
                half = abs(x[i, 0] - platen[X_CENTRE])
                if side == 0:
                    half_bottom = max(half_bottom, half)
                else:
                    half_top = max(half_top, half)
        if kt > 0.0:
            for side in range(2):
                f = friction_state[j, side]
                energy += 0.5 * f * f / (kt * w)
    return energy, deepest, half_top, half_bottom
