"""Potential contact between fragments: triangles with free faces pressed into each other
and into the triangles near them (numba kernels).

Notes
-----
Munjiza's distance potential. Each target triangle ``t`` carries
``phi_t(P) = 3 min_j lambda_j(P)`` (``lambda_j`` its barycentric coordinates): 1 at the
centroid, 0 on its edges, linear in each of the three sub-triangles between the centroid
and an edge. A contactor triangle ``c`` overlapping ``t`` stores

    U_ct = k_t integral over (c & t) of phi_t dA,

computed exactly (:func:`overlap_energy`: ``c`` clipped to each sub-triangle, on which
``phi_t`` is linear, so the integral is the clipped area times ``phi_t`` at its
centroid). The forces are its exact derivatives (so the pair conserves energy, and
linear and angular momentum):

- contactor node ``a``: ``f_a = -k_t sum over the edges e of c at a of L_e integral_0^1
  phi_t N_a ds n_e`` (the shape derivative of a domain integral: only the part of the
  contactor's boundary inside ``t`` moves the overlap; ``N_a`` the edge's linear shape
  function, ``n_e`` its outward normal);
- target node ``j``: ``f_j = k_t sum_e L_e integral phi_t lambda_j ds n_e
  - (U_ct / A_t) dA_t / dx_j`` (in the target's barycentric frame ``phi_t`` is fixed;
  moving node ``j`` moves the contactor's boundary relative to that frame by
  ``-lambda_j dx_j`` and scales the area).

Along an edge ``phi_t`` is piecewise linear (breaks where two ``lambda_j`` cross), so the
edge integrals are exact (:func:`edge_in_triangle`, Simpson on each piece). Every pair is
taken both ways, ``(c, t)`` and ``(t, c)``.

Handover: two triangles that share a corner of the original mesh are held there by the
cohesive elements around it (intact ones, or the compression penalty a failed one
keeps); their contact energy is ``W(s) U_ct`` with ``s`` the largest distance between the
two copies of a shared corner and ``W`` the smooth step of :func:`handover` (0 below
``s0``, 1 above ``s1``), while a failed pair's penalty carries ``1 - W`` of its energy.
Neither the potential nor the forces jump when a face frees or a corner opens; the
fade's own force ``-W'(s) U_ct ds/dx`` acts on the two copies. Triangles that share one
corner only have no failed pair between them to hand over from: their window
``(c0, c1)`` only has to open above the elastic separation of the copies under
compression, and closes early, so that the triangles around an opening corner do not
overlap while their contact is only partly on.

That window stands for the intact fan of triangles around the corner, which holds the
two apart, and it is right only while the fan still joins them: while the two copies of
the corner lie in one cluster of nodes joined through intact cohesive elements
(:meth:`fdem.CohesiveMesh.node_clusters`). Once the fan has failed on both sides of them,
they can turn about the shared corner with its copies together, which the window reads as
closed: a chip whose other faces have failed folds over its neighbour with no contact,
and when the copies part the whole overlap enters at once (an energy balance error of
0.92 in a particle crushed to 10 % strain). Switching such a pair to full contact when
its fan splits would be as wrong the other way: under a platen the fan is compressed and
the pair overlaps elastically by then, and the switch would create that overlap's energy
at every split (1.6e-3 J/m at one split among the first failures of the same run). So a
pair whose fan has split stores, from then on,

    E = W Phi + (1 - W) B(Phi),   Phi = k_t U_ct + k_v V_ct,

with ``B = Phi_0 b(Phi / Phi_0)``, ``b(r) = 0`` up to 1, ``(r - 1)^2 / 2`` up to 2 and
``r - 3/2`` beyond (:func:`beyond`), ``Phi_0`` its potential when the fan split
(``OFFSET`` of the pair's state row, set by the solver; infinite for every other pair,
whose energy is ``W Phi``; 0 gives ``B = Phi``). The energy is continuous when the fan
splits, and the overlap the pair had then is left to it, but an overlap beyond it, a
fold, meets the full penalty while the window is closed. ``b`` ramps the force in over
one ``Phi_0`` of potential: with ``<Phi - Phi_0>`` the force would jump from 0 to
``-dPhi/dx`` where the potential crosses ``Phi_0``, which is large when a corner is
inside (the corner term's ``k_v d``), and a pair squeezed across it at every vibration
gained energy at each crossing (a balance error of 1.5 % at 0.7 % strain with
``corner_penalty`` 2, 0.05 % without offsets). The forces are
``-dE/dx = -(W + (1 - W) B') dPhi/dx - W' (Phi - B) ds/dx``.

Friction (``mu > 0``): each contactor face in a target carries the normal force
``F_n = k_t L (I_1 + I_2)``, applied at the points of the face inside ``t``, which the
contactor's nodes carry with the weights ``w_a = I_a / (I_1 + I_2)`` and the target's
with ``w_j = J_j / (I_1 + I_2)`` (``sum_j J_j = I_1 + I_2``: the same points in the
target's barycentric frame). Their relative sliding along the face, ``v_t dt`` with
``v_t = (sum_a w_a v_a - sum_j w_j v_j) . e`` (``e`` the face's direction, half-step
velocities), loads a tangential spring of the face, ``T <- T + k_s v_t dt`` with ``k_s =
F_n / depth`` (the face's secant normal stiffness, so the time step that holds the normal
penalty holds it too), returned onto ``|T| <= mu F_n``; the contactor feels ``-T e`` and
the target ``T e``, with the same weights. ``T`` and ``k_s`` are kept per pair and face
(in the pair's state row, carried through the rebuilds of the candidate list); the spring
holds
``T^2 / (2 k_s)`` (:func:`spring_energy`), and a return onto the cone dissipates the cap
times the slip it cancels, ``mu F_n (|T_trial| - mu F_n) / k_s``, as at the platens. A
face that leaves the target (where ``F_n``, and so the cap, have gone to 0) drops its
spring and the little energy left in it, counted as dissipated. A stuck pair is held
(static friction), a sliding one carries ``mu F_n``. The pair of forces acts at one
point, so momentum and angular momentum are kept.

Corners. A contactor corner that enters a target's face by ``d`` overlaps it by an area
of order ``d^2``, so the potential above pushes it back with a force of order
``k_t d^2 / h_t`` only, and a corner pressed hard sinks (5.6 % of the mesh size past the
peak in a disc crushed between flat platens at 0.1 m/s). Each contactor node ``P``
inside the target therefore also stores ``V = k_v d(P)^2 / 2``, ``k_v = gamma k_t``
(``gamma`` the scene's ``corner_penalty``), with ``d`` its depth
(:func:`vertex_depth`): the harmonic sum ``1 / d = sum_j 1 / d_j`` of its distances
``d_j`` from the target's three edge lines. Near one edge, away from the corners, ``d``
is the distance from it (``d_j (1 - O(d_j / d_k))``); it is 0 on the boundary and, unlike
the nearest distance, smooth inside, so the forces do not jump where the nearest edge
changes. With ``d_j = e x (P - t_j) / |e|`` (``e = t_(j+1) - t_j``) and ``s_j`` the
parameter of ``P``'s foot on that line, ``dd_j/dP = n_j`` (the edge's inward unit
normal), ``dd_j/dt_j = -(1 - s_j) n_j`` and ``dd_j/dt_(j+1) = -s_j n_j``, and
``dd/dd_j = (d / d_j)^2``: each edge's share of the force acts along its normal through
``P`` and its foot, so momentum and angular momentum are kept. ``V`` is weighted by the
pair's handover ``W`` like ``U_ct``.
Friction's normal force ``F_n`` is that of the faces (the area term) only.

Two bodies interpenetrating by ``d`` along a straight face meet each other's potential
from both sides: the normal force per unit length is ``(k_t / h_t + k_c / h_c) d`` with
``h = 2 A / (3 L_e)`` the distance from the face to the centroid. ``k_t = kn hbar_t / 2``
(``hbar_t`` the mean of ``h`` over the three edges of ``t`` in the reference state) makes
it ``kn d`` for equilateral triangles: the normal penalty of the cohesive elements in
compression.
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

__all__ = ["beyond", "candidate_pairs", "edge_in_triangle",
           "fragment_contact", "fragment_energy", "handover", "overlap_energy",
           "pair_potentials", "shared_copies", "spring_energy", "vertex_depth"]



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


def shared_copies(pairs: np.ndarray, triangles: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(pairs, 4) int64 copies of the original corners each pair (contactor, target)
    shares: the target's node and the contactor's of the first shared corner, then of the
    second (an edge), -1 where none (the target's corners in order, then the
    contactor's). ``corners`` (m, 3) holds each triangle corner's original-mesh node.

    Found once per candidate list, so that a step reads a pair's copies in place of
    comparing corners."""
    copies = np.full((len(pairs), 4), -1, dtype=np.int64)
    _shared_copies(np.ascontiguousarray(pairs, dtype=np.int64), triangles, corners, copies)
    return copies


