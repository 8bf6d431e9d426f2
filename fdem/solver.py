"""Run a scene: chunks of explicit steps in numba, history, guards and stop checks in Python.

Notes
-----
A failure ends a chunk of steps when the scene has fragment contact; the solver then
rebuilds what the failure changed before the steps go on (:meth:`_State.rebuild_contact`):

- the candidate pairs of fragment contact, with the clusters of nodes joined by intact
  elements: a pair sharing one corner whose fan has split between its triangles gets the
  offset of its potential (:mod:`fdem.kernels.fragment_contact`);
- platen contacts at both ends of each freed face, starting at the penetration they have
  (:mod:`fdem.kernels.platen`), and the stable step with their rows
  (:func:`fdem.timestep.time_step_of`): the step falls if the limit does;
- the pieces that have left the platens (wholly beyond their edges, clear of the others)
  are held at rest from then on, their kinetic energy a term of the balance
  (:meth:`_State.eject`).

Every history sample records the fragments (their number, the pieces, the largest, the
median size), the step, its limit and limiting term; each element's failure time is kept,
so that the pieces at any sample can be rebuilt (:meth:`fdem.Result.fragments_at`). Once
the first major peak is found, samples follow ``history_points`` only.

Examples
--------
>>> import numpy as np
>>> import fdem
>>> theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
>>> disc = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
>>> result = fdem.crush(disc, mesh_size=5e-4, loading=fdem.Loading(speed=0.1),
...                     stop=fdem.Stop(strain=5e-4))
>>> result.stop_reason, result.energy_balance_error < 0.01
('displacement', True)
"""

from __future__ import annotations

import dataclasses
import inspect
import logging
import math
import time

import numba
import numpy as np
from numba.core import event as numba_event

from shapes.progress import reporter

