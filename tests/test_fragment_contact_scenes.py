"""Fragment contact in scenes: pieces beyond the platens, two bodies in contact, the
corner window, the face and corner factors and the time step, the handover of a pair whose
fan has split, and the failed pair's faded penalty."""

import math

import naive
import numpy as np
import pytest
from contact_support import (
    CORNER,
    PAIR,
    TRIANGLE,
    TWO,
    WINDOW,
    WINDOWS,
    assert_forces_are_minus_gradient,
    pair_energy,
    pair_forces,
    pair_state,
)

import fdem
from fdem.kernels.search import shared_copies
from fdem.scene import CORNER_COMPRESSION


def _two_blocks(size):
    lower = fdem.mesh_contour(np.array([[0, 0], [4e-3, 0], [4e-3, 2e-3], [0, 2e-3]]), size)
    upper = fdem.mesh_contour(np.array([[0.5e-3, 2e-3], [3.5e-3, 2e-3], [3.5e-3, 4e-3],
                                        [0.5e-3, 4e-3]]), size)
    points = np.vstack([lower.points, upper.points])
    triangles = np.vstack([lower.triangles, upper.triangles + len(lower.points)])
    return fdem.insert_cohesive(fdem.TriMesh(points, triangles))


def test_a_piece_beyond_the_platens_edges_leaves_the_test_with_its_kinetic_energy():
    """A square between the platens and, clear of it, a smaller one wholly beyond the
    platens' edges (platens 6.4 mm wide about the area centroid at x = 3.1 mm): the second
    is ejected at the start. Its nodes stay where they are, the kinetic energy of its
    start in the platens' affine field (sum m v^2 / 2, computed here) is the history's
    ``ejected``, and the balance closes with it."""
    size = 0.5e-3
    kept = fdem.mesh_contour(np.array([[0, 0], [4e-3, 0], [4e-3, 4e-3], [0, 4e-3]]), size)
    away = fdem.mesh_contour(np.array([[6.5e-3, 1e-3], [8.5e-3, 1e-3], [8.5e-3, 3e-3],
                                       [6.5e-3, 3e-3]]), size)
    mesh = fdem.insert_cohesive(fdem.TriMesh(
        np.vstack([kept.points, away.points]),
        np.vstack([kept.triangles, away.triangles + len(kept.points)])))
    speed = 0.5
    result = fdem.crush(mesh, mesh_size=size, stop=fdem.Stop(strain=2e-3),
                        platens=fdem.Platens(width=6.4e-3), loading=fdem.Loading(speed=speed))
    scene = result.scene
    assert scene.x_centre == pytest.approx(3.1e-3, rel=1e-9)
    leaving = mesh.points[:, 0] > 6e-3
    velocity = speed * (mesh.points[leaving, 1] - scene.y_bottom) / scene.height
    expected = 0.5 * float(scene.masses[leaving] @ velocity**2)
    h = result.history
    assert h["n_ejected"][-1] == 1 and h["n_fragments"][-1] == 2
    assert h["ejected"][-1] == pytest.approx(expected, rel=1e-12)
    np.testing.assert_array_equal(result.state["final_positions"][leaving],
                                  mesh.points[leaving])
    assert h["force_top"][-1] > 0
    assert result.energy_balance_error < 1e-3