@outlined
def _shared_copies(pairs, triangles, corners, copies):
    for p in range(len(pairs)):
        c = pairs[p, 0]
        t = pairs[p, 1]
        q = 0
        for u in range(3):
            for w in range(3):
                if corners[t, u] == corners[c, w] and q < 4:
                    copies[p, q] = triangles[t, u]
                    copies[p, q + 1] = triangles[c, w]
                    q += 2


@kernel
def _bary(px, py, x1, y1, x2, y2, x3, y3, inverse_area2):
    """Barycentric coordinates of ``P`` in the triangle (1, 2, 3)."""
    l1 = ((x2 - px) * (y3 - py) - (x3 - px) * (y2 - py)) * inverse_area2
    l2 = ((x3 - px) * (y1 - py) - (x1 - px) * (y3 - py)) * inverse_area2
    return l1, l2, 1.0 - l1 - l2


@kernel
def _min3(a, b, c):
    return min(a, min(b, c))


@kernel
def _edge_distance(px, py, t, j):
    """Signed distance ``d_j = e x (P - t_j) / |e|`` of ``P`` from the line of edge ``j``
    (``e = t_(j+1) - t_j``, positive inside a counter-clockwise ``t``), the parameter
    ``s`` of its foot ``t_j + s e``, and the edge's inward unit normal."""
    m = (j + 1) % 3
    ex = t[m, 0] - t[j, 0]
    ey = t[m, 1] - t[j, 1]
    length2 = ex * ex + ey * ey
    length = math.sqrt(length2)
    rx = px - t[j, 0]
    ry = py - t[j, 1]
    return (ex * ry - ey * rx) / length, (rx * ex + ry * ey) / length2, -ey / length, ex / length


