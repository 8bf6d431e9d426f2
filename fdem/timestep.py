"""Stable time step of the coupled system: solid, cohesive springs, platen and fragment contact.

Notes
-----
For a lumped mass ``M`` the largest eigenvalue of ``M^-1 K`` is bounded by its largest
absolute row sum (Gershgorin), ``omega_max^2 <= max_i sum_j |K_ij| / m_i``, summed over
every term that stiffens degree of freedom ``i``: its triangle, its cohesive node pairs,
(for a node that may touch a platen) the contact penalties, and, with fragment contact,
the penalty of its faces pressed into other triangles
(:meth:`fdem.FragmentContact.time_step_rows`). The
central-difference limit ``2 / omega_max`` is therefore bounded below by ``2 / sqrt(max_i ...)``,
the estimate returned; with damping of coefficient ``alpha`` (mass proportional) it is
multiplied by ``sqrt(1 + xi^2) - xi``, ``xi = alpha / (2 omega_max)``. Each term alone
gives its own limit; the one that dominates the critical row is named.

Stable is not enough for a one-sided penalty. A node that bounces on a platen spring
``k`` (``omega_c^2 = k / m``) enters it at a random phase of the step, and the central
difference returns it with a kinetic energy that depends on that phase. Averaged over
entry phases, the energy out over the energy in stays near 1 only up to
``omega_c dt = 0.6`` and grows beyond (``tests/test_timestep.py`` integrates the bounce;
the ratios: ``docs/validation/measurements.md``). A stiff platen that limits the step
alone gets 1.6 from the default safety 0.8: a node chattering at the edge of the contact
gains energy at every bounce. So the step chosen also keeps ``omega_c dt <= 0.6``
(:data:`CONTACT_OMEGA_DT`) for every node's platen spring: ``dt <= resolution = 0.3 x``
the platen term's own limit. At the default platen penalty it changes nothing on the
meshes of the studies; it binds where the cohesive springs are soft against the solid or
absent.

The faces that failures free touch the platens too (:mod:`fdem.solver`): each end of a
freed face adds the platen row ``kp L / 2`` to its node. The solver adds these rows to the
bound as the faces free (:func:`time_step_of`) and lowers the step when the limit falls;
the history records the step, the limit and the limiting term at every sample.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .linear import cohesive_pair_blocks, triangle_stiffness

__all__ = ["CONTACT_OMEGA_DT", "TimeStep", "platen_rows", "row_sums", "stable_time_step",
           "time_step_of"]

CONTACT_OMEGA_DT = 0.6
"""Largest ``omega_c dt`` of a node's platen spring in the step chosen (module notes)."""


class TimeStep(NamedTuple):
    """The stable limit (s), the step used, and the limits of each term alone.

    ``resolution`` is the largest step that resolves the platen springs,
    ``CONTACT_OMEGA_DT x contact / 2``; the step chosen is ``min(safety x limit,
    resolution)``, and ``resolved`` says that the second one chose it.
    """

    limit: float
    dt: float
    safety: float
    limiting: str
    solid: float
    cohesive: float
    contact: float
    forced: bool
    fragment: float = float("inf")
    resolution: float = float("inf")
    resolved: bool = False


def _limit(row_sums: np.ndarray, masses: np.ndarray) -> float:
    peak = float(np.max(row_sums / masses[:, None])) if row_sums.size else 0.0
    return 2.0 / math.sqrt(peak) if peak > 0 else math.inf


def row_sums(scene) -> dict[str, np.ndarray]:
    """(n, 2) absolute row sums of the stiffness, per term."""
    n = scene.n_nodes
    solid = np.zeros((n, 2))
    k_e = triangle_stiffness(scene.gradients, scene.areas, scene.solid.lame_lambda,
                             scene.solid.shear_modulus)
    sums = np.abs(k_e).sum(axis=2).reshape(-1, 3, 2)
    np.add.at(solid, scene.triangles, sums)
    cohesive = np.zeros((n, 2))
    if scene.n_cohesive:
        blocks, pairs = cohesive_pair_blocks(scene.mesh, scene.law.kn, scene.law.ks)
        per_row = 2.0 * np.abs(blocks).sum(axis=2)  # the block and its negative partner
        np.add.at(cohesive, pairs[:, 0], per_row)
        np.add.at(cohesive, pairs[:, 1], per_row)
    contact = platen_rows(scene, scene.contact_nodes, scene.contact_weights)
    terms = {"solid": solid, "cohesive": cohesive, "contact": contact}
    if scene.has_fragment_contact:
        terms["fragment"] = scene.contact.time_step_rows(
            scene.n_nodes, scene.triangles, scene.edge_lengths,
            scene.fragment_contact_penalty, scene.fragment_vertex_stiffness)
    return terms


def platen_rows(scene, nodes: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(n, 2) platen-contact row sums of ``nodes`` with tributary lengths ``weights``: the
    penalty ``kp w`` on y and, with friction, the tangential spring ``kp w`` on x."""
    return scene.platens.time_step_rows(scene.n_nodes, nodes, weights)


def stable_time_step(scene, *, contact: bool = True) -> TimeStep:
    """Estimate the stable step of ``scene`` and choose the step to use.

    Every node on the boundary counts the platen penalty (one platen: touching both at
    once needs a particle one element high). ``contact=False`` leaves it out.
    """
    terms = row_sums(scene)
    if not contact:
        terms["contact"][:] = 0.0
    return time_step_of(scene, terms)


def time_step_of(scene, terms: dict[str, np.ndarray]) -> TimeStep:
    """The stable limit of the row sums ``terms`` (:func:`row_sums`, with any platen rows
    the run added since, :func:`platen_rows`) and the step chosen from it for ``scene``."""
    masses = scene.masses
    total = sum(terms.values())
    limit = _limit(total, masses)
    critical = np.unravel_index(np.argmax(total / masses[:, None]), total.shape)
    limiting = max(terms, key=lambda name: terms[name][critical])
    alpha = scene.damping_coefficient
    if alpha > 0 and math.isfinite(limit):
        xi = alpha * limit / 4.0  # alpha / (2 omega_max) with omega_max = 2 / limit
        limit *= math.sqrt(1.0 + xi * xi) - xi
    contact_limit = _limit(terms["contact"], masses)
    resolution = 0.5 * CONTACT_OMEGA_DT * contact_limit
    numerics = scene.numerics
    forced = numerics.dt is not None
    dt = numerics.dt if forced else min(numerics.safety * limit, resolution)
    return TimeStep(limit=limit, dt=float(dt), safety=numerics.safety, limiting=limiting,
                    solid=_limit(terms["solid"], masses),
                    cohesive=_limit(terms["cohesive"], masses),
                    contact=contact_limit, forced=forced,
                    fragment=_limit(terms["fragment"], masses) if "fragment" in terms
                    else math.inf,
                    resolution=resolution,
                    resolved=not forced and resolution < numerics.safety * limit)
