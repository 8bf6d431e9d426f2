"""The explicit central-difference driver and the energy account (numba kernels).

Notes
-----
Velocity Verlet (central difference) with the lumped mass ``m_i``:

    v_{n+1/2} = v_n + dt/2 a_n,   x_{n+1} = x_n + dt v_{n+1/2},
    a_{n+1} = (f_coh + f_c - f_int - f_damp)(x_{n+1}) / m,
    v_{n+1} = v_{n+1/2} + dt/2 a_{n+1}.

Damping is mass-proportional, ``f_damp,i = alpha m_i (v_{n+1/2,i} - v_ref,i)``, relative
to the platens' affine field (``tau = 0``) or to each node's running mean
``v_ref += (v_{n+1/2} - v_ref) dt / tau``; its work is the trapezoid
``(f_damp,n + f_damp,n+1) . (x_{n+1} - x_n) / 2``, the work the leapfrog update does with
it, summed by force (only a call's last damping force is stored, for the next call's
first drift).

Every element writes the forces on its nodes into its own rows of one (2, rows) buffer
(triangle corner ``a`` of ``t`` in row ``a m + t``, cohesive node ``r`` of ``k`` in
``R_c + r n_k + k``, platen contact ``j`` in ``R_p + j``), and each node sums its rows
from a fixed-width table (:attr:`fdem.Scene.force_table`); a cohesive element before
onset writes side A only, which side B reads negated. No two threads write one row, so
the assembly is race-free and the results do not depend on the number of threads.
``docs/theory.md``, *Time integration, damping and the force buffer*.
"""

from __future__ import annotations

import math

import numpy as np
from numba import get_thread_id, prange

from ..config import driver, kernel, outlined
from .cohesive import cohesive_block
from .columns import (
    FAILED,
    FORCE_BOTTOM,
    FORCE_TOP,
    FRAGMENT_DEPTH,
    FRAGMENT_SLIDING,
    FRICTION,
    IMPULSE_BOTTOM,
    IMPULSE_TOP,
    ONSET,
    SPEED,
    TIME,
    WORK,
    Y_BOTTOM,
    Y_TOP,
    Y_TOP0,
)
from .fragment_contact import (
    fragment_contact,
)
from .law import handover_windows
from .platen import platen_contact
from .search import moved_beyond
from .triangle import corner_major, triangle_block

__all__ = ["advance"]

#: Elements per block of the parallel loops (one kernel call per block).
BLOCK = 256

#: Status codes of :func:`advance`: a cohesive element failed (with ``stop_on_failure``
#: or fragment contact, whose free faces then change), the state is not finite, a
#: fragment-contact node moved beyond half the skin of the candidate list.
OK, FAILURE_EVENT, NOT_FINITE, REBUILD = 0, 1, 2, 3


@outlined
def _drift(start, stop, dt, x, v, a, damping_force, damping_work):
    """``v += dt/2 a``, ``x += dt v`` for nodes ``start <= i < stop`` ((2, n) arrays), and
    the work of the damping force of the step before over this drift."""
    for d in range(2):
        for i in range(np.uint64(start), np.uint64(stop)):
            v[d, i] += 0.5 * dt * a[d, i]
            x[d, i] += dt * v[d, i]
            damping_work[i] -= 0.5 * dt * damping_force[d, i] * v[d, i]


