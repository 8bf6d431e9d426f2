"""The step driver and the energy account equal the loop-by-loop steps of tests/naive/;
rigid rotations of a meshed particle produce no force."""

from __future__ import annotations

from dataclasses import replace

import naive
import numpy as np
import pytest
from kernel_support import (  # _report: the largest differences, printed with -s
    COLUMN,
    LAM,
    LAW,
    MEASURED,
    MIX,
    MU,
    PLATEN,
    RADIUS,
    RTOL,
    SIZE,
    _report,  # noqa: F401
    assert_matches,
    assert_states_match,
    failed_state,
    kernel_cohesive,
    kernel_triangles,
    rotation,
    softened,
    writeable,
)

import fdem
import shapes
from fdem.kernels.account import energies
from fdem.kernels.columns import (
    CLOCK_COLUMNS,
    ENERGY_COLUMNS,
    FRAGMENT_SLIDING,
    MU_KN_TS0,
    N_PAIR,
    OFFSET,
    STATE_COLUMNS,
)
from fdem.kernels.groups import (
    Assembly,
    Cohesive,
    Damping,
    FragmentContact,
    Nodes,
    Platens,
    Solid,
)
from fdem.kernels.law import initial_state
from fdem.kernels.search import shared_copies
from fdem.kernels.step import advance
from fdem.kernels.triangle import reference_gradients
from fdem.solver import State

# --- the explicit driver and the energy account ---------------------------------------------