def test_two_bodies_in_contact_carry_the_platen_load():
    """A block pressed on another: the bottom platen touches only the lower block, so its
    force comes through fragment contact; without it the upper block passes through."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    result = fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                        contact=fdem.FragmentContact(on=True))
    assert result.scene.n_parts == 2
    h = result.history
    top, bottom = h["force_top"][-1], h["force_bottom"][-1]
    assert bottom > 0.3 * fdem.SANDSTONE.solid.plane_strain_modulus * 3e-3 * 1e-3 * 0.5
    assert bottom == pytest.approx(top, rel=0.05)
    assert h["fragment_contact"][-1] > 0
    assert h["fragment_penetration"].max() < 0.05 * size
    assert result.energy_balance_error < 1e-3
    loose = fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                       contact=fdem.FragmentContact(on=False))
    assert loose.history["force_bottom"][-1] < 0.05 * bottom


def _interface_overlap(mesh, positions):
    """Overlap of the upper block's bottom nodes into the lower block's top face, from
    the final positions."""
    reference = mesh.points
    centroids = reference[mesh.triangles].mean(axis=1)
    in_upper = np.zeros(len(reference), dtype=bool)
    in_upper[mesh.triangles[centroids[:, 1] > 2e-3]] = True
    on_face = np.abs(reference[:, 1] - 2e-3) < 1e-9
    lower = np.flatnonzero(on_face & ~in_upper)
    upper = np.flatnonzero(on_face & in_upper)
    lower = lower[np.argsort(positions[lower, 0])]
    surface = np.interp(positions[upper, 0], positions[lower, 0], positions[lower, 1])
    return surface - positions[upper, 1]


def test_corner_window_starts_above_the_elastic_parting_of_the_corners():
    """``corner_window`` is (0.02, 0.1) mean edge lengths with Table 1's kn at 1 mm; on a
    finer mesh at the same kn it starts at ``2 x 15 delta_n0``, the parting of a corner's
    copies under a compression of 15 tn0, and keeps its shape. The edge window stays."""
    theta = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    disc = np.column_stack([np.cos(theta), np.sin(theta)])
    coarse = fdem.compression_scene(5e-3 * disc, mesh_size=1e-3)
    fine = fdem.compression_scene(1e-3 * disc, mesh_size=0.25e-3)
    for scene in (coarse, fine):
        hbar = scene.edge_lengths.mean()
        s0, s1, c0, c1 = scene.handover
        assert (s0, s1) == pytest.approx((0.2 * hbar, 0.5 * hbar))
        assert c1 / c0 == pytest.approx(5.0)
        floor = 2 * CORNER_COMPRESSION * scene.law.delta_n0
        assert c0 == pytest.approx(max(0.02 * hbar, floor))
    assert coarse.handover[2] > 1.1 * 2 * CORNER_COMPRESSION * coarse.law.delta_n0
    assert fine.handover[2] > 1.5 * 0.02 * fine.edge_lengths.mean()


def test_fragment_penalty_scales_the_contact_and_its_time_step():
    """``fragment_penalty=f`` multiplies ``k_t``: the block pressed on another sinks into it
    less (with 4: 0.39 of the mean overlap along the face, 0.55 of the deepest; a
    uniformly pressed straight face would give 1/4, but the load concentrates at the
    upper block's corners), the load is carried, the energy balance stays closed, and the
    fragment term's own time-step limit (its row sums are linear in the penalty) falls as
    ``f^-1/2``."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    runs = [fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                       contact=fdem.FragmentContact(face_factor=f))
            for f in (1.0, 4.0)]
    soft, stiff = runs
    ratio = stiff.scene.fragment_contact_stiffness / soft.scene.fragment_contact_stiffness
    assert np.allclose(ratio, 4.0, rtol=1e-14)
    limits = [run.scene.time_step.fragment for run in runs]
    assert limits[1] == pytest.approx(0.5 * limits[0], rel=1e-12)
    assert stiff.dt <= soft.dt
    overlap = [_interface_overlap(mesh, run.state["final_positions"]) for run in runs]
    assert overlap[0].mean() > 0
    assert 0.2 < overlap[1].mean() / overlap[0].mean() < 0.5
    assert overlap[1].max() < 0.7 * overlap[0].max()
    assert stiff.history["force_bottom"][-1] == pytest.approx(
        soft.history["force_bottom"][-1], rel=0.1)
    assert stiff.energy_balance_error < 1e-3
    with pytest.raises(fdem.InvalidInputError, match="face_factor"):
        fdem.compression_scene(mesh, mesh_size=size, contact=fdem.FragmentContact(face_factor=0.0))


