"""Linearised stiffness of a particle at its reference state (numpy and scipy.sparse).

Used for the stable time step (Gershgorin row sums) and for the stiffness the cohesive
penalty leaves the particle (a static solve). The explicit solver never assembles a matrix.

Notes
-----
Triangle ``t`` (plane-strain CST, gradients ``g_a``, area ``A``):
``K_{ai,bj} = A [lambda g_ai g_bj + mu (delta_ij g_a . g_b + g_aj g_bi)]``.
Cohesive node pair (weight ``w = L/2``, reference normal ``n`` and tangent ``t``):
``K_p = w (kn n n^T + ks t t^T)`` coupling its two nodes as ``[[K_p, -K_p], [-K_p, K_p]]``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .kernels.triangle import reference_gradients

__all__ = ["cohesive_pair_blocks", "lumped_masses", "stiffness_matrix", "triangle_stiffness"]


def triangle_stiffness(gradients: np.ndarray, areas: np.ndarray, lam: float,
                       mu: float) -> np.ndarray:
    """(m, 6, 6) element stiffness matrices, dofs ordered ``(a, i) -> 2 a + i``."""
    g = gradients
    eye = np.eye(2)
    k = (lam * np.einsum("tai,tbj->taibj", g, g)
         + mu * np.einsum("ij,tak,tbk->taibj", eye, g, g)
         + mu * np.einsum("taj,tbi->taibj", g, g))
    return (areas[:, None, None, None, None] * k).reshape(len(g), 6, 6)


def cohesive_pair_blocks(cohesive_mesh, kn: float, ks: float) -> tuple[np.ndarray, np.ndarray]:
    """(2 k, 2, 2) pair stiffness blocks and (2 k, 2) node pairs (side A node, side B node)."""
    n = cohesive_mesh.cohesive_normals
    t = cohesive_mesh.cohesive_tangents
    w = 0.5 * cohesive_mesh.cohesive_lengths
    block = w[:, None, None] * (kn * n[:, :, None] * n[:, None, :]
                                + ks * t[:, :, None] * t[:, None, :])
    pairs = np.concatenate([
        np.column_stack([cohesive_mesh.cohesive_side_a[:, 0], cohesive_mesh.cohesive_side_b[:, 0]]),
        np.column_stack([cohesive_mesh.cohesive_side_a[:, 1], cohesive_mesh.cohesive_side_b[:, 1]]),
    ])
    return np.concatenate([block, block]), pairs


def lumped_masses(points: np.ndarray, triangles: np.ndarray, density: float) -> np.ndarray:
    """Row-sum lumped masses: a third of each triangle's mass on each of its nodes."""
    areas, _ = reference_gradients(points, triangles)
    masses = np.zeros(len(points))
    np.add.at(masses, triangles, (density * areas / 3.0)[:, None])
    return masses


def stiffness_matrix(points, triangles, lam, mu, cohesive_mesh=None, kn=0.0,
                     ks=0.0) -> sp.csr_matrix:
    """Assembled (2 n, 2 n) stiffness: CSTs plus, if given, the cohesive penalty springs."""
    areas, gradients = reference_gradients(points, triangles)
    k_e = triangle_stiffness(gradients, areas, lam, mu)
    dofs = (2 * triangles[:, :, None] + np.arange(2)).reshape(-1, 6)
    rows = np.repeat(dofs, 6, axis=1).ravel()
    cols = np.tile(dofs, (1, 6)).ravel()
    values = k_e.ravel()
    if cohesive_mesh is not None and cohesive_mesh.n_cohesive:
        blocks, pairs = cohesive_pair_blocks(cohesive_mesh, kn, ks)
        pair_dofs = (2 * pairs[:, :, None] + np.arange(2)).reshape(-1, 4)
        full = np.block([[blocks, -blocks], [-blocks, blocks]])
        rows = np.concatenate([rows, np.repeat(pair_dofs, 4, axis=1).ravel()])
        cols = np.concatenate([cols, np.tile(pair_dofs, (1, 4)).ravel()])
        values = np.concatenate([values, full.ravel()])
    n = 2 * len(points)
    return sp.csr_matrix((values, (rows, cols)), shape=(n, n))


def _uniaxial_compliance(points, triangles, boundary_edges, stiffness) -> float:
    """``f . u`` under a unit uniaxial traction ``sigma_yy = -1`` on the boundary."""
    edge = points[boundary_edges[:, 1]] - points[boundary_edges[:, 0]]
    # outward normal of an edge with the body on its left: (e_y, -e_x) / |e|; t = sigma n
    force_y = 0.5 * edge[:, 0]  # -1 * n_y * |e| / 2 per node
    f = np.zeros(2 * len(points))
    np.add.at(f, 2 * boundary_edges[:, 0] + 1, force_y)
    np.add.at(f, 2 * boundary_edges[:, 1] + 1, force_y)
    # remove the three rigid modes by pinning x, y of one node and x of the node farthest in y
    low = int(np.argmin(points[:, 1]))
    high = int(np.argmax(points[:, 1]))
    pinned = np.array([2 * low, 2 * low + 1, 2 * high])
    keep = np.setdiff1d(np.arange(len(f)), pinned)
    u = spla.spsolve(stiffness[keep][:, keep].tocsc(), f[keep])
    return float(f[keep] @ u)


def stiffness_ratio(cohesive_mesh, solid, law) -> float:
    """Stiffness the cohesive penalty leaves a particle, relative to the intact solid.

    The ratio of compliances ``f . u`` of the intact mesh and of the mesh with cohesive
    springs on every internal edge, both under the same uniform uniaxial boundary
    traction (static, linear): 1 for rigid springs, ``1 / (1 + E / (kn h))`` for a 1D
    chain of elements of size h.
    """
    lam, mu = solid.lame_lambda, solid.shear_modulus
    intact = cohesive_mesh.merged()
    k_intact = stiffness_matrix(intact.points, intact.triangles, lam, mu)
    k_cohesive = stiffness_matrix(cohesive_mesh.points, cohesive_mesh.triangles, lam, mu,
                                  cohesive_mesh, law.kn, law.ks)
    c_intact = _uniaxial_compliance(intact.points, intact.triangles, intact.boundary_edges,
                                    k_intact)
    c_cohesive = _uniaxial_compliance(cohesive_mesh.points, cohesive_mesh.triangles,
                                      cohesive_mesh.boundary_nodes, k_cohesive)
    return c_intact / c_cohesive