@outlined
def _update_nodes(start, stop, dt, x, v, a, mass, inverse_mass, buffer, slot_table, alpha, tau,
                  reference, damping_force, damping_work, speed, y_bottom, height, last,
                  contact_force, fragments, own, work):
    """Sum each node's force rows, add damping, and finish the step for nodes in the block.

    The arrays are (2, n) (component-major), ``buffer`` (2, rows); ``contact_force`` is
    (n, 2). On entry ``v`` holds ``v_{n+1/2}``; the new acceleration gives ``v_{n+1}``,
    and unless ``last`` the next half kick and drift follow at once (leapfrog), so a step
    makes one pass over the nodes; ``a`` is written only on the ``last`` step (no other
    step reads it). With ``fragments`` the fragment-contact forces ``contact_force`` are
    added. With ``own`` node i's first row is buffer row i (its triangle's, in a
    corner-major mesh), which ``slot_table`` then leaves out.

    The indexed sum comes first, into rows 0-1 of the block-sized scratch ``work`` (which
    stays in the L1 cache); the loops after it read consecutive entries only and run on
    SIMD lanes.
    """
    force = work[:2]
    damping = work[2:4]
    for i in range(start, stop):
        if fragments:
            fx = contact_force[i, 0]
            fy = contact_force[i, 1]
        else:
            fx = 0.0
            fy = 0.0
        if own:
            fx += buffer[0, i]
            fy += buffer[1, i]
        # fixed width (padding reads a zero row): no mispredicted loop exits. A negative
        # entry ~r is row r negated (exact): a side-B node of an intact cohesive element
        for s in range(slot_table.shape[1]):
            r = slot_table[i, s]
            # branch-free (the signs follow no pattern): negative is -1 or 0
            negative = r >> 31
            row = r ^ negative
            sign = float(negative | 1)
            fx += sign * buffer[0, row]
            fy += sign * buffer[1, row]
        force[0, i - start] = fx
        force[1, i - start] = fy
    # unsigned indices: no negative-index wraparound, which would keep the loops scalar
    first = np.uint64(start)
    count = np.uint64(stop - start)
    if alpha > 0.0:
        if tau > 0.0:
            relax = dt / tau
            for j in range(count):
                i = first + j
                c = alpha * mass[i]
                damping[0, j] = -c * (v[0, i] - reference[0, i])
                damping[1, j] = -c * (v[1, i] - reference[1, i])
                reference[0, i] += (v[0, i] - reference[0, i]) * relax
                reference[1, i] += (v[1, i] - reference[1, i]) * relax
        else:
            for j in range(count):
                i = first + j
                c = alpha * mass[i]
                damping[0, j] = -c * v[0, i]
                damping[1, j] = -c * (v[1, i] + speed * (x[1, i] - y_bottom) / height)
    else:
        for d in range(2):
            for j in range(count):
                damping[d, j] = 0.0
    # inverse_mass[d, i] is 1 / m_i for a free degree of freedom and 0 for a fixed one (whose
    # velocity starts at 0 and so stays 0). The damping force's work is the trapezoid over
    # the drifts on either side of the step, (dt/2) f . (v_{n+1/2} + v_{n+3/2}): the
    # second half is added here when the next drift follows at once, else by the next
    # call's first drift from the force kept in damping_force
    for d in range(2):
        # one row when both degrees of freedom of every node are free (1 / m_i)
        inverse = inverse_mass[min(d, inverse_mass.shape[0] - 1)]
        if last:
            for j in range(count):
                i = first + j
                damping_work[i] -= 0.5 * dt * damping[d, j] * v[d, i]
                a[d, i] = inverse[i] * (force[d, j] + damping[d, j])
                v[d, i] += 0.5 * dt * a[d, i]
                damping_force[d, i] = damping[d, j]
        else:
            # v_{n+3/2} = v_{n+1/2} + dt a_{n+1}, then the drift of the next step
            for j in range(count):
                i = first + j
                half = v[d, i]
                v[d, i] += dt * (inverse[i] * (force[d, j] + damping[d, j]))
                x[d, i] += dt * v[d, i]
                damping_work[i] -= 0.5 * dt * damping[d, j] * (half + v[d, i])


#: Rows of the per-thread block scratch (the most a block kernel uses: the cohesive
#: elements' 8 coordinates and their QUADS measure).
SCRATCH_ROWS = 9


@kernel
def _work(scratch):
    """This thread's block scratch (a fresh one should the thread id exceed the rows
    allocated, so that two threads never share one)."""
    thread = get_thread_id()
    if thread < scratch.shape[0]:
        return scratch[thread]
    return np.empty((scratch.shape[1], scratch.shape[2]))


@outlined
def _to_components(source, target):
    """``target[d, i] = source[i, d]`` ((n, 2) to (2, n))."""
    for i in range(source.shape[0]):
        target[0, i] = source[i, 0]
        target[1, i] = source[i, 1]


@outlined
def _from_components(source, target):
    """``target[i, d] = source[d, i]`` ((2, n) to (n, 2))."""
    for i in range(target.shape[0]):
        target[i, 0] = source[0, i]
        target[i, 1] = source[1, i]


