"""Potential contact between fragments: triangles with free faces pressed into each other
and into the triangles near them (numba kernels).

Notes
-----
Munjiza's distance potential (Munjiza 2004; the geometry in :mod:`fdem.kernels.overlap`).
A contactor triangle ``c`` overlapping a target ``t`` stores

    Phi_ct = k_t integral over (c & t) of phi_t dA + k_v sum_(P in c, inside t) d(P)^2 / 2,

``phi_t = 3 min_j lambda_j``, ``k_t = f kn hbar_t / 2`` (``f`` the face factor, ``hbar_t``
the mean distance from an edge of ``t`` to its centroid), ``k_v = gamma k_t`` (``gamma``
the corner factor) and ``d`` a node's depth. The forces are the exact derivatives
(energy, linear and angular momentum kept):

- contactor node ``a``: ``f_a = -k_t sum_e L_e integral_0^1 phi_t N_a ds n_e`` over the
  edges ``e`` of ``c`` at ``a`` inside ``t``;
- target node ``j``: ``f_j = k_t sum_e L_e integral phi_t lambda_j ds n_e
  - (U_ct / A_t) dA_t / dx_j``;
- the corner term along each edge normal through the node and its foot, with
  ``dd/dd_j = (d / d_j)^2``.

Every pair is taken both ways. Handover: triangles that share corners of the original
mesh store ``E = W Phi + (1 - W) B(Phi)``, ``W(s)`` the smooth step of :func:`handover`
over the largest distance ``s`` of the copies of a shared corner (the edge window for an
edge, the corner window for one corner), ``B = Phi_0 b(Phi / Phi_0)`` with ``b(r) = 0`` up
to 1, ``(r - 1)^2 / 2`` up to 2, ``r - 3/2`` beyond (:func:`beyond`; ``Phi_0`` the pair's
``OFFSET``, set when its fan of intact cohesive elements splits, infinite otherwise), so
the forces are ``-(W + (1 - W) B') dPhi/dx - W' (Phi - B) ds/dx``. Friction: each face in
a target carries ``F_n = k_t L (I_1 + I_2)`` and a tangential spring ``T <- T + k_s v_t dt``,
``k_s = F_n / depth``, returned onto ``|T| <= mu F_n`` (the plastic work dissipated). The
derivation and why each piece is there: ``docs/theory.md``, *Fragment contact*.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import kernel, outlined
from .columns import (
    OFFSET,
    STIFFNESS0,
    TENSION0,
)
from .overlap import (
    edge_distance,
    edge_integrals,
    overlap_integral,
    triangle_corners,
    vertex_depth,
    vertex_energy,
)

__all__ = ["beyond", "fragment_contact", "fragment_energy", "handover", "pair_potentials",
           "spring_energy"]


@kernel
def handover(s, s0, s1):
    """Smooth step ``W = u^2 (3 - 2 u)``, ``u = (s - s0) / (s1 - s0)`` clipped to [0, 1],
    and its slope ``dW/ds``."""
    if s <= s0:
        return 0.0, 0.0
    if s >= s1:
        return 1.0, 0.0
    u = (s - s0) / (s1 - s0)
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u) / (s1 - s0)


@kernel
def _pair_weight(x, copies, p, window):
    """Handover weight of pair ``p``, its slope, and the copies (node of the target, node
    of the contactor) of the shared corner farthest apart, with their distance (-1 nodes:
    none). ``copies[p]`` holds the copies of the corners the two triangles share
    (:func:`shared_copies`); ``window`` is ``(s0, s1, c0, c1)``: pairs that share an edge
    fade in over ``(s0, s1)``, those that share one corner only over ``(c0, c1)``."""
    far = -1.0
    ni = -1
    no = -1
    shared = 0
    for q in range(2):
        i = copies[p, 2 * q]
        if i < 0:
            break
        o = copies[p, 2 * q + 1]
        shared += 1
        # a square root, not math.hypot: glibc's careful hypot costs as much as the rest
        # of a held pair's visit
        dx = x[i, 0] - x[o, 0]
        dy = x[i, 1] - x[o, 1]
        d = math.sqrt(dx * dx + dy * dy)
        if d > far:
            far = d
            ni = i
            no = o
    if ni < 0:
        return 1.0, 0.0, -1, -1, 0.0
    if shared == 1:
        weight, slope = handover(far, window[2], window[3])
    else:
        weight, slope = handover(far, window[0], window[1])
    return weight, slope, ni, no, far


@kernel
def _held(springs, p, e):
    """``T^2 / (2 k_s)`` of spring ``e`` of pair ``p`` (0 if unloaded, ``k_s = 0``)."""
    stiffness = springs[p, STIFFNESS0 + e]
    if stiffness > 0.0:
        tension = springs[p, TENSION0 + e]
        return 0.5 * tension * tension / stiffness
    return 0.0


@kernel
def _drop_spring(springs, p, e):
    """Set spring ``e`` of pair ``p`` to 0; return the energy it held."""
    held = _held(springs, p, e)
    springs[p, TENSION0 + e] = 0.0
    springs[p, STIFFNESS0 + e] = 0.0
    return held


@kernel
def _face_friction(v, dt, mu, k, ax, ay, bx, by, depth, na, nb, t0, t1, t2, i1, i2, j1, j2,
                   j3, springs, p, e, friction):
    """Load the tangential spring of face ``e`` (``a -> b``) of pair ``p`` by the face's
    sliding in its target (nodes ``t0, t1, t2``), return it onto the Coulomb cone and add
    its forces to ``friction`` (module notes). Returns the energy dissipated."""
    total = i1 + i2
    if total <= 0.0:
        return _drop_spring(springs, p, e)
    length = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2)
    ex = (bx - ax) / length
    ey = (by - ay) / length
    normal = k * length * total
    stiffness = normal / depth
    wa = i1 / total
    wb = i2 / total
    w0 = j1 / total
    w1 = j2 / total
    w2 = j3 / total
    slide = ((wa * v[na, 0] + wb * v[nb, 0] - w0 * v[t0, 0] - w1 * v[t1, 0] - w2 * v[t2, 0])
             * ex
             + (wa * v[na, 1] + wb * v[nb, 1] - w0 * v[t0, 1] - w1 * v[t1, 1] - w2 * v[t2, 1])
             * ey)
    tension = springs[p, TENSION0 + e] + stiffness * slide * dt
    cap = mu * normal
    dissipated = 0.0
    if abs(tension) > cap:
        dissipated = cap * (abs(tension) - cap) / stiffness
        tension = math.copysign(cap, tension)
    springs[p, TENSION0 + e] = tension
    springs[p, STIFFNESS0 + e] = stiffness
    fx = -tension * ex
    fy = -tension * ey
    friction[na, 0] += wa * fx
    friction[na, 1] += wa * fy
    friction[nb, 0] += wb * fx
    friction[nb, 1] += wb * fy
    friction[t0, 0] -= w0 * fx
    friction[t0, 1] -= w0 * fy
    friction[t1, 0] -= w1 * fx
    friction[t1, 1] -= w1 * fy
    friction[t2, 0] -= w2 * fx
    friction[t2, 1] -= w2 * fy
    return dissipated


@kernel
def beyond(potential, offset):
    """``B(Phi)`` and ``dB/dPhi`` of a pair with the offset ``Phi_0`` (module notes): 0
    below the offset (and for an infinite one), ``Phi`` for a zero one."""
    if offset <= 0.0:
        return potential, 1.0
    r = potential / offset
    if r <= 1.0:
        return 0.0, 0.0
    if r < 2.0:
        return 0.5 * offset * (r - 1.0) ** 2, r - 1.0
    return potential - 1.5 * offset, 1.0


@kernel
def _apart(cc, tc):
    """True if the boxes of the triangles ``cc`` and ``tc`` ((3, 2)) do not meet."""
    for d in range(2):
        if (max(cc[0, d], max(cc[1, d], cc[2, d])) < min(tc[0, d], min(tc[1, d], tc[2, d]))
                or min(cc[0, d], min(cc[1, d], cc[2, d]))
                > max(tc[0, d], max(tc[1, d], tc[2, d]))):
            return True
    return False


@kernel
def _separated(cc, tc):
    """True if a line along an edge of ``cc`` or ``tc`` ((3, 2)) strictly separates the
    two triangles: two convex polygons are disjoint if and only if the normal of one of
    their edges separates them. A separated pair has no overlap, no contactor edge and no
    contactor corner inside the target, so it adds nothing; most pairs whose boxes meet
    are such (neighbours across an opened crack), and this test costs a fraction of the
    edge integrals it saves them."""
    for k in range(6):
        a = cc if k < 3 else tc
        e = k % 3
        nx = a[(e + 1) % 3, 1] - a[e, 1]
        ny = a[e, 0] - a[(e + 1) % 3, 0]
        lo_c = hi_c = cc[0, 0] * nx + cc[0, 1] * ny
        lo_t = hi_t = tc[0, 0] * nx + tc[0, 1] * ny
        for j in range(1, 3):
            pc = cc[j, 0] * nx + cc[j, 1] * ny
            pt = tc[j, 0] * nx + tc[j, 1] * ny
            lo_c = min(lo_c, pc)
            hi_c = max(hi_c, pc)
            lo_t = min(lo_t, pt)
            hi_t = max(hi_t, pt)
        if hi_c < lo_t or hi_t < lo_c:
            return True
    return False


@kernel
def _potential(cc, tc, kt, kv, scratch):
    """``Phi = k_t U + k_v V`` of the contactor ``cc`` in the target ``tc`` ((3, 2))."""
    total = kt * overlap_integral(cc, tc, scratch)
    if kv > 0.0:
        total += kv * vertex_energy(cc, tc)
    return total


@outlined
def fragment_contact(x, pairs, triangles, copies, stiffness, window, force, v, dt, mu,
                     state, friction):
    """Add the forces of the contact ``pairs`` (contactor, target) to ``force`` (n, 2).

    ``stiffness[t]`` holds the target's ``(k_t, k_v)``, ``copies[p]`` the copies of the
    corners pair ``p`` shares (:func:`shared_copies`) and ``window`` the handover windows
    ``(s0, s1, c0, c1)`` (module notes). ``state`` (pairs, 7) holds each pair's tangential
    springs (the tensions ``T`` of its three contactor faces, then their stiffnesses
    ``k_s``) and its ``OFFSET`` ``Phi_0`` (infinite unless the fan around its shared corner
    has split, module notes). With ``mu > 0`` the springs are updated (module notes; ``v``
    the half-step velocities, ``dt`` the step) and their forces added to ``friction``
    (n, 2). Returns the deepest penetration of a contactor edge into its target (distance
    from the target's nearest edge) among pairs in contact, and the energy friction
    dissipated. Pairs are visited in their stored order, so the sums do not depend on
    threads.
    """
    deepest = 0.0
    dissipated = 0.0
    tc = np.empty((3, 2))
    cc = np.empty((3, 2))
    points = np.empty(8)
    polygons = np.empty((4, 12))
    for p in range(len(pairs)):
        c = pairs[p, 0]
        t = pairs[p, 1]
        # most candidates are held (a closed handover, no offset) or apart (their boxes
        # do not meet, or an edge line separates them): they are skipped before and
        # after reading the corners
        weight, slope, ni, no, far = _pair_weight(x, copies, p, window)
        held = weight == 0.0 and state[p, OFFSET] == math.inf
        apart = False
        if not held:
            triangle_corners(x, triangles, t, tc)
            triangle_corners(x, triangles, c, cc)
            apart = _apart(cc, tc) or _separated(cc, tc)
        # the multiplier of the potential's gradient, and what the fade's slope multiplies
        gain = weight
        faded = -1.0
        if not (held or apart) and weight < 1.0 and state[p, OFFSET] < math.inf:
            potential = _potential(cc, tc, stiffness[t, 0], stiffness[t, 1], polygons)
            part, slope_b = beyond(potential, state[p, OFFSET])
            gain = weight + (1.0 - weight) * slope_b
            faded = potential - part
        if held or apart or gain == 0.0:
            if mu > 0.0:
                for e in range(3):
                    dissipated += _drop_spring(state, p, e)
            continue
        k = gain * stiffness[t, 0]
        fx0 = 0.0
        fy0 = 0.0
        fx1 = 0.0
        fy1 = 0.0
        fx2 = 0.0
        fy2 = 0.0
        touched = False
        for e in range(3):
            a = e
            b = (e + 1) % 3
            i1, i2, j1, j2, j3, depth = edge_integrals(
                cc[a, 0], cc[a, 1], cc[b, 0], cc[b, 1], tc[0, 0], tc[0, 1], tc[1, 0],
                tc[1, 1], tc[2, 0], tc[2, 1], points)
            if depth <= 0.0:
                if mu > 0.0:
                    dissipated += _drop_spring(state, p, e)
                continue
            touched = True
            deepest = max(deepest, depth)
            # k L n with n the outward normal (dy, -dx) / L: the length cancels
            kx = k * (cc[b, 1] - cc[a, 1])
            ky = -k * (cc[b, 0] - cc[a, 0])
            na = triangles[c, a]
            nb = triangles[c, b]
            force[na, 0] -= kx * i1
            force[na, 1] -= ky * i1
            force[nb, 0] -= kx * i2
            force[nb, 1] -= ky * i2
            fx0 += kx * j1
            fy0 += ky * j1
            fx1 += kx * j2
            fy1 += ky * j2
            fx2 += kx * j3
            fy2 += ky * j3
            if mu > 0.0:
                dissipated += _face_friction(
                    v, dt, mu, k, cc[a, 0], cc[a, 1], cc[b, 0], cc[b, 1], depth, na, nb,
                    triangles[t, 0], triangles[t, 1], triangles[t, 2], i1, i2, j1, j2, j3,
                    state, p, e, friction)
        if not touched:
            continue
        # the vertex term: E = k_v d^2 / 2 for each contactor node inside the target
        vertex = 0.0
        kv = gain * stiffness[t, 1]
        if kv > 0.0:
            for a in range(3):
                d = vertex_depth(cc[a, 0], cc[a, 1], tc)
                if d <= 0.0:
                    continue
                vertex += 0.5 * stiffness[t, 1] * d * d
                na = triangles[c, a]
                for j in range(3):
                    dj, s, nx, ny = edge_distance(cc[a, 0], cc[a, 1], tc, j)
                    # dd/dd_j = (d / d_j)^2; dd_j/dP = n, dd_j/dt_j = -(1 - s) n and
                    # dd_j/dt_(j+1) = -s n
                    f = kv * d * (d / dj) ** 2
                    nj = triangles[t, j]
                    nm = triangles[t, (j + 1) % 3]
                    force[na, 0] -= f * nx
                    force[na, 1] -= f * ny
                    force[nj, 0] += (1.0 - s) * f * nx
                    force[nj, 1] += (1.0 - s) * f * ny
                    force[nm, 0] += s * f * nx
                    force[nm, 1] += s * f * ny
        # the area term of the target's derivative: -(U / A) dA / dx_j
        area2 = ((tc[1, 0] - tc[0, 0]) * (tc[2, 1] - tc[0, 1])
                 - (tc[2, 0] - tc[0, 0]) * (tc[1, 1] - tc[0, 1]))
        overlap = overlap_integral(cc, tc, polygons)
        scale = -k * overlap / area2
        if slope != 0.0:
            # -dE/dx through W(s): s is the distance between the copies ni and no
            if faded < 0.0:
                faded = stiffness[t, 0] * overlap + vertex
            push = slope * faded / far
            ux = x[ni, 0] - x[no, 0]
            uy = x[ni, 1] - x[no, 1]
            force[ni, 0] -= push * ux
            force[ni, 1] -= push * uy
            force[no, 0] += push * ux
            force[no, 1] += push * uy
        t0 = triangles[t, 0]
        t1 = triangles[t, 1]
        t2 = triangles[t, 2]
        # d(2A)/dx_j = (y_k - y_l, x_l - x_k) for (j, k, l) counter-clockwise
        force[t0, 0] += fx0 + scale * (tc[1, 1] - tc[2, 1])
        force[t0, 1] += fy0 + scale * (tc[2, 0] - tc[1, 0])
        force[t1, 0] += fx1 + scale * (tc[2, 1] - tc[0, 1])
        force[t1, 1] += fy1 + scale * (tc[0, 0] - tc[2, 0])
        force[t2, 0] += fx2 + scale * (tc[0, 1] - tc[1, 1])
        force[t2, 1] += fy2 + scale * (tc[1, 0] - tc[0, 0])
    return deepest, dissipated


@outlined
def fragment_energy(x, pairs, triangles, copies, stiffness, window, state):
    """``sum over pairs of W Phi + (1 - W) B(Phi)`` with ``Phi = k_t U_ct + k_v V_ct``
    (J per unit thickness; ``stiffness`` (n, 2) holds ``k_t`` and ``k_v`` per target,
    ``state[:, OFFSET]`` the pairs' ``Phi_0``; module notes)."""
    total = 0.0
    tc = np.empty((3, 2))
    cc = np.empty((3, 2))
    polygons = np.empty((4, 12))
    for p in range(len(pairs)):
        c = pairs[p, 0]
        t = pairs[p, 1]
        weight = _pair_weight(x, copies, p, window)[0]
        if weight == 0.0 and state[p, OFFSET] == math.inf:
            continue
        triangle_corners(x, triangles, t, tc)
        triangle_corners(x, triangles, c, cc)
        if _apart(cc, tc) or _separated(cc, tc):
            continue
        potential = _potential(cc, tc, stiffness[t, 0], stiffness[t, 1], polygons)
        total += weight * potential
        if weight < 1.0 and state[p, OFFSET] < math.inf:
            total += (1.0 - weight) * beyond(potential, state[p, OFFSET])[0]
    return total


@outlined
def pair_potentials(x, pairs, triangles, stiffness, out):
    """``out[p] = Phi = k_t U + k_v V`` of each pair, unweighted (module notes)."""
    tc = np.empty((3, 2))
    cc = np.empty((3, 2))
    polygons = np.empty((4, 12))
    for p in range(len(pairs)):
        triangle_corners(x, triangles, pairs[p, 1], tc)
        triangle_corners(x, triangles, pairs[p, 0], cc)
        out[p] = _potential(cc, tc, stiffness[pairs[p, 1], 0], stiffness[pairs[p, 1], 1],
                            polygons)


@outlined
def spring_energy(state):
    """``sum T^2 / (2 k_s)`` over the loaded tangential springs of the pairs' faces (the
    pairs' state (pairs, 7), :func:`fragment_contact`; J per unit thickness)."""
    total = 0.0
    for p in range(len(state)):
        for e in range(3):
            total += _held(state, p, e)
    return total
