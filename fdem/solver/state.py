"""The arrays a run mutates, allocated once, and what the run does to them between chunks
of steps: contact lists, failures, ejected pieces, platen contacts of freed faces, the
platen speed and the step (see :mod:`fdem.solver`)."""

from __future__ import annotations

import logging
import math

import numba
import numpy as np

from ..config import PARALLEL_MIN_ELEMENTS
from ..kernels.account import energies
from ..kernels.cohesive import onset_measure
from ..kernels.columns import (
    CLOCK_COLUMNS,
    DN0,
    DS0,
    ENERGY_COLUMNS,
    FAILED,
    FRAGMENT_CREATED,
    FRAGMENT_DEPTH,
    FRICTION,
    N_LAW,
    N_PAIR,
    OFFSET,
    ONSET,
    PLATEN_COLUMNS,
    SPEED,
    TIME,
    WORK,
    Y_BOTTOM,
    Y_TOP,
    Y_TOP0,
)
from ..kernels.fragment_contact import fragment_energy, pair_potentials
from ..kernels.groups import (
    Assembly,
    Cohesive,
    Damping,
    FragmentContact,
    Nodes,
    Platens,
    Solid,
)
from ..kernels.law import initial_state, law_array
from ..kernels.platen import penetrations, platen_energy
from ..kernels.search import candidate_pairs, shared_copies
from ..kernels.step import advance
from ..post.measures import scene_fragments
from ..scene import Scene
from ..timestep import platen_rows, row_sums, time_step_of

__all__ = ["CLOSED_MARGIN", "State"]

logger = logging.getLogger("fdem.solver")

#: Margin, in contact skins, by which the copies of an edge-sharing pair's corners must
#: be closer than the edge window's start to be left out of the list until the next
#: rebuild (the copies part by at most two half skins and a step's motion till then).
CLOSED_MARGIN = 1.2


