"""The geometry of one fragment-contact pair (numba kernels): Munjiza's distance potential
of a target triangle, its exact integral over the part of a contactor inside it, the
integrals along a contactor face that give the forces, and the depth of a corner.

Notes
-----
A target triangle ``t`` carries ``phi_t(P) = 3 min_j lambda_j(P)`` (``lambda_j`` its
barycentric coordinates): 1 at the centroid, 0 on its edges, linear on each of the three
sub-triangles between the centroid and an edge (Munjiza 2004, ch. 2). The integral of
``phi_t`` over ``c & t`` is exact (:func:`overlap_energy`: ``c`` clipped to each
sub-triangle, on which ``phi_t`` is linear, so the integral is the clipped area times
``phi_t`` at its centroid); along an edge ``phi_t`` is piecewise linear, so the edge
integrals are exact too (:func:`edge_in_triangle`, Simpson on each piece). A node's
depth is the harmonic sum ``1 / d = sum_j 1 / d_j`` of its distances from the three edge
lines (:func:`vertex_depth`). The derivation of the forces: ``docs/theory.md``,
*Fragment contact*.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import kernel

__all__ = ["barycentric", "clip_left", "edge_distance", "edge_in_triangle", "edge_integrals",
           "min3", "overlap_energy", "overlap_integral", "triangle_corners", "vertex_depth",
           "vertex_energy"]


@kernel
def barycentric(px, py, x1, y1, x2, y2, x3, y3, inverse_area2):
    """Barycentric coordinates of ``P`` in the triangle (1, 2, 3)."""
    l1 = ((x2 - px) * (y3 - py) - (x3 - px) * (y2 - py)) * inverse_area2
    l2 = ((x3 - px) * (y1 - py) - (x1 - px) * (y3 - py)) * inverse_area2
    return l1, l2, 1.0 - l1 - l2


@kernel
def min3(a, b, c):
    return min(a, min(b, c))


@kernel
def edge_distance(px, py, t, j):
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
        dj = edge_distance(px, py, t, j)[0]
        if dj <= 0.0:
            return 0.0
        total += 1.0 / dj
    return 1.0 / total


@kernel
def vertex_energy(c, t):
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
    return edge_integrals(p1x, p1y, p2x, p2y, x1, y1, x2, y2, x3, y3, np.empty(8))


@kernel
def edge_integrals(p1x, p1y, p2x, p2y, x1, y1, x2, y2, x3, y3, points):
    """:func:`edge_in_triangle` with the scratch ``points`` (8,) of the caller (an
    allocation per face and step costs more than the integrals of most faces)."""
    area2 = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    if area2 <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    inverse = 1.0 / area2
    a1, a2, a3 = barycentric(p1x, p1y, x1, y1, x2, y2, x3, y3, inverse)
    b1, b2, b3 = barycentric(p2x, p2y, x1, y1, x2, y2, x3, y3, inverse)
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
    phi0 = 3.0 * max(min3(l1, l2, l3), 0.0)
    depth = max(depth, min3(l1 * h1, l2 * h2, l3 * h3))
    for m in range(1, n):
        s1 = points[m]
        k1 = a1 + s1 * (b1 - a1)
        k2 = a2 + s1 * (b2 - a2)
        k3 = a3 + s1 * (b3 - a3)
        phi1 = 3.0 * max(min3(k1, k2, k3), 0.0)
        depth = max(depth, min3(k1 * h1, k2 * h2, k3 * h3))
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
def clip_left(px, py, n, ax, ay, bx, by, qx, qy):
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
    return overlap_integral(c, t, np.empty((4, 12)))


@kernel
def overlap_integral(c, t, scratch):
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
        n = clip_left(ax, ay, n, t[j, 0], t[j, 1], t[k, 0], t[k, 1], bx, by)
        n = clip_left(bx, by, n, t[k, 0], t[k, 1], gx, gy, ax, ay)
        n = clip_left(ax, ay, n, gx, gy, t[j, 0], t[j, 1], bx, by)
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
def triangle_corners(x, triangles, t, out):
    for a in range(3):
        out[a, 0] = x[triangles[t, a], 0]
        out[a, 1] = x[triangles[t, a], 1]