@kernel
def vertex_depth(px, py, t):
    """Depth of ``P`` in the counter-clockwise triangle ``t`` (3, 2): the harmonic sum
    ``d = 1 / sum_j (1 / d_j)`` of its distances from the three edge lines, 0 outside."""
    total = 0.0
    for j in range(3):
        dj = _edge_distance(px, py, t, j)[0]
        if dj <= 0.0:
            return 0.0
        total += 1.0 / dj
    return 1.0 / total


@kernel
def _vertex_energy(c, t):
    """``sum over the nodes P of c of d(P)^2 / 2`` (:func:`vertex_depth`)."""
    total = 0.0
    for a in range(3):
        d = vertex_depth(c[a, 0], c[a, 1], t)
        total += 0.5 * d * d
    return total


@kernel
def edge_in_triangle(p1x, p1y, p2x, p2y, x1, y1, x2, y2, x3, y3):
    """Integrals of the target potential along the face ``P_1 P_2``.

    Returns ``(I_1, I_2, J_1, J_2, J_3, depth)``: ``I_a = integral phi N_a ds`` and
    ``J_j = integral phi lambda_j ds`` over ``s`` in [0, 1], and the deepest distance of
    the face inside the triangle from the triangle's nearest edge (0 if it is outside).
    """
    return _edge_integrals(p1x, p1y, p2x, p2y, x1, y1, x2, y2, x3, y3, np.empty(8))