@outlined
def _point_cohesive_rows(side_b, state, slot_table, row):
    """Point the side-B entries of ``slot_table`` of each cohesive element at the rows its
    state needs: ``~(row + j n_k + k)`` (side A's force, negated) before onset, its own
    ``row + (j + 2) n_k + k`` once past onset or failed (:attr:`fdem.Scene.force_table`)."""
    n_k = side_b.shape[0]
    for k in range(n_k):
        broken = state[k, ONSET] != 0.0 or state[k, FAILED] != 0.0
        for j in range(2):
            node = side_b[k, j]
            shared = ~(row + j * n_k + k)
            own = row + (j + 2) * n_k + k
            for s in range(slot_table.shape[1]):
                if slot_table[node, s] == shared or slot_table[node, s] == own:
                    slot_table[node, s] = own if broken else shared


@driver
def advance(n_steps, dt, clock, nodes, solid, cohesive, platens, damping, assembly, contact,
            stop_on_failure, threads=1):
    """Advance ``n_steps`` explicit steps in place; return ``(status, steps_done)``.

    The arguments come in the named groups of :mod:`fdem.kernels.groups` (``nodes``,
    ``solid``, ``cohesive``, ``platens``, ``damping``, ``assembly`` and the fragment
    ``contact``); ``clock`` (:data:`fdem.kernels.columns.CLOCK_COLUMNS`) holds time,
    external work, platen forces and the top platen position.
    The run returns early with status 1 after the step in which a cohesive element
    failed (if ``stop_on_failure`` or ``fragments``), with status 3 after a step in which
    a node of ``fragment_nodes`` moved more than ``half_skin`` from ``built_at`` (the
    fragment contact's candidate ``pairs`` must be rebuilt), and with status 2 if the
    state is not finite.

    Fragment contact (``fragments``): the forces of the candidate pairs
    (:func:`fdem.kernels.fragment_contact.fragment_contact`, ``copies`` the copies of the
    corners each pair shares, ``pair_state`` (pairs, 7) the pairs' state rows) go to
    ``contact_force``;
    with friction between fragments (``law[friction] > 0``) the tangential springs of the
    pairs' faces (in ``pair_state``) are updated, their forces go to
    ``friction_force`` too, and the energy their returns onto the Coulomb cone dissipate
    is added to the clock's ``fragment_sliding``.
    The platen contacts (``contact_nodes``, their tributary lengths ``contact_weights``,
    offsets ``contact_offsets``, friction springs and work) are the boundary's, whose forces
    have buffer rows, then, with fragment contact, one per end of each face that a failure
    freed, whose forces go to ``contact_force`` (set there before the fragment contact's
    are added).
    ``slot_table`` (:attr:`fdem.Scene.force_table`) is updated in place: the entries of the
    side-B nodes of cohesive elements past onset are pointed at their own rows.
    ``threads`` is the number of threads the parallel loops run on
    (``numba.get_num_threads()``), which sizes their per-thread scratch.

    The steps run on component-major (2, n) copies of the nodal arrays, made on entry
    and written back on return, and ``buffer`` is (2, rows) (rows: see
    :attr:`fdem.Scene.force_table`), so that the element and node loops read
    consecutive entries.
    """
    x, v, a, mass, inverse_mass = nodes
    triangles, gradients, areas, lam, mu = solid
    side_a, side_b, weights, law, state = cohesive
    contact_nodes, contact_weights, contact_offsets, platen, friction_state, friction_work = \
        platens
    alpha, tau, reference, damping_force, damping_work = damping
    slot_table, buffer = assembly
    (fragments, pairs, copies, contact_stiffness, contact_force, fragment_nodes, built_at,
     half_skin, pair_state, friction_force) = contact
    n_nodes = len(x)
    n_triangles = len(triangles)
    n_cohesive = len(side_a)
    n_resisting = 3 * n_triangles
    contact_row = n_resisting + 4 * n_cohesive
    triangle_blocks = (n_triangles + BLOCK - 1) // BLOCK
    cohesive_blocks = (n_cohesive + BLOCK - 1) // BLOCK
    speed = platen[SPEED]
    y_bottom = platen[Y_BOTTOM]
    # the boundary's platen contacts have rows in the buffer; those after them, of faces
    # that failures freed, write to contact_force (with fragment contact only)
    n_boundary = buffer.shape[1] - 1 - contact_row
    n_freed = len(contact_nodes) - n_boundary
    freed_force = np.empty((max(n_freed, 0), 2))
    status = OK
    done = 0
    xc = np.empty((2, n_nodes))
    vc = np.empty((2, n_nodes))
    ac = np.empty((2, n_nodes))
    uniform = True
    for i in range(n_nodes):
        if inverse_mass[i, 0] != inverse_mass[i, 1]:
            uniform = False
            break
    inverse_mass_c = np.empty((2 if not uniform else 1, n_nodes))
    reference_c = np.empty((2, n_nodes))
    damping_c = np.empty((2, n_nodes))
    _to_components(x, xc)
    _to_components(v, vc)
    _to_components(a, ac)
    if uniform:
        inverse_mass_c[0] = inverse_mass[:, 0]
    else:
        _to_components(inverse_mass, inverse_mass_c)
    _to_components(reference, reference_c)
    _to_components(damping_force, damping_c)
    g = np.empty((6, n_triangles))
    for t in range(n_triangles):
        for c in range(3):
            g[2 * c, t] = gradients[t, c, 0]
            g[2 * c + 1, t] = gradients[t, c, 1]
    # a corner-major mesh (fdem.insert_cohesive) reads its corners in place, and a node's
    # triangle row is the node's own
    own = corner_major(triangles, n_nodes)
    # node blocks: in a corner-major mesh block b holds the corners of triangle block b
    # (three runs of nodes), so that a thread updates the nodes whose triangle forces it
    # computed and reads them from its own cache
    segments = 3 if own else 1
    span = n_triangles if own else n_nodes
    node_blocks = (span + BLOCK - 1) // BLOCK
    # block-sized scratch, one per thread (allocated here: an allocation inside the step
    # loop costs tens of ns, and hundreds under tracemalloc, which takes the GIL)
    scratch = np.empty((max(threads, 1), SCRATCH_ROWS, BLOCK))
    active = np.zeros(n_cohesive, dtype=np.int8)
    for k in range(n_cohesive):
        if state[k, ONSET] != 0.0 or state[k, FAILED] != 0.0:
            active[k] = 1
    window = handover_windows(law)
    _point_cohesive_rows(side_b, state, slot_table, n_resisting)
    # (n, 2) views of the component-major arrays for the kernels that index by node
    nodes_x = xc.T
    nodes_v = vc.T
    # ... and node-major copies for fragment contact, which reads the nodes of its pairs
    # in no order: in a view a node's two coordinates lie 8 n bytes apart, two cache
    # misses instead of one (the contact of a crushed particle ran twice as slowly)
    positions = np.empty((n_nodes if fragments else 0, 2))
    velocities = np.empty((n_nodes if fragments else 0, 2))
    rows = buffer.T
    for b in prange(node_blocks):
        for c in range(segments):
            _drift(c * span + b * BLOCK, c * span + min((b + 1) * BLOCK, span), dt, xc, vc,
                   ac, damping_c, damping_work)
        if own:
            triangle_block(b * BLOCK, min((b + 1) * BLOCK, n_triangles), xc, triangles, g,
                           areas, lam, mu, buffer, own, _work(scratch))
    for step in range(n_steps):
        time = clock[TIME] + dt
        y_top = platen[Y_TOP0] - speed * time
        # the element loops stay in this function: prange parallelises only here. The
        # triangles of a corner-major mesh are done with their nodes (below)
        if not own:
            for b in prange(triangle_blocks):
                triangle_block(b * BLOCK, min((b + 1) * BLOCK, n_triangles), xc, triangles,
                               g, areas, lam, mu, buffer, own, _work(scratch))
        failed = 0
        onsets = 0
        for b in prange(cohesive_blocks):
            failed_b, onsets_b = cohesive_block(b * BLOCK, min((b + 1) * BLOCK, n_cohesive),
                                                xc, side_a, side_b, weights, law, state,
                                                active, buffer, n_resisting, _work(scratch))
            failed += failed_b
            onsets += onsets_b
        force_top, force_bottom = platen_contact(
            nodes_x, nodes_v, dt, y_top, contact_nodes[:n_boundary],
            contact_weights[:n_boundary], contact_offsets[:n_boundary], platen,
            friction_state[:n_boundary], friction_work[:n_boundary], rows, contact_row)
        moved = False
        if fragments:
            coulomb = law[FRICTION]
            _from_components(xc, positions)
            if coulomb > 0.0 or n_freed > 0:
                _from_components(vc, velocities)
            for j in range(len(fragment_nodes)):
                i = fragment_nodes[j]
                contact_force[i, 0] = 0.0
                contact_force[i, 1] = 0.0
                if coulomb > 0.0:
                    friction_force[i, 0] = 0.0
                    friction_force[i, 1] = 0.0
            if n_freed > 0:
                # the platen contacts of freed faces go with the fragment contact's forces
                top, bottom = platen_contact(
                    positions, velocities, dt, y_top, contact_nodes[n_boundary:],
                    contact_weights[n_boundary:], contact_offsets[n_boundary:], platen,
                    friction_state[n_boundary:], friction_work[n_boundary:], freed_force, 0)
                force_top += top
                force_bottom += bottom
                # a node may have several such contacts (one per end of a freed face)
                for j in range(n_freed):
                    i = contact_nodes[n_boundary + j]
                    contact_force[i, 0] = 0.0
                    contact_force[i, 1] = 0.0
                for j in range(n_freed):
                    i = contact_nodes[n_boundary + j]
                    contact_force[i, 0] += freed_force[j, 0]
                    contact_force[i, 1] += freed_force[j, 1]
            depth, lost = fragment_contact(positions, pairs, triangles, copies,
                                           contact_stiffness, window, contact_force, velocities,
                                           dt, coulomb, pair_state, friction_force)
            clock[FRAGMENT_DEPTH] = max(clock[FRAGMENT_DEPTH], depth)
            if coulomb > 0.0:
                for j in range(len(fragment_nodes)):
                    i = fragment_nodes[j]
                    contact_force[i, 0] += friction_force[i, 0]
                    contact_force[i, 1] += friction_force[i, 1]
                clock[FRAGMENT_SLIDING] += lost
            moved = moved_beyond(positions, built_at, fragment_nodes, half_skin)
        if failed > 0 or onsets > 0:
            # the side-B nodes of the elements past onset now read their own rows
            _point_cohesive_rows(side_b, state, slot_table, n_resisting)
        clock[WORK] += 0.5 * (clock[FORCE_TOP] + force_top) * speed * dt
        # the same trapezoid as the work, so that a sample's mean force is a load cell's
        # reading over its interval (a stiff contact chatters faster than the samples)
        clock[IMPULSE_TOP] += 0.5 * (clock[FORCE_TOP] + force_top) * dt
        clock[IMPULSE_BOTTOM] += 0.5 * (clock[FORCE_BOTTOM] + force_bottom) * dt
        clock[TIME] = time
        clock[FORCE_TOP] = force_top
        clock[FORCE_BOTTOM] = force_bottom
        clock[Y_TOP] = y_top
        done += 1
        stop = (stop_on_failure or fragments) and failed > 0
        # the last step ends on full-step velocities; the others go on to the next drift
        last = stop or moved or step == n_steps - 1
        for b in prange(node_blocks):
            work = _work(scratch)
            for c in range(segments):
                _update_nodes(c * span + b * BLOCK, c * span + min((b + 1) * BLOCK, span), dt,
                              xc, vc, ac, mass, inverse_mass_c, buffer, slot_table, alpha,
                              tau,
                              reference_c, damping_c, damping_work, speed, y_bottom,
                              y_top - y_bottom, last, contact_force, fragments, own, work)
            if own and not last:
                # the next step's forces of the triangles whose corners were just moved
                # (their rows are read by these nodes only): one parallel region less
                # per step, and the corners are still in this thread's cache
                triangle_block(b * BLOCK, min((b + 1) * BLOCK, n_triangles), xc, triangles,
                               g, areas, lam, mu, buffer, own, work)
        if stop:
            status = FAILURE_EVENT
            break
        if moved:
            status = REBUILD
            break
    _from_components(xc, x)
    _from_components(vc, v)
    _from_components(ac, a)
    _from_components(reference_c, reference)
    _from_components(damping_c, damping_force)
    for i in range(n_nodes):
        if not (math.isfinite(x[i, 0]) and math.isfinite(x[i, 1])
                and math.isfinite(v[i, 0]) and math.isfinite(v[i, 1])):
            status = NOT_FINITE
            break
    return status, done
