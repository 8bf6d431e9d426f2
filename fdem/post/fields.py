"""Fields of a deformed particle for output: Cauchy stress of the triangles.

Notes
-----
With ``F = sum_a x_a (x) g_a``, its polar rotation ``R`` and Biot strain ``e = R^T F - I``
(as in :mod:`fdem.kernels.triangle`), the Biot stress is ``s = lambda tr(e) I + 2 mu e``,
the first Piola-Kirchhoff stress ``P = R s`` and the Cauchy stress
``sigma = P F^T / det F`` (plane strain; the out-of-plane component is not written).
"""

from __future__ import annotations

import numpy as np

__all__ = ["cauchy_stress"]


def cauchy_stress(positions: np.ndarray, scene) -> np.ndarray:
    """(m, 3) Cauchy stress ``(sigma_xx, sigma_yy, sigma_xy)`` of every triangle (Pa).

    ``positions`` are the (n, 2) current node positions of ``scene``'s mesh (m).
    """
    from ..errors import InvalidInputError

    if not all(hasattr(scene, name) for name in ("triangles", "gradients", "solid")):
        raise InvalidInputError(f"scene must be an fdem.Scene, got {type(scene).__name__}")
    n = len(scene.masses)
    positions = np.asarray(positions, dtype=np.float64)
    if positions.shape != (n, 2) or not np.isfinite(positions).all():
        raise InvalidInputError(f"positions must be the scene's ({n}, 2) finite node "
                                f"positions, got shape {positions.shape}")
    x = positions[scene.triangles]  # (m, 3, 2)
    f = np.einsum("tai,taj->tij", x, scene.gradients)
    c = f[:, 0, 0] + f[:, 1, 1]
    s = f[:, 1, 0] - f[:, 0, 1]
    norm = np.hypot(c, s)
    c, s = c / norm, s / norm
    rotation = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    stretch = np.einsum("tji,tjk->tik", rotation, f)
    strain = 0.5 * (stretch + stretch.transpose(0, 2, 1)) - np.eye(2)
    lam, mu = scene.solid.lame_lambda, scene.solid.shear_modulus
    trace = strain[:, 0, 0] + strain[:, 1, 1]
    biot = 2.0 * mu * strain + lam * trace[:, None, None] * np.eye(2)
    piola = np.einsum("tij,tjk->tik", rotation, biot)
    sigma = np.einsum("tij,tkj->tik", piola, f) / np.linalg.det(f)[:, None, None]
    shear = 0.5 * (sigma[:, 0, 1] + sigma[:, 1, 0])
    return np.column_stack([sigma[:, 0, 0], sigma[:, 1, 1], shear])