@kernel
def _edge_integrals(p1x, p1y, p2x, p2y, x1, y1, x2, y2, x3, y3, points):
    """:func:`edge_in_triangle` with the scratch ``points`` (8,) of the caller (an
    allocation per face and step costs more than the integrals of most faces)."""
    area2 = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    if area2 <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    inverse = 1.0 / area2
    a1, a2, a3 = _bary(p1x, p1y, x1, y1, x2, y2, x3, y3, inverse)
    b1, b2, b3 = _bary(p2x, p2y, x1, y1, x2, y2, x3, y3, inverse)
    lo = 0.0
    hi = 1.0
    # the part of the face where every lambda_j >= 0
    for a, b in ((a1, b1), (a2, b2), (a3, b3)):
        if a < 0.0 and b < 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        if a < 0.0:
            lo = max(lo, a / (a - b))
        elif b < 0.0:
            hi = min(hi, a / (a - b))
    if hi <= lo:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # altitudes onto the edge opposite each vertex: depth below that edge = lambda_j H_j
    h1 = area2 / math.sqrt((x3 - x2) ** 2 + (y3 - y2) ** 2)
    h2 = area2 / math.sqrt((x1 - x3) ** 2 + (y1 - y3) ** 2)
    h3 = area2 / math.sqrt((x2 - x1) ** 2 + (y2 - y1) ** 2)
    # break points of min lambda_j and of min lambda_j H_j inside (lo, hi)
    points[0] = lo
    points[1] = hi
    n = 2
    for p, q, wp, wq in ((0, 1, 1.0, 1.0), (1, 2, 1.0, 1.0), (0, 2, 1.0, 1.0),
                         (0, 1, h1, h2), (1, 2, h2, h3), (0, 2, h1, h3)):
        ap = (a1, a2, a3)[p] * wp
        bp = (b1, b2, b3)[p] * wp
        aq = (a1, a2, a3)[q] * wq
        bq = (b1, b2, b3)[q] * wq
        slope = (bp - ap) - (bq - aq)
        if slope != 0.0:
            s = (aq - ap) / slope
            if lo < s < hi:
                points[n] = s
                n += 1
    # insertion sort of the few break points
    for m in range(1, n):
        value = points[m]
        j = m - 1
        while j >= 0 and points[j] > value:
            points[j + 1] = points[j]
            j -= 1
        points[j + 1] = value
    i1 = 0.0
    i2 = 0.0
    j1 = 0.0
    j2 = 0.0
    j3 = 0.0
    depth = 0.0
    # values at the first point
    s0 = points[0]
    l1 = a1 + s0 * (b1 - a1)
    l2 = a2 + s0 * (b2 - a2)
    l3 = a3 + s0 * (b3 - a3)
    phi0 = 3.0 * max(_min3(l1, l2, l3), 0.0)
    depth = max(depth, _min3(l1 * h1, l2 * h2, l3 * h3))
    for m in range(1, n):
        s1 = points[m]
        k1 = a1 + s1 * (b1 - a1)
        k2 = a2 + s1 * (b2 - a2)
        k3 = a3 + s1 * (b3 - a3)
        phi1 = 3.0 * max(_min3(k1, k2, k3), 0.0)
        depth = max(depth, _min3(k1 * h1, k2 * h2, k3 * h3))
        w = (s1 - s0) / 6.0
        if w > 0.0:
            # integral of a product of two linear functions: exact
            i1 += w * (2.0 * phi0 * (1.0 - s0) + phi0 * (1.0 - s1) + phi1 * (1.0 - s0)
                       + 2.0 * phi1 * (1.0 - s1))
            i2 += w * (2.0 * phi0 * s0 + phi0 * s1 + phi1 * s0 + 2.0 * phi1 * s1)
            j1 += w * (2.0 * phi0 * l1 + phi0 * k1 + phi1 * l1 + 2.0 * phi1 * k1)
            j2 += w * (2.0 * phi0 * l2 + phi0 * k2 + phi1 * l2 + 2.0 * phi1 * k2)
            j3 += w * (2.0 * phi0 * l3 + phi0 * k3 + phi1 * l3 + 2.0 * phi1 * k3)
        s0 = s1
        l1 = k1
        l2 = k2
        l3 = k3
        phi0 = phi1
    return i1, i2, j1, j2, j3, max(depth, 0.0)


