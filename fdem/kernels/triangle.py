"""Co-rotational plane-strain constant-strain triangles (numba kernels).

Notes
-----
With reference shape-function gradients ``g_a`` (a = 0, 1, 2) the deformation gradient
is ``F = sum_a x_a (x) g_a``. Its polar rotation in 2D is ``R(theta)`` with
``theta = atan2(F_10 - F_01, F_00 + F_11)``, so ``U = R^T F`` is the symmetric stretch.
(``cos theta`` and ``sin theta`` are the normalised ``F_00 + F_11`` and ``F_10 - F_01``).
The strain is the Biot strain ``e = U - I``, the stress ``s = lambda tr(e) I + 2 mu e``
(plane-strain Lame constants), the first Piola-Kirchhoff stress ``P = R s`` (exact for an
isotropic energy, because ``s`` and ``U`` are coaxial), the internal nodal force
``f_a = A_0 P g_a`` (the kernels write ``-f_a``, the force on the node) and the strain
energy ``A_0 (lambda/2 tr(e)^2 + mu e:e)``. A rigid motion gives ``U = I`` to round-off,
hence no stress; small strains give the linear CST.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import kernel, outlined

__all__ = ["corner_major", "reference_gradients", "triangle_block", "triangle_forces",
           "triangle_internal_force"]


def reference_gradients(points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference areas ``(m,)`` and shape-function gradients ``(m, 3, 2)`` of CSTs.

    ``g_a = (y_b - y_c, x_c - x_b) / (2 A)`` for the corner ``a`` opposite the edge
    ``b -> c`` of a counter-clockwise triangle.
    """
    corners = points[triangles]
    x, y = corners[..., 0], corners[..., 1]
    area = 0.5 * ((x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0])
                  - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0]))
    gradients = np.empty((len(triangles), 3, 2))
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        gradients[:, a, 0] = (y[:, b] - y[:, c]) / (2.0 * area)
        gradients[:, a, 1] = (x[:, c] - x[:, b]) / (2.0 * area)
    return np.ascontiguousarray(area), gradients


@kernel
def _corotational(x0, y0, x1, y1, x2, y2, g00, g01, g10, g11, g20, g21, area, lam, mu):
    """Forces ``-f_int`` on the three corners (x, y of corner 0, 1, 2) and the strain
    energy of one triangle (see module notes)."""
    f00 = x0 * g00 + x1 * g10 + x2 * g20
    f01 = x0 * g01 + x1 * g11 + x2 * g21
    f10 = y0 * g00 + y1 * g10 + y2 * g20
    f11 = y0 * g01 + y1 * g11 + y2 * g21
    # cos and sin of the polar angle atan2(f10 - f01, f00 + f11), without trigonometry
    c = f00 + f11
    s = f10 - f01
    inverse = 1.0 / math.sqrt(c * c + s * s)
    c *= inverse
    s *= inverse
    # U = R^T F (symmetric up to round-off; its symmetric part is used)
    u00 = c * f00 + s * f10
    u01 = c * f01 + s * f11
    u10 = -s * f00 + c * f10
    u11 = -s * f01 + c * f11
    e00 = u00 - 1.0
    e11 = u11 - 1.0
    e01 = 0.5 * (u01 + u10)
    trace = e00 + e11
    s00 = lam * trace + 2.0 * mu * e00
    s11 = lam * trace + 2.0 * mu * e11
    s01 = 2.0 * mu * e01
    # minus A P: the forces act against the stress
    p00 = -area * (c * s00 - s * s01)
    p01 = -area * (c * s01 - s * s11)
    p10 = -area * (s * s00 + c * s01)
    p11 = -area * (s * s01 + c * s11)
    energy = area * (0.5 * lam * trace * trace + mu * (e00 * e00 + e11 * e11 + 2.0 * e01 * e01))
    return (p00 * g00 + p01 * g01, p10 * g00 + p11 * g01,
            p00 * g10 + p01 * g11, p10 * g10 + p11 * g11,
            p00 * g20 + p01 * g21, p10 * g20 + p11 * g21, energy)


@outlined
def triangle_forces(start, stop, x, triangles, gradients, areas, lam, mu, out, row):
    """Internal forces of triangles ``start <= t < stop`` to ``out[row + 3 t + a]``.

    Written are the forces acting on the nodes, ``-f_int`` (so that the solver only adds
    buffer rows). Returns the strain energy of the block.
    """
    energy = 0.0
    for t in range(start, stop):
        i0 = triangles[t, 0]
        i1 = triangles[t, 1]
        i2 = triangles[t, 2]
        fx0, fy0, fx1, fy1, fx2, fy2, e = _corotational(
            x[i0, 0], x[i0, 1], x[i1, 0], x[i1, 1], x[i2, 0], x[i2, 1],
            gradients[t, 0, 0], gradients[t, 0, 1], gradients[t, 1, 0], gradients[t, 1, 1],
            gradients[t, 2, 0], gradients[t, 2, 1], areas[t], lam, mu)
        base = row + 3 * t
        out[base, 0] = fx0
        out[base, 1] = fy0
        out[base + 1, 0] = fx1
        out[base + 1, 1] = fy1
        out[base + 2, 0] = fx2
        out[base + 2, 1] = fy2
        energy += e
    return energy


