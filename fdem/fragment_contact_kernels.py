"""Potential contact between fragments: free faces pressed into triangles (numba kernels).

Notes
-----
Munjiza's distance potential, in the edge form. Each target triangle ``t`` carries the
potential ``phi_t(P) = 3 min_j lambda_j(P)`` (``lambda_j`` its barycentric coordinates):
1 at the centroid, 0 on its edges, linear in each of the three sub-triangles between the
centroid and an edge. The contact energy of a body overlapping ``t`` is
``U_t = k_t integral over the overlap of phi_t dA``; its exact derivative with respect to
the nodes of a free face ``Gamma`` (the part of the body's boundary inside ``t``) gives
the force on face node ``a``

    f_a = -k_t L integral_0^1 phi_t(P(s)) N_a(s) ds n,

with ``P(s)`` the face from ``P_1`` (s = 0) to ``P_2``, ``N_1 = 1 - s``, ``N_2 = s``,
``L`` its length and ``n`` its outward normal. The reaction ``k_t L integral phi_t
lambda_j n ds`` goes to target node ``j``: the same point forces, so the pair conserves
linear and angular momentum exactly; it is the derivative of ``U_t`` for a rigid target
and an approximation for a deforming one, which is why the work the contact forces do is
accumulated (trapezoid over each step, as the leapfrog does it) rather than ``U_t``
evaluated. Along the face ``phi_t`` is piecewise linear (breaks where two ``lambda_j``
cross), so the integrals are exact (Simpson on each piece).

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

from .config import kernel, outlined

__all__ = ["candidate_pairs", "edge_in_triangle", "fragment_contact"]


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
def edge_in_triangle(p1x, p1y, p2x, p2y, x1, y1, x2, y2, x3, y3):
    """Integrals of the target potential along the face ``P_1 P_2``.

    Returns ``(I_1, I_2, J_1, J_2, J_3, depth)``: ``I_a = integral phi N_a ds`` and
    ``J_j = integral phi lambda_j ds`` over ``s`` in [0, 1], and the deepest distance of
    the face inside the triangle from the triangle's nearest edge (0 if it is outside).
    """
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
    h1 = area2 / math.hypot(x3 - x2, y3 - y2)
    h2 = area2 / math.hypot(x1 - x3, y1 - y3)
    h3 = area2 / math.hypot(x2 - x1, y2 - y1)
    # break points of min lambda_j and of min lambda_j H_j inside (lo, hi)
    points = np.empty(8)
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
    points[:n].sort()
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


@outlined
def fragment_contact(x, pairs, n_pairs, faces, triangles, stiffness, force):
    """Add the contact forces of the candidate ``pairs[:n_pairs]`` to ``force`` (n, 2).

    ``pairs[p] = (face, target)``; ``faces[f] = (node_1, node_2, owner)`` with the owner
    triangle on the left of ``node_1 -> node_2``; ``stiffness[t]`` is ``k_t``. Returns the
    deepest penetration. Pairs are visited in their stored order, so the sums do not
    depend on threads.
    """
    deepest = 0.0
    for p in range(n_pairs):
        f = pairs[p, 0]
        t = pairs[p, 1]
        n1 = faces[f, 0]
        n2 = faces[f, 1]
        c1 = triangles[t, 0]
        c2 = triangles[t, 1]
        c3 = triangles[t, 2]
        i1, i2, j1, j2, j3, depth = edge_in_triangle(
            x[n1, 0], x[n1, 1], x[n2, 0], x[n2, 1], x[c1, 0], x[c1, 1], x[c2, 0], x[c2, 1],
            x[c3, 0], x[c3, 1])
        if depth <= 0.0:
            continue
        deepest = max(deepest, depth)
        # k L n with n the outward normal (dy, -dx) / L: the length cancels
        kx = stiffness[t] * (x[n2, 1] - x[n1, 1])
        ky = -stiffness[t] * (x[n2, 0] - x[n1, 0])
        force[n1, 0] -= kx * i1
        force[n1, 1] -= ky * i1
        force[n2, 0] -= kx * i2
        force[n2, 1] -= ky * i2
        force[c1, 0] += kx * j1
        force[c1, 1] += ky * j1
        force[c2, 0] += kx * j2
        force[c2, 1] += ky * j2
        force[c3, 0] += kx * j3
        force[c3, 1] += ky * j3
    return deepest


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
def candidate_pairs(x, faces, face_keys, targets, triangles, corners, skin, hold, previous):
    """(face, target) pairs whose boxes, grown by ``skin``, overlap (a cell grid).

    A face does not pair with a triangle that shares corners of the original mesh with its
    own (``corners[t]``, the original nodes of triangle ``t``) while the two copies of
    every shared corner are within ``hold`` of each other: there the triangles are held
    together by intact cohesive elements or by the compression penalty of the failed one
    they had, and under compression they overlap by the penalty's compliance without
    interpenetrating. A pair that was not a candidate before (``previous``: sorted keys
    ``face_key * n_triangles + target`` of the last list) and already penetrates is left
    out: a contact is never born penetrating, which would release its potential energy
    at once (a later list takes it once it is clear). Pairs are sorted by (face, target).
    """
    n_targets = len(targets)
    n_faces = len(faces)
    if n_targets == 0 or n_faces == 0:
        return np.zeros((0, 2), dtype=np.int64)
    box = np.empty((n_targets, 4))
    size = 0.0
    for j in range(n_targets):
        t = targets[j]
        xs0 = x[triangles[t, 0], 0]
        xs1 = x[triangles[t, 1], 0]
        xs2 = x[triangles[t, 2], 0]
        ys0 = x[triangles[t, 0], 1]
        ys1 = x[triangles[t, 1], 1]
        ys2 = x[triangles[t, 2], 1]
        box[j, 0] = _min3(xs0, xs1, xs2) - skin
        box[j, 1] = _min3(ys0, ys1, ys2) - skin
        box[j, 2] = max(xs0, max(xs1, xs2)) + skin
        box[j, 3] = max(ys0, max(ys1, ys2)) + skin
        size = max(size, max(box[j, 2] - box[j, 0], box[j, 3] - box[j, 1]))
    x0 = box[:, 0].min()
    y0 = box[:, 1].min()
    nx = int((box[:, 2].max() - x0) / size) + 1
    ny = int((box[:, 3].max() - y0) / size) + 1
    # each target in the one cell holding its box's lower corner; a face searches the
    # cells its box touches and their lower neighbours (boxes are at most one cell wide)
    cell = np.empty(n_targets, dtype=np.int64)
    for j in range(n_targets):
        cell[j] = int((box[j, 0] - x0) / size) * ny + int((box[j, 1] - y0) / size)
    order = np.argsort(cell, kind="mergesort")
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for j in range(n_targets):
        start[cell[j] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    found = []
    for f in range(n_faces):
        n1 = faces[f, 0]
        n2 = faces[f, 1]
        owner = faces[f, 2]
        fx0 = min(x[n1, 0], x[n2, 0])
        fx1 = max(x[n1, 0], x[n2, 0])
        fy0 = min(x[n1, 1], x[n2, 1])
        fy1 = max(x[n1, 1], x[n2, 1])
        cx0 = max(int((fx0 - x0) / size) - 1, 0)
        cx1 = min(int((fx1 - x0) / size), nx - 1)
        cy0 = max(int((fy0 - y0) / size) - 1, 0)
        cy1 = min(int((fy1 - y0) / size), ny - 1)
        for cx in range(cx0, cx1 + 1):
            for cy in range(cy0, cy1 + 1):
                c = cx * ny + cy
                for m in range(start[c], start[c + 1]):
                    j = order[m]
                    t = targets[j]
                    if box[j, 0] > fx1 or box[j, 2] < fx0 or box[j, 1] > fy1 or box[j, 3] < fy0:
                        continue
                    shared = 0
                    held = 0
                    for u in range(3):
                        for w in range(3):
                            if corners[t, u] == corners[owner, w]:
                                shared += 1
                                i = triangles[t, u]
                                o = triangles[owner, w]
                                dx = x[i, 0] - x[o, 0]
                                dy = x[i, 1] - x[o, 1]
                                if dx * dx + dy * dy < hold * hold:
                                    held += 1
                    if shared > 0 and held == shared:
                        continue
                    key = face_keys[f] * len(triangles) + t
                    p = np.searchsorted(previous, key)
                    if p == len(previous) or previous[p] != key:
                        depth = edge_in_triangle(
                            x[n1, 0], x[n1, 1], x[n2, 0], x[n2, 1], x[triangles[t, 0], 0],
                            x[triangles[t, 0], 1], x[triangles[t, 1], 0], x[triangles[t, 1], 1],
                            x[triangles[t, 2], 0], x[triangles[t, 2], 1])[5]
                        if depth > 0.0:
                            continue
                    found.append((f, t))
    pairs = np.empty((len(found), 2), dtype=np.int64)
    for p in range(len(found)):
        pairs[p, 0] = found[p][0]
        pairs[p, 1] = found[p][1]
    if len(found) > 1:
        keys = pairs[:, 0] * len(triangles) + pairs[:, 1]
        pairs = pairs[np.argsort(keys, kind="mergesort")]
    return pairs