@kernel
def _clip(px, py, n, ax, ay, bx, by, qx, qy):
    """Part of the convex polygon ``(px, py)[:n]`` left of ``a -> b`` into ``q``; its size."""
    m = 0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        si = (bx - ax) * (py[i] - ay) - (by - ay) * (px[i] - ax)
        sj = (bx - ax) * (py[j] - ay) - (by - ay) * (px[j] - ax)
        if si >= 0.0:
            qx[m] = px[i]
            qy[m] = py[i]
            m += 1
        if (si > 0.0 and sj < 0.0) or (si < 0.0 and sj > 0.0):
            r = si / (si - sj)
            qx[m] = px[i] + r * (px[j] - px[i])
            qy[m] = py[i] + r * (py[j] - py[i])
            m += 1
    return m


@kernel
def overlap_energy(c, t):
    """``integral over (c & t) of phi_t dA`` for triangles ``c`` and ``t`` ((3, 2) arrays,
    counter-clockwise), exactly."""
    return _overlap(c, t, np.empty((4, 12)))


@kernel
def _overlap(c, t, scratch):
    """:func:`overlap_energy` with the caller's polygon scratch (4, 12)."""
    area2 = (t[1, 0] - t[0, 0]) * (t[2, 1] - t[0, 1]) - (t[2, 0] - t[0, 0]) * (t[1, 1] - t[0, 1])
    if area2 <= 0.0:
        return 0.0
    gx = (t[0, 0] + t[1, 0] + t[2, 0]) / 3.0
    gy = (t[0, 1] + t[1, 1] + t[2, 1]) / 3.0
    ax = scratch[0]
    ay = scratch[1]
    bx = scratch[2]
    by = scratch[3]
    total = 0.0
    for j in range(3):
        k = (j + 1) % 3
        for v in range(3):
            ax[v] = c[v, 0]
            ay[v] = c[v, 1]
        n = 3
        # the sub-triangle (t_j, t_k, centroid), counter-clockwise
        n = _clip(ax, ay, n, t[j, 0], t[j, 1], t[k, 0], t[k, 1], bx, by)
        n = _clip(bx, by, n, t[k, 0], t[k, 1], gx, gy, ax, ay)
        n = _clip(ax, ay, n, gx, gy, t[j, 0], t[j, 1], bx, by)
        if n < 3:
            continue
        area = 0.0
        cx = 0.0
        cy = 0.0
        for i in range(n):
            i1 = i + 1 if i + 1 < n else 0
            cross = bx[i] * by[i1] - bx[i1] * by[i]
            area += cross
            cx += (bx[i] + bx[i1]) * cross
            cy += (by[i] + by[i1]) * cross
        if area <= 0.0:
            continue
        cx /= 3.0 * area
        cy /= 3.0 * area
        # phi = 3 lambda of the vertex opposite edge (j, k): the area of (t_j, t_k, P)
        lam = ((t[j, 0] - cx) * (t[k, 1] - cy) - (t[k, 0] - cx) * (t[j, 1] - cy)) / area2
        # area holds twice the polygon's area
        total += 1.5 * area * lam
    return total


