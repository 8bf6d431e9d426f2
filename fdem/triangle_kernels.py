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
``f_a = A_0 P g_a`` and the strain energy ``A_0 (lambda/2 tr(e)^2 + mu e:e)``. A rigid
motion gives ``U = I`` to round-off, hence no stress; small strains give the linear CST.
"""

from __future__ import annotations

import math

import numpy as np

from .config import kernel

__all__ = ["reference_gradients", "triangle_internal_force"]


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
def triangle_internal_force(t, x, triangles, gradients, areas, lam, mu, out, row):
    """Write the internal force of triangle ``t`` to ``out[row : row + 3]``; return its energy.

    The forces are the resisting forces ``f_int`` (the solver subtracts them).
    """
    i0 = triangles[t, 0]
    i1 = triangles[t, 1]
    i2 = triangles[t, 2]
    g = gradients[t]
    f00 = x[i0, 0] * g[0, 0] + x[i1, 0] * g[1, 0] + x[i2, 0] * g[2, 0]
    f01 = x[i0, 0] * g[0, 1] + x[i1, 0] * g[1, 1] + x[i2, 0] * g[2, 1]
    f10 = x[i0, 1] * g[0, 0] + x[i1, 1] * g[1, 0] + x[i2, 1] * g[2, 0]
    f11 = x[i0, 1] * g[0, 1] + x[i1, 1] * g[1, 1] + x[i2, 1] * g[2, 1]
    # cos and sin of the polar angle atan2(f10 - f01, f00 + f11), without trigonometry
    c = f00 + f11
    s = f10 - f01
    norm = math.sqrt(c * c + s * s)
    c /= norm
    s /= norm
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
    area = areas[t]
    p00 = area * (c * s00 - s * s01)
    p01 = area * (c * s01 - s * s11)
    p10 = area * (s * s00 + c * s01)
    p11 = area * (s * s01 + c * s11)
    for a in range(3):
        out[row + a, 0] = p00 * g[a, 0] + p01 * g[a, 1]
        out[row + a, 1] = p10 * g[a, 0] + p11 * g[a, 1]
    return area * (0.5 * lam * trace * trace + mu * (e00 * e00 + e11 * e11 + 2.0 * e01 * e01))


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