class State:
    """The arrays a run of ``scene`` mutates, allocated once: positions, velocities and
    accelerations, the cohesive state, the platen contacts, the fragment-contact pairs,
    the clock and the energy account. :func:`fdem.run` owns one; the verification
    studies and the benchmarks make their own to step the kernels beside it
    (:meth:`advance`)."""

    def __init__(self, scene: Scene) -> None:
        self.x = np.array(scene.points, dtype=np.float64, order="C")
        self.dt = 0.0
        self.v = np.zeros_like(self.x)
        self.a = np.zeros_like(self.x)
        speed = scene.loading.start_speed
        affine = -speed * (self.x[:, 1] - scene.y_bottom) / scene.height
        self.damping_force = np.zeros((scene.n_nodes, 2))
        if scene.loading.initial_velocity == "affine" and scene.damping.reference == "affine":
            # no impact wave at t = 0, no damping force, the bottom node at rest
            self.v[:, 1] = affine * scene.free[:, 1]
        elif scene.loading.initial_velocity == "affine":
            self.v[:, 1] = affine * scene.free[:, 1]
        elif scene.damping_coefficient > 0 and scene.damping.reference == "affine":
            # at rest in the moving affine field the damping acts from t = 0
            self.damping_force[:, 1] = scene.damping_coefficient * scene.masses * affine
            self.a[:, 1] = scene.free[:, 1] * self.damping_force[:, 1] / scene.masses
        k = scene.n_cohesive
        mesh = scene.mesh
        if k:
            self.side_a = np.ascontiguousarray(mesh.cohesive_side_a, dtype=np.int32)
            self.side_b = np.ascontiguousarray(mesh.cohesive_side_b, dtype=np.int32)
            self.weights = 0.5 * np.asarray(mesh.cohesive_lengths)
            self.law = law_array(scene.law, scene.handover if scene.has_fragment_contact
                                 else (math.inf,) * 4, scene.contact.friction)
        else:
            self.side_a = np.zeros((0, 2), dtype=np.int32)
            self.side_b = np.zeros((0, 2), dtype=np.int32)
            self.weights = np.zeros(0)
            self.law = np.ones(N_LAW)
            self.law[FRICTION] = 0.0
        self.state = initial_state(k)
        # elements of the elastic zone: past "onset" with infinite onset separations, so
        # that the law keeps them linear (no damage, no failure)
        locked = scene.unbreakable
        self.state[locked, ONSET] = 1.0
        self.state[locked, DN0] = math.inf
        self.state[locked, DS0] = math.inf
        nc = len(scene.contact_nodes)
        platen = dict.fromkeys(PLATEN_COLUMNS, 0.0)
        surface_bottom, surface_top = scene.platen_surfaces
        self.y_top_start = surface_top
        self.speed_change_work = 0.0
        platen.update(y_bottom=surface_bottom, y_top0=surface_top, speed=speed,
                      kp=scene.platens.stiffness, mu=scene.platens.friction,
                      kt=scene.platens.tangential_stiffness if scene.platens.friction > 0
                      else 0.0,
                      jaw_radius=scene.jaw_radius, x_centre=scene.x_centre,
                      half_width=scene.platen_half_width)
        self.platen = np.array([platen[c] for c in PLATEN_COLUMNS])
        self.friction_state = np.zeros((nc, 2))
        self.friction_work = np.zeros(nc)
        self.damping_work = np.zeros(scene.n_nodes)
        self.reference = self.v.copy()  # running mean velocity (Damping.reference "mean")
        self.buffer = np.zeros((2, scene.buffer_rows))
        self.clock = np.zeros(len(CLOCK_COLUMNS))
        self.clock[Y_TOP] = surface_top
        self.ptr, self.rows = scene.force_slots
        # the solver points the table's rows of failed elements (see Scene.force_table)
        self.table = scene.force_table.copy()
        self.inverse_mass = scene.free / scene.masses[:, None]
        # the platen contacts: the boundary's nodes (rows of the force buffer), then the
        # ends of faces that failures freed, appended as they free (update_platen_contacts)
        self.contact_nodes = np.ascontiguousarray(scene.contact_nodes, dtype=np.int64)
        self.contact_weights = np.ascontiguousarray(scene.contact_weights)
        self.contact_offsets = np.zeros((nc, 2))
        self.faced = np.zeros(scene.n_cohesive, dtype=bool)  # elements whose faces have them
        self.step = scene.time_step
        self._terms = None  # the step's row sums, made when the first face frees
        self.triangles = np.ascontiguousarray(scene.triangles)
        self.contact_force = np.zeros((scene.n_nodes, 2))
        self.friction_force = np.zeros((scene.n_nodes, 2))
        self.pairs = np.zeros((0, 2), dtype=np.int64)
        self.pair_copies = np.zeros((0, 4), dtype=np.int64)  # shared corners' copies
        self.pair_state = np.zeros((0, N_PAIR))
        # clusters of the nodes joined by intact cohesive elements, and the failures they
        # were made for: a corner-sharing pair whose corner's fan has split between them
        # gets its offset (fdem.kernels.fragment_contact)
        self.clusters = mesh.node_clusters() if k else np.arange(scene.n_nodes)
        self.clustered_failures = 0
        # when each element failed (nan: intact), and the fragments of the last failures
        self.failure_time = np.full(k, np.nan)
        self._pieces = None
        # pieces that left the platens (eject): their triangles, and the kinetic energy
        # they took
        self.ejected = np.zeros(scene.n_triangles, dtype=bool)
        self.ejected_energy = 0.0
        self.fragment_nodes = np.zeros(0, dtype=np.int64)
        self.built_at = np.zeros((0, 2))
        self.fragments = scene.has_fragment_contact
        # (k_t, k_v) per target triangle (fdem.kernels.fragment_contact)
        self.contact_stiffness = (
            np.column_stack([scene.fragment_contact_stiffness, scene.fragment_vertex_stiffness])
            if self.fragments else np.zeros((0, 2)))

    def rebuild_contact(self, scene: Scene) -> None:
        """Candidate pairs of the triangles with a free face and the triangles near them,
        and the skin reference.

        Nothing is built before a face is free (or, for a mesh of several bodies, before
        the start): until then the boundary cannot touch another part. The energy of the
        pairs the new list adds or drops at once is energy the rebuild creates; it is
        kept in the clock and counted as balance error.
        """
        failed = self.state[:, FAILED] != 0.0
        if not failed.any() and scene.n_parts == 1:
            return
        mesh = scene.mesh
        split = int(failed.sum()) != self.clustered_failures
        if split:
            # a freed face's platen contacts start at the penetration they have: the
            # energy changes by round-off only, counted all the same
            before = self.platen_energy()
            self.note_failures(failed)
            self.clusters = mesh.node_clusters(failed)
            self.clustered_failures = int(failed.sum())
            self.update_platen_contacts(scene, failed)
            self.clock[FRAGMENT_CREATED] += (self.platen_energy()
                                                                    - before)
        self.eject(scene, failed)
        free = np.zeros(scene.n_triangles, dtype=np.bool_)
        free[mesh.boundary_triangles] = True
        free[mesh.cohesive_triangles[failed].ravel()] = True
        free[self.ejected] = False
        old, old_state, old_copies = self.pairs, self.pair_state, self.pair_copies
        candidates = candidate_pairs(self.x, free, self.triangles, scene.contact_skin)
        copies = shared_copies(candidates, self.triangles, scene.triangle_corners)
        # a triangle in no candidate pair is farther than the skin from every free face;
        # their nodes move less than half the skin before the next rebuild ...
        near = np.zeros(scene.n_nodes, dtype=bool)
        near[self.triangles[candidates[:, 0]]] = True
        near[self.triangles[candidates[:, 1]]] = True
        self.fragment_nodes = np.flatnonzero(near)
        self.built_at = self.x[self.fragment_nodes].copy()
        # ... so a pair that shares an edge whose corners' copies are closer than the
        # start of the edge window by more than the skin (and some) stays out of contact
        # until then (W = 0): it is left out of the list the steps go through
        edge = copies[:, 2] >= 0
        separation = np.maximum(
            np.hypot(*(self.x[copies[edge, 0]] - self.x[copies[edge, 1]]).T),
            np.hypot(*(self.x[copies[edge, 2]] - self.x[copies[edge, 3]]).T))
        closed = np.zeros(len(candidates), dtype=bool)
        closed[edge] = separation + CLOSED_MARGIN * scene.contact_skin <= scene.handover[0]
        self.pairs = np.ascontiguousarray(candidates[~closed])
        self.pair_copies = np.ascontiguousarray(copies[~closed])
        # the state of the pairs kept (both lists are sorted by this key): their friction
        # springs and offsets; a new pair has neither
        self.pair_state = np.zeros((len(self.pairs), N_PAIR))
        self.pair_state[:, OFFSET] = math.inf
        kept = np.zeros(len(self.pairs), dtype=bool)
        dropped = np.ones(len(old), dtype=bool)
        if len(old) and len(self.pairs):
            key = scene.n_triangles
            old_keys = old[:, 0] * key + old[:, 1]
            new_keys = self.pairs[:, 0] * key + self.pairs[:, 1]
            at = np.minimum(np.searchsorted(old_keys, new_keys), len(old) - 1)
            kept = old_keys[at] == new_keys
            self.pair_state[kept] = old_state[at[kept]]
            dropped[at[kept]] = False
        # pairs to look at for a split fan: all without an offset when the clusters
        # changed, else only the new ones
        self._offset_split_pairs(scene, ~kept if not split else
                                 self.pair_state[:, OFFSET] == math.inf)
        # the pairs kept hold what they held (an offset set now keeps it too): the rebuild
        # creates the energy of the pairs it adds less that of those it drops
        created = (self.fragment_energy(scene, ~kept)
                   - fragment_energy(self.x, old[dropped], self.triangles, old_copies[dropped],
                                     self.contact_stiffness, np.array(scene.handover),
                                     old_state[dropped]))
        self.clock[FRAGMENT_CREATED] += created

    def _offset_split_pairs(self, scene: Scene, candidates: np.ndarray) -> None:
        """Give the ``candidates`` among the pairs that share one original corner whose
        copies lie in different clusters (the fan around it has split between the two
        triangles) the offset ``Phi_0``, their potential now
        (:mod:`fdem.kernels.fragment_contact`): their energy stays what it was."""
        copies = self.pair_copies
        one = (copies[:, 0] >= 0) & (copies[:, 2] < 0)
        rows = np.flatnonzero(candidates & one)
        rows = rows[self.clusters[copies[rows, 0]] != self.clusters[copies[rows, 1]]]
        if not len(rows):
            return
        potentials = np.zeros(len(rows))
        pair_potentials(self.x, self.pairs[rows], self.triangles, self.contact_stiffness,
                        potentials)
        self.pair_state[rows, OFFSET] = potentials

    def eject(self, scene: Scene, failed: np.ndarray) -> None:
        """Take the pieces that have left the test out of the run: those wholly beyond the
        platens' edges (:attr:`fdem.Platens.width`) and in no candidate pair with
        another piece. Their nodes are held at rest from now on, and the kinetic energy
        they carried (leapfrog, ``m v^2 / 2 - dt^2 / 8 m a^2``) is the history's
        ``ejected``, a term of the balance; their elastic energy stays in theirs. They keep
        counting as fragments; they no longer touch anything."""
        half_width = scene.platen_half_width
        if not math.isfinite(half_width):
            return
        outside = np.abs(self.x[:, 0] - scene.x_centre) > half_width
        if not (outside & ~self.ejected[scene.node_triangles]).any():
            return
        labels = self.pieces(scene, failed).labels
        node_piece = labels[scene.node_triangles]
        n_pieces = int(labels.max()) + 1
        inside = np.bincount(node_piece, weights=~outside, minlength=n_pieces)
        leaving = (inside == 0) & ~np.bincount(labels, weights=self.ejected,
                                               minlength=n_pieces).astype(bool)
        # a piece beyond the edges still pushed by (or pushing) another stays
        c, t = labels[self.pairs[:, 0]], labels[self.pairs[:, 1]]
        linked = np.zeros(n_pieces, dtype=bool)
        linked[c[c != t]] = True
        linked[t[c != t]] = True
        leaving &= ~linked
        if not leaving.any():
            return
        nodes = np.flatnonzero(leaving[node_piece])
        m = scene.masses[nodes]
        self.ejected_energy += float(0.5 * m @ (self.v[nodes] ** 2).sum(axis=1)
                                     - 0.125 * self.dt ** 2 * m @ (self.a[nodes] ** 2).sum(axis=1))
        for array in (self.v, self.a, self.reference, self.damping_force, self.inverse_mass):
            array[nodes] = 0.0
        self.ejected |= leaving[labels]
        logger.info("%d pieces (%.3g of the area) left the platens at %.4g mm", leaving.sum(),
                    scene.areas[leaving[labels]].sum() / scene.area, 1e3 * self.displacement)

    def pieces(self, scene: Scene, failed: np.ndarray):
        """Fragments over the elements ``failed`` (:func:`fdem.post.measures.scene_fragments`),
        recomputed only when more have failed."""
        count = int(failed.sum())
        if self._pieces is None or count != self._pieces[0]:
            self._pieces = (count, scene_fragments(scene, failed))
        return self._pieces[1]

    def note_failures(self, failed: np.ndarray) -> None:
        """Record the time of the elements ``failed`` now that have none yet."""
        new = failed & np.isnan(self.failure_time)
        self.failure_time[new] = float(self.clock[TIME])

    def fragment_measures(self, scene: Scene) -> dict[str, float]:
        """Fragments now (:meth:`pieces`, recomputed only after new
        failures): their number of at least ``min_fraction`` of the area, all pieces, the
        largest one's area fraction and the median area-equivalent diameter of the
        fragments (m)."""
        failed = self.state[:, FAILED] != 0.0
        self.note_failures(failed)
        pieces = self.pieces(scene, failed)
        return {"n_fragments": pieces.n_fragments, "n_pieces": pieces.n_pieces,
                "largest_fragment": float(pieces.mass_fractions[0]),
                "median_fragment_diameter": float(np.median(
                    pieces.diameters[:pieces.n_fragments])),
                "n_ejected": len(np.unique(pieces.labels[self.ejected]))}

    def update_platen_contacts(self, scene: Scene, failed: np.ndarray) -> None:
        """Give the ends of the faces that failures freed platen contacts, one per end
        with half the face's reference length, starting at the penetration they have
        (:mod:`fdem.kernels.platen`), and take the step the new rows allow
        (:func:`fdem.timestep.time_step_of`).

        A freed face is a surface like the boundary: a fragment turned onto a platen by its
        crack face must not pass through it (``docs/validation/measurements.md``: what
        passed through before). Contacts are appended (faces only free), so the
        friction springs and work of the others keep their rows."""
        new = failed & ~self.faced
        if not new.any():
            return
        self.faced |= new
        mesh = scene.mesh
        nodes = np.column_stack([mesh.cohesive_side_a[new], mesh.cohesive_side_b[new]]).ravel()
        offsets = np.zeros((len(nodes), 2))
        penetrations(self.x, nodes, float(self.clock[Y_TOP]),
                     self.platen, offsets)
        np.maximum(offsets, 0.0, out=offsets)
        self.contact_nodes = np.concatenate([self.contact_nodes, nodes])
        self.contact_weights = np.concatenate(
            [self.contact_weights, np.repeat(0.5 * mesh.cohesive_lengths[new], 4)])
        self.contact_offsets = np.concatenate([self.contact_offsets, offsets])
        self.friction_state = np.concatenate([self.friction_state, np.zeros((len(nodes), 2))])
        self.friction_work = np.concatenate([self.friction_work, np.zeros(len(nodes))])
        if self._terms is None:
            self._terms = row_sums(scene)
            self._boundary_rows = self._terms["contact"]
        freed = slice(len(scene.contact_nodes), None)
        self._terms["contact"] = self._boundary_rows + platen_rows(
            scene, self.contact_nodes[freed], self.contact_weights[freed])
        self.step = time_step_of(scene, self._terms)

    def platen_energy(self) -> float:
        """Energy of the platen contact springs (normal and tangential)."""
        return float(platen_energy(self.x, float(self.clock[Y_TOP]),
                                   self.contact_nodes, self.contact_weights,
                                   self.contact_offsets, self.platen, self.friction_state)[0])

    def set_dt(self, scene: Scene, dt: float) -> None:
        """Take the step ``dt`` from now on (between chunks, at a full step). The leapfrog
        kinetic energy ``m v_n^2 / 2 - dt^2 / 8 m a_n^2`` that the scheme conserves
        depends on the step: its change at this state is a change of what is conserved, not
        energy, so the start's kinetic energy of the balance takes it up."""
        accelerations = float(scene.masses @ (self.a ** 2).sum(axis=1))
        self.initial_kinetic -= 0.125 * (dt * dt - self.dt * self.dt) * accelerations
        self.dt = dt

    @property
    def speed(self) -> float:
        return float(self.platen[SPEED])

    @property
    def displacement(self) -> float:
        """Platen displacement (gap decrease) so far."""
        return self.y_top_start - float(self.clock[Y_TOP])

    def set_speed(self, scene: Scene, speed: float) -> None:
        """Drive the top platen at ``speed`` from now on, with the affine increment of the
        velocity field (:mod:`fdem.loading`); its kinetic energy is platen work."""
        old = self.speed
        if speed == old:
            return
        time = float(self.clock[TIME])
        y_top = float(self.clock[Y_TOP])
        y_bottom = float(self.platen[Y_BOTTOM])
        # the kernel places the platen at y_top0 - speed t: keep it where it is
        self.platen[Y_TOP0] = y_top + speed * time
        self.platen[SPEED] = speed
        increment = -(speed - old) * (self.x[:, 1] - y_bottom) / (y_top - y_bottom)
        increment *= scene.free[:, 1]
        # between chunks v is the full-step velocity: the leapfrog kinetic energy
        # m v_{n-1/2} . v_{n+1/2} / 2 changes by m ((v + dv)^2 - v^2) / 2
        work = 0.5 * float(scene.masses @ ((self.v[:, 1] + increment) ** 2 - self.v[:, 1] ** 2))
        self.v[:, 1] += increment
        self.reference[:, 1] += increment
        self.clock[WORK] += work
        self.speed_change_work += work
        logger.info("platen speed %.3g -> %.3g m/s at %.4g mm, impulse work %.3g J/m", old,
                    speed, 1e3 * self.displacement, work)

    def onset_measure(self) -> float:
        """Largest QUADS measure of the cohesive elements (1 past onset)."""
        if not len(self.side_a):
            return 0.0
        return float(onset_measure(self.x, self.side_a, self.side_b, self.law, self.state))

    def fragment_energy(self, scene: Scene, pairs=slice(None)) -> float:
        """Energy of the fragment-contact pairs (those selected by ``pairs``)."""
        return fragment_energy(self.x, self.pairs[pairs], self.triangles,
                               self.pair_copies[pairs], self.contact_stiffness,
                               np.array(scene.handover), self.pair_state[pairs])

    def advance(self, scene: Scene, n_steps: int, dt: float, stop_on_failure: bool):
        """Up to ``n_steps`` explicit steps of ``dt`` (:func:`fdem.kernels.step.advance`);
        ``(status, steps done)``, the chunk ending early at a failure if
        ``stop_on_failure``."""
        self.dt = dt
        if scene.n_triangles + scene.n_cohesive < PARALLEL_MIN_ELEMENTS:
            threads = numba.get_num_threads()
            numba.set_num_threads(1)
            try:
                return self._advance(scene, n_steps, dt, stop_on_failure)
            finally:
                numba.set_num_threads(threads)
        return self._advance(scene, n_steps, dt, stop_on_failure)

    def groups(self, scene: Scene) -> tuple:
        """The arguments of the kernels (:mod:`fdem.kernels.groups`), on this state's
        arrays: ``(nodes, solid, cohesive, platens, damping, assembly, contact)``."""
        return (
            Nodes(self.x, self.v, self.a, scene.masses, self.inverse_mass),
            Solid(self.triangles, scene.gradients, scene.areas, scene.solid.lame_lambda,
                  scene.solid.shear_modulus),
            Cohesive(self.side_a, self.side_b, self.weights, self.law, self.state),
            Platens(self.contact_nodes, self.contact_weights, self.contact_offsets,
                    self.platen, self.friction_state, self.friction_work),
            Damping(scene.damping_coefficient, scene.damping_time, self.reference,
                    self.damping_force, self.damping_work),
            Assembly(self.table, self.buffer),
            FragmentContact(self.fragments, self.pairs, self.pair_copies,
                            self.contact_stiffness, self.contact_force, self.fragment_nodes,
                            self.built_at, 0.5 * scene.contact_skin, self.pair_state,
                            self.friction_force))

    def _advance(self, scene: Scene, n_steps: int, dt: float, stop_on_failure: bool):
        return advance(n_steps, dt, self.clock, *self.groups(scene), stop_on_failure,
                       numba.get_num_threads())

    def energies(self, scene: Scene) -> dict[str, float]:
        nodes, solid, cohesive, platens, damping, _, contact = self.groups(scene)
        values = energies(nodes, self.dt, solid, cohesive, platens, damping, contact,
                          self.clock)
        terms = dict(zip(ENERGY_COLUMNS, values.tolist(), strict=True))
        # deepest fragment-contact penetration since the last sample
        depth = FRAGMENT_DEPTH
        terms["fragment_penetration"] = float(self.clock[depth])
        self.clock[depth] = 0.0
        terms["fragment_created"] = float(self.clock[FRAGMENT_CREATED])
        terms["ejected"] = self.ejected_energy
        return terms