@kernel
def _corners(x, triangles, t, out):
    for a in range(3):
        out[a, 0] = x[triangles[t, a], 0]
        out[a, 1] = x[triangles[t, a], 1]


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
    total = kt * _overlap(cc, tc, scratch)
    if kv > 0.0:
        total += kv * _vertex_energy(cc, tc)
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
            _corners(x, triangles, t, tc)
            _corners(x, triangles, c, cc)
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
            i1, i2, j1, j2, j3, depth = _edge_integrals(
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
                    dj, s, nx, ny = _edge_distance(cc[a, 0], cc[a, 1], tc, j)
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
        overlap = _overlap(cc, tc, polygons)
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
        _corners(x, triangles, t, tc)
        _corners(x, triangles, c, cc)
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
        _corners(x, triangles, pairs[p, 1], tc)
        _corners(x, triangles, pairs[p, 0], cc)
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


@outlined
def moved_beyond(x, reference, nodes, distance):
    """True if a node of ``nodes`` moved more than ``distance`` from ``reference``."""
    limit = distance * distance
    for j in range(len(nodes)):
        i = nodes[j]
        dx = x[i, 0] - reference[j, 0]
        dy = x[i, 1] - reference[j, 1]
        if dx * dx + dy * dy > limit:
            return True
    return False


@outlined
def candidate_pairs(x, free, triangles, skin):
    """(contactor, target) pairs, both ways, of triangles whose boxes, each grown by half
    the ``skin``, overlap (a cell grid), of which at least one is ``free`` (has a free
    face); sorted by (contactor, target).

    A triangle without a free face is a candidate beside a free one: when its first face
    frees, its pairs are already in the list, so a triangle it overlaps by then (one that
    shares only a corner with it, across an opened fan) does not enter the contact with
    its whole overlap at once."""
    n = len(triangles)
    box = np.empty((n, 4))
    size = 0.0
    for t in range(n):
        xs0 = x[triangles[t, 0], 0]
        xs1 = x[triangles[t, 1], 0]
        xs2 = x[triangles[t, 2], 0]
        ys0 = x[triangles[t, 0], 1]
        ys1 = x[triangles[t, 1], 1]
        ys2 = x[triangles[t, 2], 1]
        box[t, 0] = _min3(xs0, xs1, xs2) - 0.5 * skin
        box[t, 1] = _min3(ys0, ys1, ys2) - 0.5 * skin
        box[t, 2] = max(xs0, max(xs1, xs2)) + 0.5 * skin
        box[t, 3] = max(ys0, max(ys1, ys2)) + 0.5 * skin
        size = max(size, max(box[t, 2] - box[t, 0], box[t, 3] - box[t, 1]))
    x0 = box[:, 0].min()
    y0 = box[:, 1].min()
    nx = int((box[:, 2].max() - x0) / size) + 1
    ny = int((box[:, 3].max() - y0) / size) + 1
    # each box in the cell of its lower corner; boxes are at most one cell wide, so a box
    # meets only boxes of its own and the eight neighbouring cells
    cell = np.empty(n, dtype=np.int64)
    for t in range(n):
        cell[t] = int((box[t, 0] - x0) / size) * ny + int((box[t, 1] - y0) / size)
    order = np.argsort(cell, kind="mergesort")
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for t in range(n):
        start[cell[t] + 1] += 1
    for q in range(nx * ny):
        start[q + 1] += start[q]
    found = []
    for c in range(n):
        if not free[c]:
            continue
        cx = int((box[c, 0] - x0) / size)
        cy = int((box[c, 1] - y0) / size)
        for gx in range(max(cx - 1, 0), min(cx + 1, nx - 1) + 1):
            for gy in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                q = gx * ny + gy
                for m in range(start[q], start[q + 1]):
                    t = order[m]
                    if t == c:
                        continue
                    if box[t, 0] > box[c, 2] or box[t, 2] < box[c, 0] or box[t, 1] > box[c, 3] \
                            or box[t, 3] < box[c, 1]:
                        continue
                    found.append((c, t))
                    if not free[t]:
                        # a free target finds this pair itself, the other way round
                        found.append((t, c))
    pairs = np.empty((len(found), 2), dtype=np.int64)
    for p in range(len(found)):
        pairs[p, 0] = found[p][0]
        pairs[p, 1] = found[p][1]
    if len(found) > 1:
        keys = pairs[:, 0] * len(triangles) + pairs[:, 1]
        pairs = pairs[np.argsort(keys, kind="mergesort")]
    return pairs