from .config import PARALLEL_MIN_ELEMENTS
from .errors import InstabilityError, InvalidInputError
from .kernels.cohesive import initial_state, law_array, onset_measure
from .kernels.columns import (
    CLOCK_COLUMNS,
    DAMAGE,
    DN0,
    DS0,
    ENERGY_COLUMNS,
    FAILED,
    FORCE_BOTTOM,
    FORCE_TOP,
    FRAGMENT_CREATED,
    FRAGMENT_DEPTH,
    FRICTION,
    IMPULSE_BOTTOM,
    IMPULSE_TOP,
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
from .kernels.fragment_contact import (
    candidate_pairs,
    fragment_energy,
    pair_potentials,
    shared_copies,
)
from .kernels.groups import (
    Assembly,
    Cohesive,
    Damping,
    FragmentContact,
    Nodes,
    Platens,
    Solid,
)
from .kernels.platen import penetrations, platen_energy
from .kernels.step import FAILURE_EVENT, NOT_FINITE, REBUILD, advance, energies
from .loading import APPROACH, PEAK, POST_PEAK, peak_search_start
from .measures import PEAK_WINDOW, first_major_peak, scene_fragments
from .result import HISTORY_COLUMNS, INTERNAL_COLUMNS, LIMITING_TERMS, Result
from .scene import Scene, compression_scene, renamed_hint
from .timestep import platen_rows, row_sums, time_step_of

__all__ = ["crush", "run"]

logger = logging.getLogger(__name__)

# Energy terms on the right-hand side of the balance W_ext = (K' - K_0) + sum of these.
_BALANCE_TERMS = ("strain", "cohesive_elastic", "fracture_I", "fracture_II", "damping",
                  "contact", "friction", "fragment_contact", "fragment_friction", "ejected")


#: Margin, in contact skins, by which the copies of an edge-sharing pair's corners must
#: be closer than the edge window's start to be left out of the list until the next
#: rebuild (the copies part by at most two half skins and a step's motion till then).
CLOSED_MARGIN = 1.2


class _State:
    """The arrays a run mutates, allocated once."""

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
        self.reference = self.v.copy()  # running mean velocity (damping_reference "mean")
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
        """Fragments over the elements ``failed`` (:func:`fdem.measures.scene_fragments`),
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
        crack face must not pass through it (in a particle crushed to 10 % strain 108 such
        nodes had, up to 11.9 mm deep). Contacts are appended (faces only free), so the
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


class _Snapshots:
    """States taken every ``scene.snapshot_strain`` of platen strain."""

    def __init__(self, scene: Scene, state: _State) -> None:
        self.scene, self.state = scene, state
        self.interval = scene.recording.snapshot_strain * scene.height
        self.next = 0.0
        self.taken: dict[str, list] = {"time": [], "positions": [], "velocities": [],
                                       "damage": [], "failed": []}

    def take(self, force: bool = False) -> None:
        time = float(self.state.clock[TIME])
        displacement = self.state.displacement
        if not force and displacement < self.next:
            return
        self.next = displacement + self.interval
        self.taken["time"].append(time)
        self.taken["positions"].append(self.state.x.copy())
        self.taken["velocities"].append(self.state.v.copy())
        self.taken["damage"].append(self.state.state[:, DAMAGE].copy())
        self.taken["failed"].append(self.state.state[:, FAILED] != 0.0)

    def arrays(self) -> dict[str, np.ndarray]:
        return {f"snapshot_{name}": np.asarray(values) for name, values in self.taken.items()}


def _energy_floor(scene: Scene) -> float:
    """Energies below the strain energy at a uniform strain of 1e-6 are not resolved."""
    return 0.5 * scene.solid.plane_strain_modulus * 1e-12 * scene.area


def _balance_error(work: float, terms: dict[str, float], initial_kinetic: float,
                   floor: float) -> float:
    """``(|W_ext + C - (K' - K_0) - sum(terms)| + |C|) / max(W_ext, |K' - K_0| + sum |terms|,
    floor)``.

    ``C`` (``fragment_created``) is the energy of fragment-contact pairs that a rebuilt
    candidate list took in (or dropped) while they overlapped: the scheme's own balance
    includes it, and it counts as error of the contact model.
    """
    created = terms.get("fragment_created", 0.0)
    kinetic = terms["kinetic"] + terms["kinetic_shadow"] - initial_kinetic
    accounted = kinetic + sum(terms[name] for name in _BALANCE_TERMS)
    scale = max(abs(work), abs(kinetic) + sum(abs(terms[name]) for name in _BALANCE_TERMS),
                floor)
    return (abs(work + created - accounted) + abs(created)) / scale


def _limiting(step) -> str:
    """The term that limits ``step`` (:data:`fdem.result.LIMITING_TERMS`)."""
    return "platen resolution" if step.resolved else step.limiting


def _past_peak(history: dict, fraction: float, start: int) -> bool:
    """True once the smoothed mean force is down to ``fraction`` of the first major peak
    (searched from sample ``start``)."""
    force = 0.5 * (np.asarray(history["force_top"]) + np.asarray(history["force_bottom"]))
    peak = first_major_peak(force, start=start)
    if not peak.found:
        return False
    tail = force[-PEAK_WINDOW:].mean()
    return bool(tail <= fraction * peak.force)


def run(scene: Scene, progress=None) -> Result:
    """Run ``scene`` until its stop rule; return the :class:`Result`.

    Parameters
    ----------
    progress : bool or callable, optional
        True: a bar with the time left on stderr (when it is a terminal, see
        :mod:`shapes.progress`); a callable is called as ``progress(fraction)`` after every
        chunk, ``fraction`` in [0, 1] of the displacement (or step) limit.

    Raises
    ------
    InstabilityError
        If the state becomes non-finite, a triangle inverts, or the relative energy
        balance error exceeds ``scene.numerics.energy_tolerance``.
    """
    if not isinstance(scene, Scene):
        raise InvalidInputError(f"scene must be an fdem.Scene (fdem.compression_scene builds "
                                f"one), got {type(scene).__name__}")
    compiling = _CompileClock()
    update, close = reporter(progress, 100.0, "crush", "% of travel")
    if progress is True:  # the bar counts per cent of the platen travel
        bar, update = update, lambda fraction: bar(round(100.0 * fraction, 1))
    try:
        with numba_event.install_listener("numba:compile", compiling):
            result = _run(scene, update, compiling)
    finally:
        close()
    return dataclasses.replace(result, compile_time=compiling.seconds)


class _CompileClock(numba_event.Listener):
    """Seconds numba has spent compiling (outermost ``numba:compile`` events), so far."""

    def __init__(self) -> None:
        self.seconds, self._depth, self._start = 0.0, 0, 0.0

    def on_start(self, event) -> None:
        if self._depth == 0:
            self._start = time.perf_counter()
        self._depth += 1

    def on_end(self, event) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._start


def _run(scene: Scene, progress, compiling: _CompileClock) -> Result:
    """:func:`run`; the time ``compiling`` counts is kept out of the wall time."""
    step = scene.time_step
    dt = step.dt
    state = _State(scene)
    limit = scene.stop.displacement_limit(scene.height)
    max_steps = scene.stop.max_steps
    history = {name: [] for name in (*HISTORY_COLUMNS, *INTERNAL_COLUMNS)}
    adaptive = scene.loading.adaptive
    speeds = None if adaptive is None else adaptive.speeds(scene.loading.speed)
    phase = PEAK if speeds is None else APPROACH
    # the first sample of the peak search (None while an adaptive run is not yet settled
    # at its slow speed, fdem.loading)
    start = 0 if speeds is None else None

    def schedule(steps: int) -> tuple[int | None, int]:
        """The step count at which the displacement limit is reached at the current speed
        and step, and the chunk: about ``history_points`` samples up to the limit, and,
        until the first major peak is found, at least one per ``history_strain`` of platen
        strain so that the peak is resolved even when the limit is far beyond it."""
        nonlocal scheduled_dt
        scheduled_dt = dt
        speed = state.speed
        target = None
        if math.isfinite(limit):
            target = steps + math.ceil((limit - state.displacement) / (speed * dt))
        if max_steps is not None:
            target = min(target or max_steps, max_steps)
        total = math.ceil(limit / (speed * dt)) if math.isfinite(limit) else target
        if max_steps is not None:
            total = min(total, max_steps)
        coarse = math.ceil(total / scene.recording.history_points)
        if peak_found:
            return target, max(1, coarse)
        fine = scene.recording.history_strain * scene.height / (speed * dt)
        return target, max(1, min(coarse, math.ceil(fine)))

    scheduled_dt = dt
    # once the first major peak is found the samples need not resolve it: history_points
    # alone sets them (a crushing phase to 15 % strain is 15000 samples at 1e-5)
    peak_found = False
    since = [0.0, 0.0, 0.0]  # time and platen impulses of the sample before

    def record() -> dict[str, float]:
        terms = state.energies(scene)
        work = float(state.clock[WORK])
        terms["energy_error"] = _balance_error(work, terms, state.initial_kinetic, floor)
        t = float(state.clock[TIME])
        impulses = [float(state.clock[IMPULSE_TOP]), float(state.clock[IMPULSE_BOTTOM])]
        if t > since[0]:
            # the mean force over the interval since the sample before (impulse / time)
            top, bottom = ((j - j0) / (t - since[0]) for j, j0 in zip(impulses, since[1:],
                                                                         strict=True))
        else:
            top, bottom = float(state.clock[FORCE_TOP]), float(state.clock[FORCE_BOTTOM])
        since[:] = [t, *impulses]
        sample = {"time": t, "displacement": state.displacement,
                  "platen_speed": state.speed, "speed_change_work": state.speed_change_work,
                  "force_top": top, "force_bottom": bottom,
                  "external_work": work, **terms, "steps": steps, "dt": dt,
                  "dt_limit": state.step.limit,
                  "dt_limiting": LIMITING_TERMS.index(_limiting(state.step)),
                  **state.fragment_measures(scene)}
        for name, value in sample.items():
            history[name].append(value)
        return sample

    snapshots = _Snapshots(scene, state) if "snapshots" in scene.recording.outputs else None
    floor = _energy_floor(scene)
    # leapfrog kinetic energy of the start, m v_{-1/2} . v_{1/2} / 2
    state.dt = dt
    state.initial_kinetic = 0.5 * float(scene.masses @ (state.v**2).sum(axis=1)) - (
        0.125 * dt * dt * float(scene.masses @ (state.a**2).sum(axis=1)))
    steps = 0
    record()
    if snapshots is not None:
        snapshots.take(force=True)
    target, chunk = schedule(steps)
    reason = None
    wall, compiled_before = time.perf_counter(), compiling.seconds
    # the run's time by part, numba's compilation left out (Result.timings)
    spent = {"steps": 0.0, "contact_search": 0.0}

    def timed(part, call, *args):
        start, compiled = time.perf_counter(), compiling.seconds
        try:
            return call(*args)
        finally:
            spent[part] += (time.perf_counter() - start) - (compiling.seconds - compiled)

    if state.fragments:
        timed("contact_search", state.rebuild_contact, scene)
    while reason is None:
        n = min(chunk, target - steps)
        status, done = timed("steps", state.advance, scene, n, dt, scene.stop.first_failure)
        steps += done
        # a failure (or motion beyond the skin) changes the fragment contact's candidates:
        # rebuild them and finish the chunk before the next sample
        while status in (FAILURE_EVENT, REBUILD) and state.fragments and not (
                status == FAILURE_EVENT and scene.stop.first_failure):
            timed("contact_search", state.rebuild_contact, scene)
            if state.step.dt < dt:
                # freed faces met the platens' rows: the stable step fell (a user's step
                # stays as given, state.step.dt is that step then)
                state.set_dt(scene, state.step.dt)
                dt = state.step.dt
                status = 0
                break
            if done >= n:
                status = 0
                break
            n -= done
            status, done = timed("steps", state.advance, scene, n, dt,
                                 scene.stop.first_failure)
            steps += done
        sample = record()
        if status == NOT_FINITE:
            raise InstabilityError("the state became non-finite", step=steps, dt=dt,
                                   dt_limit=state.step.limit)
        if sample["min_jacobian"] <= 0.0:
            raise InstabilityError("a triangle inverted", step=steps, dt=dt,
                                   dt_limit=state.step.limit,
                                   energy_balance_error=sample["energy_error"])
        tolerance = scene.numerics.energy_tolerance
        if sample["energy_error"] > tolerance:
            raise InstabilityError(
                f"the energy balance error exceeded {tolerance:g}", step=steps,
                dt=dt, dt_limit=state.step.limit, energy_balance_error=sample["energy_error"])
        if start is None:
            start = peak_search_start(history["time"], history["platen_speed"], scene)
        if not peak_found and start is not None and first_major_peak(
                0.5 * (np.asarray(history["force_top"]) + np.asarray(history["force_bottom"])),
                start=start).found:
            peak_found = True
            target, chunk = schedule(steps)
        if status == FAILURE_EVENT:
            reason = "first_failure"
        elif (start is not None and scene.stop.post_peak is not None
              and _past_peak(history, scene.stop.post_peak, start)):
            reason = "post_peak"
        elif steps >= target:
            reason = ("max_steps" if max_steps is not None and steps >= max_steps
                      and state.displacement < limit * (1.0 - 1e-12) else "displacement")
        elif phase == APPROACH and state.onset_measure() >= adaptive.onset:
            phase = PEAK
        elif phase == PEAK and speeds is not None and peak_found:
            phase = POST_PEAK
        if speeds is not None and reason is None and state.speed != speeds[phase]:
            state.set_speed(scene, speeds[phase])
            target, chunk = schedule(steps)
        elif reason is None and dt != scheduled_dt:
            target, chunk = schedule(steps)
        if snapshots is not None:
            snapshots.take(force=reason is not None)
        if progress is not None:
            progress(min(1.0, max(state.displacement / limit if math.isfinite(limit) else 0.0,
                                  steps / max_steps if max_steps else 0.0)))
    wall = time.perf_counter() - wall - (compiling.seconds - compiled_before)
    spent["other"] = max(0.0, wall - spent["steps"] - spent["contact_search"])
    arrays = {name: np.asarray(values, dtype=np.float64) for name, values in history.items()}
    for name in INTERNAL_COLUMNS:
        arrays.pop(name)
    extra = {"final_positions": state.x.copy(), "failure_time": state.failure_time}
    if "final_state" in scene.recording.outputs:
        extra.update(positions=state.x.copy(), velocities=state.v.copy())
    if snapshots is not None:
        extra.update(snapshots.arrays())
    logger.info("run: %d steps of %.3g s in %.3g s, energy error %.2g, stop %s", steps, dt,
                wall, float(arrays["energy_error"].max()), reason)
    result = Result(
        history=arrays, energy_balance_error=float(arrays["energy_error"].max()), dt=step.dt,
        dt_limit=step.limit, dt_limiting=_limiting(step), steps=steps,
        wall_time=wall,
        stop_reason=reason, damage=state.state[:, DAMAGE].copy(),
        failed=state.state[:, FAILED] != 0.0, stiffness_ratio=scene.stiffness_ratio,
        max_penetration=float(arrays["max_penetration"].max()), scene=scene, state=extra,
        timings=spent)
    if result.peak_imbalance > PEAK_IMBALANCE:
        logger.warning(
            "the platens carry %.3g and %.3g N/m at the first major peak (imbalance %.2f): "
            "the peak is dynamic or a contact spike, not a quasi-static strength; lower the "
            "platen speed or the platen penalty", result.history["force_top"][result.peak.index],
            result.history["force_bottom"][result.peak.index], result.peak_imbalance)
    return result


#: Top-bottom imbalance of the platen forces at the peak above which a run warns.
PEAK_IMBALANCE = 0.05

_SCENE_OPTIONS = frozenset(inspect.signature(compression_scene).parameters) - {"particle"}


def crush(particle, *args, progress=None, **options) -> Result:
    """Build :func:`compression_scene` from ``particle``, ``args`` (material, mesh size) and
    ``options`` and :func:`run` it."""
    unknown = sorted(set(options) - _SCENE_OPTIONS)
    if unknown:
        raise InvalidInputError(f"unknown option {unknown[0]!r}{renamed_hint(unknown[0])}; "
                                f"allowed: {sorted(_SCENE_OPTIONS)}")
    return run(compression_scene(particle, *args, **options), progress=progress)
