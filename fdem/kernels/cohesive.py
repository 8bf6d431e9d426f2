"""Seed 003's cohesive law on 4-node zero-thickness elements (numba kernels).

State of element ``k`` is the row ``state[k]`` with the columns of
:mod:`fdem.kernels.columns`; the law's constants are the array made by
:func:`fdem.kernels.law.law_array`, and the law at a point is :mod:`fdem.kernels.law`.

Notes
-----
Co-rotational frame on the current mid-line, ``t = (m_b - m_a) / |m_b - m_a|``,
``n = (t_y, -t_x)``; at node pair ``p`` the separation ``d_p = x_pB - x_pA`` has
``dn_p = d_p . n``, ``ds_p = d_p . t``. Integrated at the two node pairs with ``w = L_0 /
2`` (Newton-Cotes); one damage value per element, driven by ``(d_a + d_b) / 2``, with
``D = min(1, sqrt(D_n^2 + D_s^2))`` (eq 4), irreversible. Tractions (eqs 9-10):
``tn = (1 - D) kn dn`` in tension, ``kn dn`` in compression, ``ts = (1 - D) ks ds``. The
forces are ``-dE/dx`` of the stored energy at fixed damage, the frame's rotation
included past onset (:func:`_intact_forces`). Dissipation ``dG_I = Y_I dD``,
``dG_II = Y_II dD`` with ``Y_I = kn <dn>^2 / 2``, ``Y_II = ks ds^2 / 2`` (trapezoidal in D
over a step); failure by eq 11, ``(G_I / GIc)^p + (G_II / GIIc)^p >= 1``, or ``D = 1``,
the elastic energy left ``(1 - D) Y`` added to G_I and G_II. A failed element keeps its
compression penalty on its node pairs, faded out by ``1 - W`` (the handover weight of
:func:`fdem.kernels.fragment_contact.handover`) and by the midline guard ``H``
(:func:`midline_guard`); with friction each pair stores ``w ks (ds - p)^2 / 2``, the
slip ``p`` returned onto ``ks |ds - p| <= mu kn <-dn>`` with the plastic work
``(1 - W) w mu kn <-dn> |dp|`` dissipated. The derivation and the readings of eqs 4-6:
``docs/theory.md``, *The cohesive law and its readings*.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import kernel, outlined
from .columns import (
    DAMAGE,
    DN0,
    DN_MAX,
    DNF,
    DS0,
    DS_MAX,
    DSF,
    EFFECTIVE,
    FADE0,
    FADE1,
    FAILED,
    FRICTION,
    G_I,
    G_II,
    GIC,
    GIIC,
    KN,
    KN_TN0,
    KS,
    KS_TS0,
    MU_KN_TS0,
    ONSET,
    POWER,
    SLIP_A,
    SLIP_B,
    TN0,
    TS0,
    W_F,
    Y_I,
    Y_II,
)
from .fragment_contact import handover
from .law import ABSENT, effective_onset, mode_damage, quads

__all__ = ["cohesive_block", "cohesive_element", "cohesive_elements",
           "cohesive_energy", "failed_face_gaps", "midline_guard", "onset_measure"]


@kernel
def _frame(xaa, yaa, xba, yba, xab, yab, xbb, ybb):
    """Current tangent and normal, the separations at the two node pairs, and the midline
    length ``|m|``."""
    tx = 0.5 * (xba + xbb - xaa - xab)
    ty = 0.5 * (yba + ybb - yaa - yab)
    length = math.sqrt(tx * tx + ty * ty)
    inverse = 1.0 / length
    tx *= inverse
    ty *= inverse
    nx = ty
    ny = -tx
    dax = xab - xaa
    day = yab - yaa
    dbx = xbb - xba
    dby = ybb - yba
    return (tx, ty, nx, ny, dax * nx + day * ny, dax * tx + day * ty,
            dbx * nx + dby * ny, dbx * tx + dby * ty, length)


@kernel
def _element_frame(k, x, side_a, side_b):
    a_a = side_a[k, 0]
    b_a = side_a[k, 1]
    a_b = side_b[k, 0]
    b_b = side_b[k, 1]
    return _frame(x[a_a, 0], x[a_a, 1], x[b_a, 0], x[b_a, 1], x[a_b, 0], x[a_b, 1],
                  x[b_b, 0], x[b_b, 1])


@kernel
def _pair_force(dn, ds, nx, ny, tx, ty, w, kn, ks):
    """Force on the side-A node of a pair of an element before onset (side B takes its
    negative): ``w (tn n + ts t)`` with ``tn = kn dn``, ``ts = ks ds`` (eqs 9-10, D = 0)."""
    tn = kn * dn
    ts = ks * ds
    return w * (tn * nx + ts * tx), w * (tn * ny + ts * ty)


@kernel
def _intact_forces(dn_a, ds_a, dn_b, ds_b, nx, ny, tx, ty, length, w, kn, ks, remaining):
    """Forces of an intact element past onset, ``-dE/dx`` of ``E = w sum_p psi_p`` at
    fixed damage.

    Returns ``(f_a, f_b, c)`` (x, y each): the force on node ``a_A`` is ``f_a + c``, on
    ``b_A`` ``f_b - c``, on ``a_B`` ``-f_a + c``, on ``b_B`` ``-f_b - c``. The pair force
    is ``f_p = w (tn_p n + ts_p t)`` with the tractions of eqs 9-10. The frame turns with
    the midline ``m``, ``d dn / dm = -ds n / |m|`` and ``d ds / dm = dn n / |m|``, which
    adds ``c = w sum_p (ts_p dn_p - tn_p ds_p) n / (2 |m|)`` on the pair-a nodes and its
    negative on the pair-b nodes (``dm / dx = -1/2`` and ``+1/2``). Without it the two
    pair forces, not parallel to their separations when ``kn != ks``, would exert the
    net torque ``w sum_p (kn_p - ks_p) dn_p ds_p``: a spinning prestressed fragment would
    gain or lose energy at a rate independent of the step.

    Before onset the solver leaves ``c`` out (its side-B nodes read the side-A rows
    negated, which saves writing half of its rows). Its torque there is
    ``w tn ts (1/ks - 1/kn)`` per pair, second order in tractions bounded by the onset
    surface (``tn <= tn0`` in tension, ``|ts| <= ts0 + mu_i <-tn>``); in the stability
    suite's fragmenting case where the turning frame mattered (a 1 mm disc,
    ``kn = 10 E/h``) the elements before onset did 5e-5 of the spurious power. An element
    locked in the elastic zone (onset with infinite onset separations,
    :attr:`fdem.Scene.elastic_zone`) is such an elastic spring too and keeps the pair
    forces: up to the first damage its run equals the plain one.
    """
    tn_a = kn * dn_a * (remaining if dn_a >= 0.0 else 1.0)
    ts_a = remaining * ks * ds_a
    tn_b = kn * dn_b * (remaining if dn_b >= 0.0 else 1.0)
    ts_b = remaining * ks * ds_b
    c = w * (ts_a * dn_a - tn_a * ds_a + ts_b * dn_b - tn_b * ds_b) / (2.0 * length)
    return (w * (tn_a * nx + ts_a * tx), w * (tn_a * ny + ts_a * ty),
            w * (tn_b * nx + ts_b * tx), w * (tn_b * ny + ts_b * ty), c * nx, c * ny)


@kernel
def midline_guard(length, reference):
    """``H`` of a failed element's penalty and ``dH/d|m|``: 0 below a midline of
    ``0.25 L_0`` (``reference``), 1 above ``0.5 L_0`` (module notes)."""
    return handover(length, 0.25 * reference, 0.5 * reference)


@kernel
def _failed_pair(dn, ds, sign, nx, ny, tx, ty, w, kn, ks, slip, twice_length, law, guard,
                 out, own_a, own_b, other_a, other_b):
    """Add the forces of one node pair of a failed element to ``out`` rows; return the
    pair's slip, the friction energy it dissipated in this update and ``(1 - W) E_0``.

    The pair stores ``E = H (1 - W(|d|)) E_0``, ``E_0 = w kn <-dn>^2 / 2`` (plus
    ``w ks (ds - p)^2 / 2`` with friction, ``p`` the slip after the Coulomb return), with
    ``W`` the handover weight of its separation
    (:func:`fdem.kernels.fragment_contact.handover`) and ``H`` the element's midline guard
    ``guard`` (:func:`midline_guard`). The forces at fixed ``H`` are ``-dE/dx`` exactly:
    ``dn = d . n`` and ``ds = d . t`` with the frame turning with the element's midline
    ``m``, so ``d dn / dm = -ds n / |m|`` and ``d ds / dm = dn n / |m|``, which puts
    ``+- ds / (2 |m|)`` of the normal force (``-+ dn / (2 |m|)`` of the tangential one,
    along ``n``) on all four nodes (``sign`` is +1 for pair a, -1 for pair b, whose nodes
    move ``m`` the other way); the fade adds ``-H W' E_0`` along ``d`` on the pair. The
    guard's own force, through ``|m|``, is the caller's.
    """
    mu = law[FRICTION]
    if (dn >= 0.0 and mu == 0.0) or guard == 0.0:
        return slip, 0.0, 0.0
    distance = math.sqrt(dn * dn + ds * ds)
    weight, slope = handover(distance, law[FADE0], law[FADE1])
    slope *= guard
    held = 0.0
    if dn < 0.0:
        held = (1.0 - weight) * 0.5 * w * kn * dn * dn
        c = -guard * (1.0 - weight) * w * kn * dn
        r = sign * ds / twice_length
        out[own_a, 0] += c * (r - 1.0) * nx
        out[own_a, 1] += c * (r - 1.0) * ny
        out[own_b, 0] += c * (r + 1.0) * nx
        out[own_b, 1] += c * (r + 1.0) * ny
        out[other_a, 0] -= c * r * nx
        out[other_a, 1] -= c * r * ny
        out[other_b, 0] -= c * r * nx
        out[other_b, 1] -= c * r * ny
        if slope != 0.0:
            # d|d| / dx_A = -d / |d| (d = x_B - x_A): the fade pushes the pair apart
            push = slope * 0.5 * w * kn * dn * dn / distance
            out[own_a, 0] -= push * (dn * nx + ds * tx)
            out[own_a, 1] -= push * (dn * ny + ds * ty)
            out[own_b, 0] += push * (dn * nx + ds * tx)
            out[own_b, 1] += push * (dn * ny + ds * ty)
    if mu == 0.0:
        return slip, 0.0, held
    # Coulomb return: the trial traction ks (ds - p) back onto the cone of radius
    # mu kn <-dn>
    trial = ks * (ds - slip)
    cap = mu * kn * max(-dn, 0.0)
    dissipated = 0.0
    if abs(trial) > cap:
        limited = math.copysign(cap, trial)
        # plastic work: the cap times the slip increment (H (1 - W) of it, as E)
        dissipated = guard * (1.0 - weight) * w * cap * (abs(trial) - cap) / ks
        slip = ds - limited / ks
        trial = limited
    if trial == 0.0:
        return slip, dissipated, held
    held += (1.0 - weight) * 0.5 * w * trial * trial / ks
    c = -guard * (1.0 - weight) * w * trial
    q = sign * dn / twice_length
    out[own_a, 0] -= c * (tx + q * nx)
    out[own_a, 1] -= c * (ty + q * ny)
    out[own_b, 0] += c * (tx - q * nx)
    out[own_b, 1] += c * (ty - q * ny)
    out[other_a, 0] += c * q * nx
    out[other_a, 1] += c * q * ny
    out[other_b, 0] += c * q * nx
    out[other_b, 1] += c * q * ny
    if slope != 0.0:
        push = slope * 0.5 * w * trial * trial / (ks * distance)
        out[own_a, 0] -= push * (dn * nx + ds * tx)
        out[own_a, 1] -= push * (dn * ny + ds * ty)
        out[own_b, 0] += push * (dn * nx + ds * tx)
        out[own_b, 1] += push * (dn * ny + ds * ty)
    return slip, dissipated, held


@kernel
def _update_element(k, x, side_a, side_b, weights, law, state, out, base, stride):
    """Update the damage of element ``k`` and write its nodal forces; 1 if it failed now.

    ``out[base + r stride]`` receives the force on node ``r`` of ``a_A, b_A, a_B, b_B``
    (forces acting on the nodes, not resisting forces).
    """
    kn = law[KN]
    ks = law[KS]
    a_a = side_a[k, 0]
    b_a = side_a[k, 1]
    a_b = side_b[k, 0]
    b_b = side_b[k, 1]
    tx, ty, nx, ny, dn_a, ds_a, dn_b, ds_b, length = _frame(
        x[a_a, 0], x[a_a, 1], x[b_a, 0], x[b_a, 1], x[a_b, 0], x[a_b, 1], x[b_b, 0], x[b_b, 1])
    failed_now = 0
    if state[k, FAILED] == 0.0:
        dn = 0.5 * (dn_a + dn_b)
        ds = 0.5 * (ds_a + ds_b)
        dn_pos = max(dn, 0.0)
        ds_abs = abs(ds)
        if state[k, ONSET] == 0.0:
            q = quads(dn, ds, law[KN_TN0], law[KS_TS0], law[MU_KN_TS0])
            if q >= 1.0:
                r = 1.0 / math.sqrt(q)
                state[k, ONSET] = 1.0
                dn0 = dn_pos * r
                ds0 = ds_abs * r
                if law[EFFECTIVE] != 0.0:
                    state[k, DN0], state[k, DS0] = effective_onset(
                        dn0, ds0, kn, ks, law[GIC], law[GIIC], law[POWER])
                    state[k, DN_MAX] = math.sqrt(dn_pos * dn_pos + ds_abs * ds_abs)
                else:
                    # a component at round-off level is an absent mode (see notes)
                    state[k, DN0] = 0.0 if dn0 < ABSENT * law[TN0] / kn else dn0
                    state[k, DS0] = 0.0 if ds0 < ABSENT * law[TS0] / ks else ds0
                    state[k, DN_MAX] = dn_pos
                    state[k, DS_MAX] = ds_abs
        damage_old = state[k, DAMAGE]
        if state[k, ONSET] != 0.0:
            if law[EFFECTIVE] != 0.0:
                state[k, DN_MAX] = max(state[k, DN_MAX],
                                       math.sqrt(dn_pos * dn_pos + ds_abs * ds_abs))
                damage = mode_damage(state[k, DN_MAX], state[k, DN0], state[k, DS0])
            else:
                state[k, DN_MAX] = max(state[k, DN_MAX], dn_pos)
                state[k, DS_MAX] = max(state[k, DS_MAX], ds_abs)
                d_n = mode_damage(state[k, DN_MAX], state[k, DN0], law[DNF])
                d_s = mode_damage(state[k, DS_MAX], state[k, DS0], law[DSF])
                damage = min(1.0, math.sqrt(d_n * d_n + d_s * d_s))
            if damage > damage_old:
                state[k, DAMAGE] = damage
        # Y is kept from the onset on (before it D does not change); at the onset step
        # the trapezoid in D starts from the current Y
        y_i = 0.0
        y_ii = 0.0
        if state[k, ONSET] != 0.0:
            pa = max(dn_a, 0.0)
            pb = max(dn_b, 0.0)
            y_i = 0.25 * kn * (pa * pa + pb * pb)
            y_ii = 0.25 * ks * (ds_a * ds_a + ds_b * ds_b)
            if damage_old == 0.0 and state[k, Y_I] == 0.0 and state[k, Y_II] == 0.0:
                state[k, Y_I] = y_i
                state[k, Y_II] = y_ii
        increment = state[k, DAMAGE] - damage_old
        if increment > 0.0:
            state[k, G_I] += 0.5 * (y_i + state[k, Y_I]) * increment
            state[k, G_II] += 0.5 * (y_ii + state[k, Y_II]) * increment
            # eq 11 can only become true when G_I or G_II grew
            ratio_i = state[k, G_I] / law[GIC]
            ratio_ii = state[k, G_II] / law[GIIC]
            if law[POWER] == 2.0:
                criterion = ratio_i * ratio_i + ratio_ii * ratio_ii
            else:
                criterion = ratio_i ** law[POWER] + ratio_ii ** law[POWER]
            if state[k, DAMAGE] >= 1.0 or criterion >= 1.0:
                # the elastic energy (1 - D) Y the element still holds goes with it
                state[k, G_I] += (1.0 - state[k, DAMAGE]) * y_i
                state[k, G_II] += (1.0 - state[k, DAMAGE]) * y_ii
                state[k, FAILED] = 1.0
                state[k, DAMAGE] = 1.0
                # friction between the faces starts from the separation at failure
                state[k, SLIP_A] = ds_a
                state[k, SLIP_B] = ds_b
                failed_now = 1
        if state[k, ONSET] != 0.0:
            state[k, Y_I] = y_i
            state[k, Y_II] = y_ii
    remaining = 1.0 - state[k, DAMAGE]
    w = weights[k]
    if state[k, FAILED] != 0.0:
        for r in range(4):
            out[base + r * stride, 0] = 0.0
            out[base + r * stride, 1] = 0.0
        guard, guard_slope = midline_guard(length, 2.0 * w)
        state[k, SLIP_A], lost_a, held_a = _failed_pair(
            dn_a, ds_a, 1.0, nx, ny, tx, ty, w, kn, ks, state[k, SLIP_A], 2.0 * length, law,
            guard, out, base, base + 2 * stride, base + stride, base + 3 * stride)
        state[k, SLIP_B], lost_b, held_b = _failed_pair(
            dn_b, ds_b, -1.0, nx, ny, tx, ty, w, kn, ks, state[k, SLIP_B], 2.0 * length, law,
            guard, out, base + stride, base + 3 * stride, base, base + 2 * stride)
        if law[FRICTION] != 0.0:
            state[k, W_F] += lost_a + lost_b
        if guard_slope != 0.0 and held_a + held_b > 0.0:
            # E = H(|m|) (held_a + held_b): -H' (held_a + held_b) d|m|/dx, with
            # m = (x_bA + x_bB - x_aA - x_aB) / 2, so d|m|/dx is -t/2 on pair a's nodes
            # and t/2 on pair b's
            f = 0.5 * guard_slope * (held_a + held_b)
            for r, sign in ((0, 1.0), (2, 1.0), (1, -1.0), (3, -1.0)):
                out[base + r * stride, 0] += sign * f * tx
                out[base + r * stride, 1] += sign * f * ty
    else:
        fax, fay, fbx, fby, cx, cy = _intact_forces(dn_a, ds_a, dn_b, ds_b, nx, ny, tx, ty,
                                                    length, w, kn, ks, remaining)
        if state[k, ONSET] == 0.0 or state[k, DN0] == math.inf:
            # before onset (and locked in the elastic zone, an elastic spring as before
            # onset): the pair forces alone, as the solver's linear pass
            cx = 0.0
            cy = 0.0
        out[base, 0] = fax + cx
        out[base, 1] = fay + cy
        out[base + stride, 0] = fbx - cx
        out[base + stride, 1] = fby - cy
        out[base + 2 * stride, 0] = cx - fax
        out[base + 2 * stride, 1] = cy - fay
        out[base + 3 * stride, 0] = -fbx - cx
        out[base + 3 * stride, 1] = -fby - cy
    return failed_now


@outlined
def cohesive_elements(start, stop, x, side_a, side_b, weights, law, state, out, row):
    """Update the damage of elements ``start <= k < stop`` and write their nodal forces.

    ``out[row + 4 k : row + 4 k + 4]`` receives the forces on nodes ``a_A, b_A, a_B, b_B``
    of element ``k`` (forces acting on the nodes, not resisting forces). Returns the
    number of elements that failed in this call.
    """
    failed = 0
    for k in range(start, stop):
        failed += _update_element(k, x, side_a, side_b, weights, law, state, out, row + 4 * k, 1)
    return failed


@outlined
def cohesive_block(start, stop, x, side_a, side_b, weights, law, state, active, out, row,
                   work):
    """:func:`cohesive_elements` for ``start <= k < stop`` in the solver's component-major
    layout: ``x`` is (2, n) and ``out[d, row + r n_k + k]`` receives component d of the
    force on node r of element k (``n_k`` elements).
    An element before onset writes only its side-A rows 0-1, which its side-B nodes
    read negated (:attr:`fdem.Scene.force_table`); past onset it writes all four (the
    turning frame makes side B's forces differ from minus side A's, :func:`_intact_forces`),
    and the solver then points its side-B nodes at rows 2-3.

    An element before onset whose QUADS measure stays below 1 is linear, ``t = K d``:
    after gathering the node coordinates into rows 0-7 of the block-sized scratch
    ``work`` (9, >= stop - start; it stays in the L1 cache), one pass computes its forces
    and the measure (row 8) on consecutive entries only (SIMD lanes);
    the elements past onset or reaching it are then updated one by one by the full law,
    which overwrites their forces. ``active[k]`` (int8) is 1 once element k is past onset
    (it mirrors ``state[k, onset]`` in a compact array, so that the pass that picks the
    elements for the full law does not stream the whole state). The results equal
    :func:`cohesive_elements` exactly. Returns the numbers of elements that failed and
    that reached onset in this call.
    """
    n = side_a.shape[0]
    kn = law[KN]
    ks = law[KS]
    kn_tn0 = law[KN_TN0]
    ks_ts0 = law[KS_TS0]
    mu_kn_ts0 = law[MU_KN_TS0]
    positions = work[:8]
    measure = work[8]
    for k in range(start, stop):
        for j in range(2):
            i = side_a[k, j]
            positions[2 * j, k - start] = x[0, i]
            positions[2 * j + 1, k - start] = x[1, i]
            i = side_b[k, j]
            positions[4 + 2 * j, k - start] = x[0, i]
            positions[5 + 2 * j, k - start] = x[1, i]
    # unsigned indices and rows of length n (see fdem.kernels.triangle.triangle_block)
    first = np.uint64(start)
    out_x = out[0, row:row + 4 * n].reshape((4, n))
    out_y = out[1, row:row + 4 * n].reshape((4, n))
    for j in range(np.uint64(stop - start)):
        k = first + j
        tx, ty, nx, ny, dn_a, ds_a, dn_b, ds_b, length = _frame(
            positions[0, j], positions[1, j], positions[2, j], positions[3, j],
            positions[4, j], positions[5, j], positions[6, j], positions[7, j])
        dn = 0.5 * (dn_a + dn_b)
        ds = 0.5 * (ds_a + ds_b)
        measure[j] = quads(dn, ds, kn_tn0, ks_ts0, mu_kn_ts0)
        w = weights[k]
        fx, fy = _pair_force(dn_a, ds_a, nx, ny, tx, ty, w, kn, ks)
        out_x[0, k] = fx
        out_y[0, k] = fy
        fx, fy = _pair_force(dn_b, ds_b, nx, ny, tx, ty, w, kn, ks)
        out_x[1, k] = fx
        out_y[1, k] = fy
    failed = 0
    onsets = 0
    rows = out.T
    nodes = x.T
    for k in range(start, stop):
        if active[k] != 0 or measure[k - start] >= 1.0:
            failed += _update_element(k, nodes, side_a, side_b, weights, law, state, rows,
                                      row + k, n)
            if active[k] == 0 and state[k, ONSET] != 0.0:
                active[k] = 1
                onsets += 1
    return failed, onsets


@kernel
def cohesive_element(k, x, side_a, side_b, weights, law, state, out, row):
    """Element ``k`` alone, forces to ``out[row : row + 4]``; 1 if it failed now."""
    return cohesive_elements(k, k + 1, x, side_a, side_b, weights, law, state, out, row - 4 * k)


@kernel
def cohesive_energy(k, x, side_a, side_b, weights, law, state):
    """Elastic energy stored in element ``k``: ``w sum_p psi_p`` (see module notes)."""
    tx, ty, nx, ny, dn_a, ds_a, dn_b, ds_b, length = _element_frame(k, x, side_a, side_b)
    kn = law[KN]
    ks = law[KS]
    remaining = 1.0 - state[k, DAMAGE]
    broken = state[k, FAILED] != 0.0
    guard = midline_guard(length, 2.0 * weights[k])[0] if broken else 1.0
    energy = 0.0
    for dn, ds, slip in ((dn_a, ds_a, state[k, SLIP_A]), (dn_b, ds_b, state[k, SLIP_B])):
        if broken:
            if dn < 0.0 or law[FRICTION] != 0.0:
                weight = handover(math.sqrt(dn * dn + ds * ds), law[FADE0], law[FADE1])[0]
                if dn < 0.0:
                    energy += guard * (1.0 - weight) * 0.5 * kn * dn * dn
                if law[FRICTION] != 0.0:
                    # the tangential spring of friction
                    energy += guard * (1.0 - weight) * 0.5 * ks * (ds - slip) * (ds - slip)
        elif dn >= 0.0:
            energy += remaining * (0.5 * kn * dn * dn + 0.5 * ks * ds * ds)
        else:
            energy += 0.5 * kn * dn * dn + remaining * 0.5 * ks * ds * ds
    return weights[k] * energy


@outlined
def onset_measure(x, side_a, side_b, law, state):
    """Largest QUADS measure (eq 3, :func:`quads`) over the elements, at the
    mid-element separation; 1 for an element past onset (damaged or failed), 0 without
    elements. Onset happens where it reaches 1."""
    largest = 0.0
    for k in range(side_a.shape[0]):
        if state[k, ONSET] != 0.0:
            return 1.0
        tx, ty, nx, ny, dn_a, ds_a, dn_b, ds_b, _ = _element_frame(k, x, side_a, side_b)
        largest = max(largest, quads(0.5 * (dn_a + dn_b), 0.5 * (ds_a + ds_b), law[KN_TN0],
                                     law[KS_TS0], law[MU_KN_TS0]))
    return largest


@kernel
def failed_face_gaps(x, side_a, side_b, weights, state, reach):
    """Deepest overlap ``max <-dn>`` of the node pairs of failed elements whose faces
    still face each other (a midline guard of 1, ``|m| >= L_0 / 2``, and ``|ds| < L_0 /
    2``) and that the penalty alone holds (``|d| < reach``, the start of the handover
    window), and their largest slip ``max |ds| / L_0`` (0, 0 if none failed).

    Beyond the window fragment contact is on and measures the overlap itself. A guard
    below 1 means the faces have opened by more than 120 degrees about one pair, like a
    hinge, so that the other pair is far apart and fragment contact between the two
    triangles is on; ``dn`` in the turned frame of the shrunk midline is then no overlap
    (the hinge pair's copies 0.135 h apart read as 0.128 h deep)."""
    overlap = 0.0
    slip = 0.0
    for k in range(len(side_a)):
        if state[k, FAILED] == 0.0:
            continue
        tx, ty, nx, ny, dn_a, ds_a, dn_b, ds_b, length = _element_frame(k, x, side_a, side_b)
        if midline_guard(length, 2.0 * weights[k])[0] >= 1.0:
            if abs(ds_a) < weights[k] and dn_a * dn_a + ds_a * ds_a < reach * reach:
                overlap = max(overlap, -dn_a)
            if abs(ds_b) < weights[k] and dn_b * dn_b + ds_b * ds_b < reach * reach:
                overlap = max(overlap, -dn_b)
        slip = max(slip, max(abs(ds_a), abs(ds_b)) / (2.0 * weights[k]))
    return overlap, slip

