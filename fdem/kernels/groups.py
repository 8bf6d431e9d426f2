"""The arguments of the step driver and the energy account, in named groups.

Each group is a :class:`typing.NamedTuple` of the arrays (and the few scalars) that
belong together; numba passes them as tuples and unpacks them at no cost. The solver
builds them from its state before each chunk of steps (:mod:`fdem.solver`); the arrays are
shared, not copied, so the kernels' updates land in the solver's state.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Assembly", "Cohesive", "Damping", "FragmentContact", "Nodes", "Platens", "Solid"]


class Nodes(NamedTuple):
    """Positions, velocities and accelerations (n, 2) at the current full step, the
    lumped masses (n,) and the inverse masses (n, 2): ``1 / m_i`` for a free degree of
    freedom, 0 for a fixed one (whose velocity must start at 0)."""

    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    mass: np.ndarray
    inverse_mass: np.ndarray


class Solid(NamedTuple):
    """The constant-strain triangles: corners (t, 3), reference shape-function gradients
    (t, 3, 2), reference areas (t,), and the Lame constants (Pa)."""

    triangles: np.ndarray
    gradients: np.ndarray
    areas: np.ndarray
    lam: float
    mu: float


class Cohesive(NamedTuple):
    """The cohesive elements: the nodes of their two sides (k, 2 each), their integration
    weights, the law (:data:`fdem.kernels.columns.LAW_COLUMNS`) and their state
    (:data:`fdem.kernels.columns.STATE_COLUMNS`)."""

    side_a: np.ndarray
    side_b: np.ndarray
    weights: np.ndarray
    law: np.ndarray
    state: np.ndarray


class Platens(NamedTuple):
    """The platen contacts: their nodes, tributary lengths and offsets, the platens'
    parameters (:data:`fdem.kernels.columns.PLATEN_COLUMNS`), and each contact's
    friction spring (2) and the work friction dissipated there."""

    nodes: np.ndarray
    weights: np.ndarray
    offsets: np.ndarray
    parameters: np.ndarray
    friction_state: np.ndarray
    friction_work: np.ndarray


class Damping(NamedTuple):
    """Mass-proportional damping: its coefficient (1/s) and the time over which the
    reference velocity is averaged (s), the reference velocity (n, 2), the damping force
    (n, 2) and the work it did per node."""

    alpha: float
    tau: float
    reference: np.ndarray
    force: np.ndarray
    work: np.ndarray


class Assembly(NamedTuple):
    """The force rows of the parallel assembly: the slot table
    (:attr:`fdem.Scene.force_table`) and the component-major buffer (2, rows)."""

    slot_table: np.ndarray
    buffer: np.ndarray


class FragmentContact(NamedTuple):
    """Contact between fragments (:mod:`fdem.kernels.fragment_contact`): whether it is on,
    the candidate pairs and the copies of the corners each shares, each target
    triangle's stiffnesses, the contact force (n, 2), the nodes the pairs read, where
    they were when the pairs were built and half the skin of the candidate list, the
    pairs' state (:data:`fdem.kernels.columns.PAIR_COLUMNS`) and the friction force."""

    on: bool
    pairs: np.ndarray
    copies: np.ndarray
    stiffness: np.ndarray
    force: np.ndarray
    nodes: np.ndarray
    built_at: np.ndarray
    half_skin: float
    state: np.ndarray
    friction_force: np.ndarray