@outlined
def corner_major(triangles, n_nodes):
    """True if the ``n_nodes`` nodes are the triangles' corners, corner ``a`` of triangle
    ``t`` (of ``m``) being node ``a m + t``: the numbering of :func:`fdem.insert_cohesive`,
    in which every node belongs to one triangle and a node's triangle row is its own."""
    m = triangles.shape[0]
    if n_nodes != 3 * m:
        return False
    for t in range(m):
        for a in range(3):
            if triangles[t, a] != a * m + t:
                return False
    return True


@kernel
def _store_corner_forces(out_x, out_y, t, fx0, fy0, fx1, fy1, fx2, fy2):
    """Forces on the three corners of triangle ``t`` to the (3, m) component rows."""
    out_x[0, t] = fx0
    out_y[0, t] = fy0
    out_x[1, t] = fx1
    out_y[1, t] = fy1
    out_x[2, t] = fx2
    out_y[2, t] = fy2


@outlined
def triangle_block(start, stop, x, triangles, gradients, areas, lam, mu, out, direct, work):
    """Internal forces of triangles ``start <= t < stop`` in the solver's component-major
    layout: ``x`` is (2, n), ``gradients`` (6, m) (``g_a`` of corner a in rows 2a, 2a + 1),
    ``out[d, a m + t]`` receives component d of the force on corner a.

    With ``direct`` the mesh is :func:`corner_major` and the corner coordinates are read
    from ``x`` as they lie; otherwise they are first gathered into rows 0-5 of the
    block-sized scratch ``work`` (>= 6, >= stop - start).
    Either way the element loop reads and writes only consecutive entries, which lets the
    compiler run it on SIMD lanes (an indexed load in the loop would keep it scalar).
    """
    m = gradients.shape[1]
    # unsigned indices: no negative-index wraparound, which would keep the loop scalar
    first = np.uint64(start)
    end = np.uint64(stop)
    # rows of length m, so that the loads and stores of one corner are consecutive in t
    out_x = out[0, :3 * m].reshape((3, m))
    out_y = out[1, :3 * m].reshape((3, m))
    if direct:
        x_x = x[0, :3 * m].reshape((3, m))
        x_y = x[1, :3 * m].reshape((3, m))
        for t in range(first, end):
            fx0, fy0, fx1, fy1, fx2, fy2, e = _corotational(
                x_x[0, t], x_y[0, t], x_x[1, t], x_y[1, t], x_x[2, t], x_y[2, t],
                gradients[0, t], gradients[1, t], gradients[2, t], gradients[3, t],
                gradients[4, t], gradients[5, t], areas[t], lam, mu)
            _store_corner_forces(out_x, out_y, t, fx0, fy0, fx1, fy1, fx2, fy2)
        return
    corners = work[:6]
    for t in range(start, stop):
        for a in range(3):
            i = triangles[t, a]
            corners[2 * a, t - start] = x[0, i]
            corners[2 * a + 1, t - start] = x[1, i]
    for j in range(np.uint64(stop - start)):
        t = first + j
        fx0, fy0, fx1, fy1, fx2, fy2, e = _corotational(
            corners[0, j], corners[1, j], corners[2, j], corners[3, j], corners[4, j],
            corners[5, j], gradients[0, t], gradients[1, t], gradients[2, t],
            gradients[3, t], gradients[4, t], gradients[5, t], areas[t], lam, mu)
        _store_corner_forces(out_x, out_y, t, fx0, fy0, fx1, fy1, fx2, fy2)


@kernel
def triangle_internal_force(t, x, triangles, gradients, areas, lam, mu, out, row):
    """Triangle ``t`` alone: forces ``-f_int`` to ``out[row : row + 3]``; returns its energy."""
    return triangle_forces(t, t + 1, x, triangles, gradients, areas, lam, mu, out, row - 3 * t)


@kernel
def triangle_jacobian(t, x, triangles, gradients):
    """``det F`` of triangle ``t`` (current over reference area)."""
    i0 = triangles[t, 0]
    i1 = triangles[t, 1]
    i2 = triangles[t, 2]
    g = gradients[t]
    f00 = x[i0, 0] * g[0, 0] + x[i1, 0] * g[1, 0] + x[i2, 0] * g[2, 0]
    f01 = x[i0, 0] * g[0, 1] + x[i1, 0] * g[1, 1] + x[i2, 0] * g[2, 1]
    f10 = x[i0, 1] * g[0, 0] + x[i1, 1] * g[1, 0] + x[i2, 1] * g[2, 0]
    f11 = x[i0, 1] * g[0, 1] + x[i1, 1] * g[1, 1] + x[i2, 1] * g[2, 1]
    return f00 * f11 - f01 * f10