@pytest.fixture(scope="module")
def square() -> fdem.CohesiveMesh:
    side = 2.0 * RADIUS
    corners = np.array([[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]) - RADIUS
    return fdem.insert_cohesive(fdem.mesh_contour(corners, SIZE))


@pytest.fixture(scope="module")
def system(square):
    """Every argument of ``advance`` for a perturbed, damped, frictional cohesive square.

    Some dofs fixed, both platens penetrating, friction springs near their caps, one
    element about to fail by energy, one softened, one failed.
    """
    rng = np.random.default_rng(71)
    scene = fdem.compression_scene(square, mesh_size=SIZE, platens=fdem.Platens(friction=0.3),
                                   loading=fdem.Loading(speed=0.1),
                                   contact=fdem.FragmentContact(friction=0.4),
                                   damping=fdem.Damping(ratio=0.05))
    s = State(scene)
    n = scene.n_nodes
    centre = s.x.mean(axis=0)
    x = centre + (s.x - centre) @ rotation(0.5 * np.pi + 1e-4).T
    x += rng.uniform(-1.0, 1.0, x.shape) * 1e-3 * 2 * RADIUS
    free = np.ones((n, 2))
    free[rng.choice(n, 12, replace=False), rng.integers(0, 2, 12)] = 0.0
    v = rng.normal(0.0, 0.05, (n, 2)) * free
    a = rng.normal(0.0, 1e6, (n, 2)) * free
    platen = s.platen.copy()
    time = 1e-7
    # both platens inside the contact nodes (which the rotation moved): four or more
    # penetrate each
    heights = np.sort(x[s.contact_nodes, 1])
    y_top = heights[-4] - 4e-6
    platen[PLATEN["y_bottom"]] = heights[3] + 4e-6
    platen[PLATEN["y_top0"]] = y_top + platen[PLATEN["speed"]] * time
    clock = np.array([dict(time=time, external_work=1e-4, force_top=2e3, force_bottom=1.9e3,
                           y_top=y_top, fragment_created=0.0, fragment_depth=0.0,
                           fragment_sliding=0.0, impulse_top=3e-4, impulse_bottom=2e-4)[name]
                      for name in CLOCK_COLUMNS])
    nodes, w = s.contact_nodes, s.contact_weights
    depth = np.column_stack([platen[PLATEN["y_bottom"]] - x[nodes, 1], x[nodes, 1] - y_top])
    cap = platen[PLATEN["mu"]] * platen[PLATEN["kp"]] * w[:, None] * np.maximum(depth, 2e-7)
    friction_state = rng.uniform(-1.1, 1.1, cap.shape) * cap
    # the springs of penetrating nodes beyond their caps, so that friction slips
    inside = depth > 0.0
    friction_state[inside] = 1.05 * np.copysign(cap, friction_state)[inside]
    state = initial_state(scene.n_cohesive)
    state[0] = [softened(1e-9, 1e-9, 1e-9, 1e-9, G_I=0.9999 * LAW.GIc)[c]
                if c != "failed" else 0.0 for c in STATE_COLUMNS]
    state[1] = [softened(MIX[0], MIX[1], 2 * MIX[0], 2 * MIX[1]).get(c, 0.0)
                for c in STATE_COLUMNS]
    state[2] = [failed_state()[c] for c in STATE_COLUMNS]
    # more failed elements, with slips that leave some of their pairs inside the Coulomb
    # cone (friction between fragments) and push others beyond it
    for k in range(3, 15):
        state[k] = [failed_state(rng.uniform(-2.0, 2.0) * 1e-3 * 2 * RADIUS)[c]
                    for c in STATE_COLUMNS]
    return {
        "dt": scene.time_step.dt, "clock": clock, "x": x, "v": v, "a": a,
        "mass": writeable(scene.masses), "free": free, "triangles": s.triangles,
        "gradients": writeable(scene.gradients), "areas": writeable(scene.areas),
        "lam": LAM, "mu": MU, "side_a": s.side_a, "side_b": s.side_b, "weights": s.weights,
        "law": s.law, "state": state, "contact_nodes": nodes, "contact_weights": w,
        "contact_offsets": np.zeros((len(nodes), 2)), "platen": platen,
        "friction_state": friction_state,
        "friction_work": rng.uniform(0.0, 1e-9, len(nodes)), "alpha": scene.damping_coefficient,
        "tau": 0.0, "reference": v + rng.normal(0.0, 1e-3, (n, 2)),
        "damping_force": rng.normal(0.0, 1.0, (n, 2)) * scene.damping_coefficient
        * writeable(scene.masses)[:, None] * 0.05,
        "damping_work": rng.uniform(0.0, 1e-9, n), "slot_table": s.table,
        "buffer": s.buffer,
    }


def NO_FRAGMENT_CONTACT(n):
    """The fragment-contact group of ``advance`` for a scene without free faces."""
    return FragmentContact(False, np.zeros((0, 2), dtype=np.int64),
                           np.zeros((0, 3), dtype=np.int64), np.zeros((0, 2)),
                           np.zeros((n, 2)), np.zeros(0, dtype=np.int64), np.zeros((0, 2)), 1.0,
                           np.zeros((0, N_PAIR)), np.zeros((n, 2)))


def kernel_groups(arrays, contact):
    """The named groups of ``advance`` and ``energies`` from a system's arrays."""
    return (Nodes(arrays["x"], arrays["v"], arrays["a"], arrays["mass"],
                  arrays["free"] / arrays["mass"][:, None]),
            Solid(arrays["triangles"], arrays["gradients"], arrays["areas"], arrays["lam"],
                  arrays["mu"]),
            Cohesive(arrays["side_a"], arrays["side_b"], arrays["weights"], arrays["law"],
                     arrays["state"]),
            Platens(arrays["contact_nodes"], arrays["contact_weights"],
                    arrays["contact_offsets"], arrays["platen"], arrays["friction_state"],
                    arrays["friction_work"]),
            Damping(arrays["alpha"], arrays["tau"], arrays["reference"],
                    arrays["damping_force"], arrays["damping_work"]),
            Assembly(arrays["slot_table"], arrays["buffer"]), contact)


NAIVE_STEP_ARGS = ("dt", "clock", "x", "v", "a", "mass", "free", "triangles", "gradients",
                   "areas", "lam", "mu", "side_a", "side_b", "weights", "law", "state",
                   "contact_nodes", "contact_weights", "platen", "friction_state",
                   "friction_work", "alpha", "tau", "reference", "damping_force",
                   "damping_work")
MUTATED = ("clock", "x", "v", "a", "state", "friction_state", "friction_work", "reference",
           "damping_force", "damping_work")


def run_kernel(system, n_steps, stop_on_failure=False):
    arrays = {name: writeable(value) if isinstance(value, np.ndarray)
              and value.dtype == np.float64 else value for name, value in system.items()}
    # advance points the table's rows of the elements that fail
    arrays["slot_table"] = np.copy(system["slot_table"])
    status, done = advance(n_steps, arrays["dt"], arrays["clock"],
                           *kernel_groups(arrays, NO_FRAGMENT_CONTACT(len(arrays["x"]))),
                           stop_on_failure)
    return status, done, {name: arrays[name] for name in MUTATED}


def run_naive(system, n_steps, stop_on_failure=False):
    current = dict(system)
    done = 0
    failed = 0
    for _ in range(n_steps):
        result = naive.advance_one_step(*(current[name] for name in NAIVE_STEP_ARGS))
        failed_now = result.pop("n_failed")
        failed += failed_now
        current.update(result)
        done += 1
        if stop_on_failure and failed_now > 0:
            break
    return done, failed, {name: current[name] for name in MUTATED}


def compare_systems(name, got, expected):
    for label in MUTATED:
        if label == "state":
            assert_states_match(name, got[label], expected[label])
        elif label == "clock":
            for i, column in enumerate(CLOCK_COLUMNS):
                assert_matches(f"{name}.clock.{column}", got[label][i], expected[label][i])
        else:
            assert_matches(f"{name}.{label}", got[label], expected[label])


@pytest.mark.parametrize("n_steps", [1, 5])
@pytest.mark.parametrize("tau", [0.0, 3e-6])
def test_advance_matches_naive_steps(system, n_steps, tau):
    system = {**system, "tau": tau}
    before = {name: np.copy(value) for name, value in system.items()}
    status, done, got = run_kernel(system, n_steps)
    done_naive, failed, expected = run_naive(system, n_steps)
    for name, value in system.items():
        assert np.array_equal(value, before[name]), f"{name} of the fixture was modified"
    assert (status, done) == (0, n_steps) and done_naive == n_steps
    compare_systems(f"advance(N={n_steps})", got, expected)
    # the steps exercised what they should
    assert failed >= 1 and np.all(got["v"][system["free"] == 0.0] == 0.0)
    assert np.all(expected["friction_work"] >= system["friction_work"])
    assert np.any(expected["friction_work"] > system["friction_work"])
    clock = dict(zip(CLOCK_COLUMNS, expected["clock"], strict=True))
    assert clock["force_top"] > 0.0 and clock["force_bottom"] > 0.0


def test_advance_matches_naive_steps_with_shear_friction(system):
    """The block path's linear pass picks the elements for the full law by the QUADS
    measure: with the Mohr-Coulomb shear strength it must pick every element the
    reference starts (the perturbed square has elements sliding in compression)."""
    law = system["law"].copy()
    assert law[MU_KN_TS0] == 0.0
    law[MU_KN_TS0] = 0.6 * LAW.kn / LAW.ts0
    status, done, got = run_kernel({**system, "law": law}, 5)
    done_naive, failed, expected = run_naive({**system, "law": law}, 5)
    assert (status, done) == (0, 5) and done_naive == 5
    compare_systems("advance(shear_friction)", got, expected)
    # friction held some of the onsets of the plain law back
    plain = run_naive(system, 5)[2]
    assert np.sum(expected["state"][:, 0]) < np.sum(plain["state"][:, 0])


def renumbered(mesh: fdem.CohesiveMesh, order: np.ndarray) -> fdem.CohesiveMesh:
    """``mesh`` with node ``i`` renamed ``order[i]``."""
    points = np.empty_like(mesh.points)
    points[order] = mesh.points
    original = np.empty_like(mesh.original_node)
    original[order] = mesh.original_node
    return replace(mesh, points=points, triangles=order[mesh.triangles],
                   original_node=original, cohesive_side_a=order[mesh.cohesive_side_a],
                   cohesive_side_b=order[mesh.cohesive_side_b],
                   boundary_nodes=order[mesh.boundary_nodes])


def test_advance_does_not_depend_on_the_node_numbering(square):
    """The corner-major mesh of insert_cohesive runs through the in-place path; the same
    mesh numbered triangle by triangle (3 t + a) runs through the gathered one."""
    m = square.n_triangles
    corner, triangle = np.divmod(np.arange(square.n_nodes), m)
    order = 3 * triangle + corner
    states = []
    for mesh in (square, renumbered(square, order)):
        scene = fdem.compression_scene(mesh, mesh_size=SIZE, platens=fdem.Platens(friction=0.3),
                                       loading=fdem.Loading(speed=0.1))
        state = State(scene)
        status, done = state.advance(scene, 50_000, scene.time_step.dt, True)
        assert status == 1  # ran to its first failed element
        states.append(state)
    corner_major, by_triangle = states
    assert done > 100
    assert_matches("x", by_triangle.x[order], corner_major.x)
    assert_matches("v", by_triangle.v[order], corner_major.v)
    assert np.array_equal(by_triangle.state, corner_major.state)


def test_advance_stops_after_the_failing_step_like_naive(system):
    status, done, got = run_kernel(system, 5, stop_on_failure=True)
    done_naive, failed, expected = run_naive(system, 5, stop_on_failure=True)
    assert (status, done) == (1, done_naive) and failed >= 1
    compare_systems("advance(stop_on_failure)", got, expected)


def test_energies_match_naive_in_every_column(system):
    _, _, after = run_kernel(system, 3)
    args = dict(system, **after)
    names = ("x", "v", "a", "dt", "mass", "triangles", "gradients", "areas", "lam", "mu", "side_a",
             "side_b", "weights", "law", "state", "contact_nodes", "contact_weights",
             "contact_offsets", "platen",
             "friction_state", "friction_work", "damping_work")
    clock = np.array(after["clock"])
    y_top = after["clock"][CLOCK_COLUMNS.index("y_top")]
    # two neighbouring triangles overlap after the random perturbation of the system
    overlapping = [(c, t) for c in range(len(args["triangles"])) for t in range(c)
                   if naive.overlap_energy(args["x"][args["triangles"][c]],
                                           args["x"][args["triangles"][t]]) > 0]
    pairs = np.array(overlapping[:4], dtype=np.int64).reshape(-1, 2)
    # (k_t, k_v) per triangle
    stiffness = np.full((len(args["triangles"]), 2), 1e9)
    # corners as if no two triangles shared one (the handover weight is tested elsewhere)
    corners = np.arange(3 * len(args["triangles"])).reshape(-1, 3)
    # tangential springs on the pairs' faces, one of them unloaded (stiffness 0), and no
    # offsets
    springs = np.zeros((len(pairs), N_PAIR))
    springs[:, :3] = 1e3
    springs[:, 3:6] = 1e11
    springs[0, 4] = 0.0
    springs[:, OFFSET] = np.inf
    copies = shared_copies(pairs, args["triangles"], corners)
    clock[FRAGMENT_SLIDING] = 2e-9
    contact = NO_FRAGMENT_CONTACT(len(args["x"]))._replace(
        pairs=pairs, copies=copies, stiffness=stiffness, state=springs)
    nodes, solid, cohesive, platens, damping, _, contact = kernel_groups(
        {**args, "slot_table": None, "buffer": None}, contact)
    got = energies(nodes, args["dt"], solid, cohesive, platens, damping, contact, clock)
    expected = naive.energies(*(args[name] for name in names), y_top, pairs, corners,
                              stiffness, springs, 2e-9)
    assert len(got) == len(ENERGY_COLUMNS)
    for i, column in enumerate(ENERGY_COLUMNS):
        assert expected[i] != 0.0, f"{column} is zero: the case does not exercise it"
        # the overlaps are slivers about 1e-3 of a triangle wide: clipping them loses about
        # three digits to cancellation in either implementation
        rtol = 1e3 * RTOL if column == "fragment_contact" else RTOL
        assert_matches(f"energies.{column}", got[i], expected[i], rtol)


# --- rigid rotation of a meshed particle -----------------------------------------------------


@pytest.fixture(scope="module")
def particle():
    """A rough Fourier particle of 2 mm area-equivalent diameter, meshed at 0.5 mm."""
    contour = shapes.synthesize(shapes.amplitudes_from_controls(0.15, 0.06, 0.05), 7, 512,
                                area=np.pi * RADIUS ** 2)
    return fdem.insert_cohesive(fdem.mesh_contour(contour, SIZE))


def nodal_forces(x, mesh, law, gradients, areas, state=None):
    """(n, 2) assembled triangle (resisting) forces and cohesive forces, from the kernels."""
    triangles = writeable(mesh.triangles, np.int64)
    side_a = writeable(mesh.cohesive_side_a, np.int64)
    side_b = writeable(mesh.cohesive_side_b, np.int64)
    weights = 0.5 * writeable(mesh.cohesive_lengths)
    per_triangle = kernel_triangles(x, triangles, gradients, areas)[0]
    solid = np.zeros_like(x)
    np.add.at(solid, triangles, per_triangle)
    state = initial_state(mesh.n_cohesive) if state is None else state
    per_element, new_state, _ = kernel_cohesive(x, side_a, side_b, weights, law, state)
    cohesive = np.zeros_like(x)
    np.add.at(cohesive, np.column_stack([side_a, side_b]), per_element)
    return solid, cohesive, new_state


def centroid(mesh, areas):
    return (areas[:, None] * mesh.points[mesh.triangles].mean(axis=1)).sum(0) / areas.sum()


def test_rigid_rotation_by_90_degrees_gives_no_force(particle, law):
    areas, gradients = reference_gradients(particle.points, particle.triangles)
    reference = writeable(particle.points)
    centre = centroid(particle, areas)
    strained = reference.copy()
    strained[:, 0] = centre[0] + 1.001 * (reference[:, 0] - centre[0])  # 0.1 % uniaxial
    # (the strain moves both nodes of a pair alike, so only the triangles carry force)
    scale = np.abs(nodal_forces(strained, particle, law, gradients, areas)[0]).max()
    assert scale > 0.0
    worst = 0.0
    for step in range(1, 91):
        x = centre + (reference - centre) @ rotation(0.5 * np.pi * step / 90).T
        solid, cohesive, state = nodal_forces(x, particle, law, gradients, areas)
        worst = max(worst, np.abs(solid).max() / scale, np.abs(cohesive).max() / scale)
        assert np.abs(solid).max() <= 1e-9 * scale, step
        assert np.abs(cohesive).max() <= 1e-9 * scale, step
        assert np.all(state == 0.0), step
    MEASURED["rotation.force_over_0.1%_strain_force"] = worst


def test_rotated_deformed_particle_gives_rotated_forces(particle, law):
    """Co-rotation: forces of a rigidly rotated deformed state are the rotated forces."""
    rng = np.random.default_rng(81)
    areas, gradients = reference_gradients(particle.points, particle.triangles)
    centre = centroid(particle, areas)
    deformed = writeable(particle.points)
    deformed += rng.uniform(-1.0, 1.0, deformed.shape) * 5e-4 * 2 * RADIUS
    solid, cohesive, state = nodal_forces(deformed, particle, law, gradients, areas)
    assert np.any(state[:, COLUMN["onset"]] == 1.0) and np.any(state[:, COLUMN["onset"]] == 0)
    for angle in (0.3, 1.0, 0.5 * np.pi, 2.0, np.pi - 1e-3, -2.5):
        turn = rotation(angle)
        x = centre + (deformed - centre) @ turn.T
        rotated = nodal_forces(x, particle, law, gradients, areas)
        name = "corotation"
        assert_matches(f"{name}.solid", rotated[0], solid @ turn.T, rtol=1e-9)
        assert_matches(f"{name}.cohesive", rotated[1], cohesive @ turn.T, rtol=1e-9)
        for column, label in enumerate(STATE_COLUMNS):
            assert_matches(f"{name}.state.{label}", rotated[2][:, column], state[:, column],
                           rtol=1e-9)
