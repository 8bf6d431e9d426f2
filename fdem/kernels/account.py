"""The energy account of a state (numba kernel): every term of the balance of
``docs/theory.md``, *The energy account*, and the measures read with it."""

from __future__ import annotations

import numpy as np

from ..config import kernel
from .cohesive import cohesive_energy, failed_face_gaps
from .columns import (
    DAMAGE,
    ENERGY_COLUMNS,
    FADE0,
    FAILED,
    FRAGMENT_SLIDING,
    G_I,
    G_II,
    W_F,
    Y_TOP,
)
from .fragment_contact import fragment_energy, spring_energy
from .law import handover_windows
from .platen import platen_energy
from .triangle import triangle_forces, triangle_jacobian

__all__ = ["energies"]


@kernel
def energies(nodes, dt, solid, cohesive, platens, damping, contact, clock):
    """The energy account of the current state (J per unit thickness), in a fixed order;
    the arguments are those of :func:`fdem.kernels.step.advance` (:mod:`fdem.kernels.groups`).

    Returns an array ordered as :data:`ENERGY_COLUMNS`. ``kinetic_shadow`` is
    ``-dt^2/8 sum m |a|^2``: added to the kinetic energy it gives the leapfrog kinetic
    energy ``m v_{n-1/2} . v_{n+1/2} / 2``, with which the central-difference scheme
    conserves energy exactly for a linear system (so the balance measures physics, not the
    scheme's bounded oscillation of ``m v_n^2 / 2``). The fracture energies are
    ``sum_k L_k G_k``, the last entries are the smallest triangle Jacobian, the deepest
    platen penetration, the number of failed elements and the largest damage, the
    half-widths of the platen contacts; ``fragment_contact`` is the energy of the
    fragment-contact ``pairs`` (:func:`fdem.kernels.fragment_contact.fragment_energy`)
    and of the tangential springs in their state rows ``pair_state``
    (:func:`fdem.kernels.fragment_contact.spring_energy`),
    ``failed_overlap`` the deepest overlap of the faces of a failed cohesive element that
    face each other and that its compression penalty alone holds (closer than the
    handover window's start, where fragment contact, which measures its own, is off),
    ``failed_slip`` their largest tangential slip over the reference face length,
    ``fragment_friction`` the energy friction between fragments dissipated: on the faces
    of failed elements (state column ``W_f``) and between contact pairs (the clock's
    ``fragment_sliding``).
    """
    x, v, a, mass, _ = nodes
    triangles, gradients, areas, lam, mu = solid
    side_a, side_b, weights, law, state = cohesive
    contact_nodes, contact_weights, contact_offsets, platen, friction_state, friction_work = \
        platens
    damping_work = damping.work
    pairs, copies, contact_stiffness, pair_state = (contact.pairs, contact.copies,
                                                    contact.stiffness, contact.state)
    y_top = clock[Y_TOP]
    sliding = clock[FRAGMENT_SLIDING]
    result = np.zeros(len(ENERGY_COLUMNS))
    scratch = np.empty((3, 2))
    kinetic = 0.0
    shadow = 0.0
    for i in range(len(x)):
        kinetic += 0.5 * mass[i] * (v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
        shadow -= 0.125 * dt * dt * mass[i] * (a[i, 0] * a[i, 0] + a[i, 1] * a[i, 1])
    strain = 0.0
    min_jacobian = np.inf
    for t in range(len(triangles)):
        strain += triangle_forces(t, t + 1, x, triangles, gradients, areas, lam, mu, scratch,
                                  -3 * t)
        min_jacobian = min(min_jacobian, triangle_jacobian(t, x, triangles, gradients))
    cohesive = 0.0
    fracture_i = 0.0
    fracture_ii = 0.0
    sliding_faces = 0.0
    n_failed = 0
    max_damage = 0.0
    for k in range(len(side_a)):
        cohesive += cohesive_energy(k, x, side_a, side_b, weights, law, state)
        fracture_i += 2.0 * weights[k] * state[k, G_I]
        fracture_ii += 2.0 * weights[k] * state[k, G_II]
        sliding_faces += state[k, W_F]
        if state[k, FAILED] != 0.0:
            n_failed += 1
        max_damage = max(max_damage, state[k, DAMAGE])
    damping = 0.0
    for i in range(len(x)):
        damping += damping_work[i]
    contact, deepest, half_top, half_bottom = platen_energy(
        x, y_top, contact_nodes, contact_weights, contact_offsets, platen, friction_state)
    friction = 0.0
    for j in range(len(friction_work)):
        friction += friction_work[j]
    result[0] = kinetic
    result[1] = shadow
    result[2] = strain
    result[3] = cohesive
    result[4] = fracture_i
    result[5] = fracture_ii
    result[6] = damping
    result[7] = contact
    result[8] = friction
    result[9] = min_jacobian
    result[10] = deepest
    result[11] = n_failed
    result[12] = max_damage
    result[13] = half_top
    result[14] = half_bottom
    result[15] = (fragment_energy(x, pairs, triangles, copies, contact_stiffness,
                                  handover_windows(law), pair_state)
                  + spring_energy(pair_state))
    result[16], result[17] = failed_face_gaps(x, side_a, side_b, weights, state, law[FADE0])
    result[18] = sliding_faces + sliding
    return result