def test_corner_penalty_enters_the_time_step_and_keeps_the_balance():
    """``corner_penalty=gamma`` sets ``k_v = gamma k_t``; its rows ``(1 + sqrt 2) (max k_v +
    k_v)`` add to the fragment term's, so that term's limit shrinks, and the pressed
    blocks keep their energy balance; a negative gamma is refused."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    plain, corner = (fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                                contact=fdem.FragmentContact(corner_factor=gamma))
                     for gamma in (0.0, 2.0))
    np.testing.assert_array_equal(corner.scene.fragment_vertex_stiffness,
                                  2.0 * corner.scene.fragment_contact_stiffness)
    assert not plain.scene.fragment_vertex_stiffness.any()
    # the fragment rows: the faces' part plus the corner term's, on the critical node
    faces = fdem.timestep.row_sums(plain.scene)["fragment"]
    both = fdem.timestep.row_sums(corner.scene)["fragment"]
    vertex = corner.scene.fragment_vertex_stiffness
    added = np.broadcast_to((1 + np.sqrt(2)) * (vertex.max() + vertex[:, None]),
                            corner.scene.triangles.shape)
    rows = np.zeros_like(faces)
    np.add.at(rows, corner.scene.triangles, np.repeat(added[:, :, None], 2, axis=2))
    np.testing.assert_allclose(both, faces + rows, rtol=1e-12)
    assert corner.scene.time_step.fragment < plain.scene.time_step.fragment
    assert corner.dt <= plain.dt
    assert corner.energy_balance_error < 1e-3
    assert corner.history["force_bottom"][-1] == pytest.approx(
        plain.history["force_bottom"][-1], rel=0.1)
    with pytest.raises(fdem.InvalidInputError, match="corner_factor"):
        fdem.compression_scene(mesh, mesh_size=size,
                               contact=fdem.FragmentContact(corner_factor=-1.0))


def test_two_bodies_sliding_on_each_other_dissipate_by_friction():
    """The two blocks of different widths spread apart differently under the load, so
    their faces would slide: with friction 0.5 the interface holds (the work done against
    it goes to its springs, counted with the contact energy, and the little that slips is
    dissipated, a term that only grows), the balance stays closed, and the held interface
    stiffens the pair. Run with the face penalty alone (``fragment_penalty`` 1, no corner
    term): under the defaults the held pair's overlap energy falls by more than its
    springs store (its contact energy ends 9.9e-5 J/m below the free pair's), so the
    difference of the two would not read the springs."""
    size = 0.5e-3
    mesh = _two_blocks(size)
    stop = fdem.Stop(strain=2e-3)
    runs = [fdem.crush(mesh, mesh_size=size, stop=stop, loading=fdem.Loading(speed=0.5),
                       contact=fdem.FragmentContact(friction=mu, face_factor=1.0,
                                                    corner_factor=0.0))
            for mu in (0.0, 0.5)]
    free, held = (run.history for run in runs)
    assert free["fragment_friction"][-1] == 0.0
    dissipated = held["fragment_friction"]
    assert dissipated[-1] > 0.0
    assert np.diff(dissipated).min() >= 0.0
    # the contact energy friction adds (its springs' and any change of the normal
    # overlap's, 1.6e-4 J/m together) is far more than slips (3.7e-6 J/m)
    added = held["fragment_contact"][-1] - free["fragment_contact"][-1]
    assert added > 10 * dissipated[-1]
    assert runs[1].energy_balance_error < 1e-3
    assert held["force_top"][-1] > 1.005 * free["force_top"][-1]
    assert held["fragment_penetration"].max() < 0.05 * size


def _energy(x, k, corners):
    return naive.pair_weight(x, TWO, corners, 0, 1, *WINDOW, *CORNER) * pair_energy(x, k, k)


@pytest.mark.parametrize("shared", [1, 2])
@pytest.mark.parametrize("gap", [0.02e-3, 0.05e-3, 0.1e-3, 0.2e-3, 0.3e-3, 0.5e-3])
def test_corner_sharing_pair_fades_in_with_the_corner_opening(gap, shared):
    """Two triangles sharing a corner (copies ``gap`` apart), or an edge (a second pair
    of copies 0.25 mm apart): the energy is W U, with W over the corner window for one
    shared corner and over the edge window for two, and the forces, fade included, are
    its exact gradient."""
    k = 1e9
    target = TRIANGLE.copy()
    # corner 2 of the contactor is the copy of the target's corner 2, moved by gap (and
    # corner 1 that of the target's corner 1, 0.25 mm away)
    contactor = np.array([[0.2e-3, 0.2e-3], target[1] + [-0.25e-3, 0.0],
                          target[2] + [gap, 0.0]])
    corners = np.array([[5, 6 if shared == 1 else 4, 7], [3, 4, 7]])
    x = np.vstack([contactor, target])
    force, _ = pair_forces(contactor, target, k, corners, kv=k)
    window = CORNER if shared == 1 else WINDOW
    weight = naive.handover(gap if shared == 1 else max(gap, 0.25e-3), *window)[0]
    energy = fdem.kernels.fragment_contact.fragment_energy(
        x, PAIR, TWO, shared_copies(PAIR, TWO, corners), np.full((2, 2), k), WINDOWS,
        pair_state())
    assert energy == pytest.approx(_energy(x, k, corners), rel=1e-10, abs=1e-30)
    if weight == 0.0:
        assert not force.any()
        return
    assert energy > 0
    assert_forces_are_minus_gradient(force, lambda y: _energy(y, k, corners), x, 1e-10)


@pytest.mark.parametrize("angle", [-40.0, 15.0, 40.0])
@pytest.mark.parametrize("share", [0.0, 0.3, 0.7])
def test_a_pair_whose_fan_has_split_resists_a_fold_beyond_its_offset(angle, share):
    """The contactor is the target turned by ``angle`` (degrees, less than its 60 degree
    corner) about their shared corner (a chip folded over its neighbour, the copies of the
    corner closer than the corner window). Held by the fan, the window keeps their contact
    off. Once the fan has split, with the offset ``Phi_0 = share Phi`` (the potential when
    it split), the energy is ``B(Phi)`` (tests/naive/: all of it for a zero offset,
    ramped in over one offset, then linear) and the forces are its exact gradient: the
    penalty against the fold; at or below the offset the pair is off."""
    k = 1e9
    turn = math.radians(angle)
    rotation = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    pivot = TRIANGLE[2]
    # the copies of the corner half the corner window's start apart (closed, not coincident)
    contactor = (TRIANGLE - pivot) @ rotation.T + pivot + [0.5 * CORNER[0], 0.0]
    corners = np.array([[5, 6, 7], [3, 4, 7]])
    x = np.vstack([contactor, TRIANGLE])
    potential = k * naive.overlap_energy(contactor, TRIANGLE)
    assert potential > 0.05 * k * naive.overlap_energy(TRIANGLE, TRIANGLE)
    assert naive.pair_weight(x, TWO, corners, 0, 1, *WINDOW, *CORNER) == 0.0
    force, _ = pair_forces(contactor, TRIANGLE, k, corners)
    assert not force.any()
    offset = share * potential
    force, depth = pair_forces(contactor, TRIANGLE, k, corners, offset=offset)
    energy = fdem.kernels.fragment_contact.fragment_energy(
        x, PAIR, TWO, shared_copies(PAIR, TWO, corners), np.full((2, 2), k), WINDOWS,
        pair_state(None, offset))
    expected = naive.beyond(potential, offset)
    assert expected > 0 and energy == pytest.approx(expected, rel=1e-10)
    assert depth > 0
    assert_forces_are_minus_gradient(
        force, lambda y: naive.beyond(k * naive.overlap_energy(y[:3], y[3:]), offset), x,
        1e-10)
    force, _ = pair_forces(contactor, TRIANGLE, k, corners, offset=1.01 * potential)
    assert not force.any()


def test_the_ramp_beyond_an_offset_is_continuous_with_its_slope():
    """``B`` and ``dB/dPhi`` of the kernel equal tests/naive/'s and its central
    difference, and are continuous where the ramp starts and ends."""
    from fdem.kernels.fragment_contact import beyond

    offset = 2.5e-3
    for potential in (0.0, 0.5 * offset, offset, 1.3 * offset, 2 * offset, 5 * offset):
        value, slope = beyond(potential, offset)
        assert value == pytest.approx(naive.beyond(potential, offset), abs=1e-18)
        step = 1e-9 * offset
        difference = (naive.beyond(potential + step, offset)
                      - naive.beyond(potential - step, offset)) / (2 * step)
        assert slope == pytest.approx(difference, rel=1e-6, abs=1e-6)
    assert beyond(1.0, 0.0) == (1.0, 1.0) and beyond(1.0, math.inf) == (0.0, 0.0)


@pytest.mark.parametrize("gap", [0.05e-3, 0.1e-3, 0.13e-3])
def test_a_split_pair_fading_in_keeps_the_exact_gradient(gap):
    """The fold of the test above with the copies of the corner ``gap`` apart (the corner
    window half or fully open) and the offset half its potential: the energy is
    ``W Phi + (1 - W) B(Phi)`` (tests/naive/) and the forces, the fade's included, are
    its exact gradient."""
    k = 1e9
    turn = math.radians(25.0)
    rotation = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    pivot = TRIANGLE[2]
    contactor = (TRIANGLE - pivot) @ rotation.T + pivot + [gap, 0.0]
    corners = np.array([[5, 6, 7], [3, 4, 7]])
    x = np.vstack([contactor, TRIANGLE])
    offset = 0.5 * k * naive.overlap_energy(contactor, TRIANGLE)
    law = np.zeros(20)
    from fdem.kernels.columns import CORNER0, CORNER1, FADE0, FADE1
    law[[FADE0, FADE1, CORNER0, CORNER1]] = WINDOWS

    def energy(y):
        return naive.pair_energy(y, TWO, corners, 0, 1, law, np.full((2, 2), [k, 0.0]), offset)

    weight = naive.pair_weight(x, TWO, corners, 0, 1, *WINDOW, *CORNER)
    assert 0.0 < weight < 1.0 or gap > CORNER[1]
    force, _ = pair_forces(contactor, TRIANGLE, k, corners, offset=offset)
    assert fdem.kernels.fragment_contact.fragment_energy(
        x, PAIR, TWO, shared_copies(PAIR, TWO, corners), np.full((2, 2), [k, 0.0]), WINDOWS,
        pair_state(None, offset)) == pytest.approx(energy(x), rel=1e-10)
    assert_forces_are_minus_gradient(force, energy, x, 1e-10)


def _failed_element():
    """One failed cohesive element between node pairs (0, 1) and (2, 3), weight 0.5 mm."""
    from fdem.kernels.law import initial_state

    state = initial_state(1)
    state[0, 5] = 1.0   # damage
    state[0, 10] = 1.0  # failed
    return np.array([[0, 1]]), np.array([[2, 3]]), np.array([0.5e-3]), state


def _failed_element_forces(x, law, element):
    from fdem.kernels.cohesive import cohesive_element

    out = np.zeros((5, 2))
    cohesive_element(0, x, *element[:3], law, element[3], out, 0)
    return out[:4]


def _assert_failed_element_matches_naive(x, law, element):
    """The kernel's forces and energy equal the loop-by-loop reference, and the forces are
    minus the gradient of the energy by central differences; returns both."""
    from fdem.kernels.cohesive import cohesive_energy

    got = _failed_element_forces(x, law, element)
    expected, _, _ = naive.cohesive_element(x, *element[:3], law, element[3])
    np.testing.assert_allclose(got, expected[0], rtol=1e-11, atol=1e-12 * abs(got).max())
    energy = cohesive_energy(0, x, *element[:3], law, element[3])
    assert energy == pytest.approx(naive.cohesive_energy(x, *element[:3], law,
                                                         element[3])[0], rel=1e-12)
    assert_forces_are_minus_gradient(
        got, lambda y: cohesive_energy(0, y, *element[:3], law, element[3]), x, 1e-12)
    return got, energy


@pytest.mark.parametrize("slip", [0.05e-3, 0.2e-3, 0.3e-3])
def test_failed_pair_forces_are_the_exact_gradient_of_its_faded_penalty(slip):
    """A failed element in compression, its pairs slipped into the handover window: each
    pair stores (1 - W(|d|)) w kn dn^2 / 2, and the forces (fade and the rotation of the
    element's frame included) are minus its gradient by central differences; the kernel
    equals the loop-by-loop reference (matrix chain rule) in forces and energy."""
    from fdem.kernels.law import law_array

    faded = law_array(fdem.SANDSTONE.cohesive, WINDOW)
    x = np.array([[0.0, 0.0], [1e-3, 0.0], [0.0, 0.0], [1e-3, 0.0]])
    # side B (its normal n = (0, -1) points from A into B) pushed into A: dn < 0, and slid
    x[2:] += [slip, 3e-6]
    x[3, 1] += 1e-6
    _, energy = _assert_failed_element_matches_naive(x, faded, _failed_element())
    assert energy > 0


def test_failed_pair_of_crossing_faces_fades_out_with_its_midline():
    """A failed element whose face B has turned over face A (the midline, joining the
    midpoints of the two node pairs, 0.26 of the face's length): pair a, compressed inside
    its window, carries its penalty times the midline guard H (between 0 and 1 here),
    and the forces, H's own included, are minus the gradient of the stored energy; the
    kernel equals the naive reference. The same element with its faces further crossed
    (the midline below a quarter of the length) stores and exerts nothing."""
    from fdem.kernels.cohesive import cohesive_energy, midline_guard
    from fdem.kernels.law import law_array

    faded = law_array(fdem.SANDSTONE.cohesive, WINDOW)
    element = _failed_element()
    x = np.array([[0.0, 0.0], [1e-3, 0.0], [0.1e-3, 0.05e-3], [-0.4e-3, 0.2e-3]])
    midline = 0.5 * ((x[1] + x[3]) - (x[0] + x[2]))
    guard = midline_guard(float(np.hypot(*midline)), 1e-3)[0]
    assert 0.0 < guard < 1.0
    _, energy = _assert_failed_element_matches_naive(x, faded, element)
    assert energy > 0
    crossed = x.copy()
    crossed[3] = [-0.7e-3, 0.1e-3]
    assert not _failed_element_forces(crossed, faded, element).any()
    assert cohesive_energy(0, crossed, *element[:3], faded, element[3]) == 0.0
