"""Shared fixtures: the kernels' law table and an independent (scikit-fem) linear system of
a cohesive scene."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp


@pytest.fixture(scope="session")
def law() -> np.ndarray:
    """The kernel tests' law: :data:`kernel_support.LAW` (Table 1's) as the kernels take it."""
    from kernel_support import LAW

    from fdem.kernels.law import law_array

    return law_array(LAW)


def _skfem_system(scene) -> tuple[sp.csr_matrix, np.ndarray]:
    """(2 n, 2 n) stiffness and (2 n,) lumped masses, dofs ordered ``2 node + component``.

    The plane-strain CST stiffness and the consistent mass are assembled by scikit-fem on
    the scene's own (duplicated) nodes; the masses are the row sums of the consistent mass.
    The cohesive penalty springs are added here: at each node pair ``(a, b)`` of each
    element the block ``w (kn n n^T + ks t t^T)``, ``w = L / 2``, couples the two nodes as
    ``[[K, -K], [-K, K]]``. :mod:`fdem.linear` is not used: it is what is checked.
    """
    import skfem
    from skfem.helpers import dot
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    solid = scene.solid
    mesh = skfem.MeshTri(np.array(scene.points, dtype=float).T,
                         np.array(scene.triangles, dtype=np.int64).T)
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP1()))
    # lame_parameters gives the 3D constants, which are the plane-strain ones
    lam, mu = lame_parameters(solid.E, solid.nu)
    assert np.isclose(lam, solid.E * solid.nu / ((1 + solid.nu) * (1 - 2 * solid.nu)))
    assert np.isclose(mu, solid.E / (2 * (1 + solid.nu)))

    @skfem.BilinearForm
    def mass(u, v, w):
        return solid.density * dot(u, v)

    # skfem dof of (node, component) -> 2 node + component
    order = np.empty(2 * scene.n_nodes, dtype=np.int64)
    order[0::2] = basis.nodal_dofs[0]
    order[1::2] = basis.nodal_dofs[1]
    stiffness = skfem.asm(linear_elasticity(lam, mu), basis).tocsr()[order][:, order]
    masses = np.asarray(skfem.asm(mass, basis).sum(axis=1)).ravel()[order]

    if scene.n_cohesive:
        m, law = scene.mesh, scene.law
        n, t = m.cohesive_normals, m.cohesive_tangents
        w = 0.5 * m.cohesive_lengths
        block = w[:, None, None] * (law.kn * n[:, :, None] * n[:, None, :]
                                    + law.ks * t[:, :, None] * t[:, None, :])
        rows, cols, values = [], [], []
        for j in range(2):
            a, b = m.cohesive_side_a[:, j], m.cohesive_side_b[:, j]
            for p, q, sign in ((a, a, 1.0), (b, b, 1.0), (a, b, -1.0), (b, a, -1.0)):
                for i in range(2):
                    for k in range(2):
                        rows.append(2 * p + i)
                        cols.append(2 * q + k)
                        values.append(sign * block[:, i, k])
        springs = sp.csr_matrix(
            (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
            shape=stiffness.shape)
        stiffness = (stiffness + springs).tocsr()
    return stiffness, masses


@pytest.fixture(scope="session")
def skfem_system():
    """``skfem_system(scene) -> (K, m)``, see :func:`_skfem_system`."""
    return _skfem_system
