"""The elastic phase of a crushed disc against an independent static solution.

Dynamic run: the 50 mm sandstone disc at 1 mm between rigid frictionless platens, top
platen at 0.1 m/s, damping 0.2 (relative to each node's running mean velocity; a second
run with the affine reference shows that reference's steady load), stopped at the first
failed cohesive element.

Reference: the static linear problem on the same cohesive mesh (scikit-fem stiffness plus
the same cohesive penalty springs, ``skfem_system`` in conftest.py) with the same penalty
contact the solver uses: a node penetrating a platen by ``g`` gets the force
``platen_penalty * w_i * g`` (tributary weights ``scene.contact_weights``), frictionless so
along y only; the contact set is found by an active-set iteration. The bottom platen is at
``y_min``, the top one at ``y_max - d``. Rigid x translation is removed by fixing x of the
bottom-most node, whose reaction is checked to be nil; rotation is held by the contact
springs (two nodes apart on each platen).

The solver is geometrically nonlinear (co-rotational) and damped; the reference is linear
and static.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import fdem

RADIUS, SIZE = 0.025, 1e-3
DAMPING = 0.2


class StaticReference:
    """Linear static compression between penalty platens, by an active-set iteration."""

    def __init__(self, scene, stiffness, fixed_x=("bottom",)):
        self.scene = scene
        self.stiffness = stiffness.tocsr()
        self.y = np.asarray(scene.points[:, 1])
        self.nodes = scene.contact_nodes
        self.springs = scene.platens.stiffness * scene.contact_weights
        self.ndof = 2 * scene.n_nodes
        ends = {"bottom": int(np.argmin(self.y)), "top": int(np.argmax(self.y))}
        self.fixed = np.array([2 * ends[end] for end in fixed_x])  # x of these nodes
        self.free = np.setdiff1d(np.arange(self.ndof), self.fixed)
        self._factors = {}

    def _factor(self, top, bottom):
        key = (top.tobytes(), bottom.tobytes())
        if key not in self._factors:
            diagonal = np.zeros(self.ndof)
            np.add.at(diagonal, 2 * self.nodes + 1, self.springs * (top | bottom))
            matrix = (self.stiffness + sp.diags(diagonal)).tocsr()
            self._factors[key] = spla.splu(matrix[self.free][:, self.free].tocsc())
        return self._factors[key]

    def _contact(self, d, u, top, bottom):
        """Contact forces on the nodes (2 n,) for the contact set, and the platen forces."""
        y_bottom, y_top = self.scene.y_bottom, self.scene.y_top - d
        yu = self.y[self.nodes] + u[2 * self.nodes + 1]
        forces = self.springs * (bottom * (y_bottom - yu) - top * (yu - y_top))
        f = np.zeros(self.ndof)
        np.add.at(f, 2 * self.nodes + 1, forces)
        settled = (yu > y_top, yu < y_bottom)
        platens = (float(np.sum(self.springs * top * (yu - y_top))),
                   float(np.sum(self.springs * bottom * (y_bottom - yu))))
        return f, settled, platens

    def solve(self, d: float, load: np.ndarray | None = None, internal=None) -> dict:
        """Static state at platen displacement ``d`` (optionally with a body load).

        Linear, or with ``internal(u) -> (2 n,)`` resisting forces solved by a modified
        Newton iteration on the linear tangent.
        """
        load = np.zeros(self.ndof) if load is None else load
        yc = self.y[self.nodes]
        # contact set of the undeformed disc
        top, bottom = yc >= self.scene.y_top - d, yc <= self.scene.y_bottom
        u = np.zeros(self.ndof)
        iterations = 0
        while True:
            iterations += 1
            if iterations > 50:
                raise AssertionError("the active set did not settle in 50 iterations")
            lu = self._factor(top, bottom)
            for _ in range(1 if internal is None else 50):
                f, _, _ = self._contact(d, u, top, bottom)
                resisting = self.stiffness @ u if internal is None else internal(u)
                residual = resisting - f - load
                step = np.zeros(self.ndof)
                step[self.free] = -lu.solve(residual[self.free])
                u += step
                if np.abs(step).max() <= 1e-10 * np.abs(u).max():
                    break
            f, settled, (force_top, force_bottom) = self._contact(d, u, top, bottom)
            if np.array_equal(settled[0], top) and np.array_equal(settled[1], bottom):
                break
            top, bottom = settled
        resisting = self.stiffness @ u if internal is None else internal(u)
        residual = resisting - f - load
        return {
            "u": u,
            "force_top": force_top,
            "force_bottom": force_bottom,
            "reaction": residual[self.fixed],
            "residual": float(np.abs(residual[self.free]).max()),
            "active": (int(top.sum()), int(bottom.sum())),
            "iterations": iterations,
        }


def corotational_forces(scene):
    """``u -> (2 n,)`` resisting forces of the solver's co-rotational model, undamaged.

    Plane-strain CST with the polar rotation of ``F`` and the Biot strain (stress
    ``R s``), cohesive springs ``kn dn, ks ds`` in the frame of the current mid-line, both
    re-derived from the module notes of fdem.kernels.triangle and fdem.kernels.cohesive.
    """
    from fdem.kernels.triangle import reference_gradients

    points = np.asarray(scene.points)
    areas, gradients = reference_gradients(points, scene.triangles)
    lam, mu = scene.solid.lame_lambda, scene.solid.shear_modulus
    m, law = scene.mesh, scene.law
    side_a, side_b, w = m.cohesive_side_a, m.cohesive_side_b, 0.5 * m.cohesive_lengths

    def forces(u):
        x = points + u.reshape(-1, 2)
        f_grad = np.einsum("tai,taj->tij", x[scene.triangles], gradients)
        theta = np.arctan2(f_grad[:, 1, 0] - f_grad[:, 0, 1], f_grad[:, 0, 0] + f_grad[:, 1, 1])
        c, s = np.cos(theta), np.sin(theta)
        rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], 1)
        stretch = np.einsum("tki,tkj->tij", rot, f_grad)
        strain = 0.5 * (stretch + stretch.transpose(0, 2, 1)) - np.eye(2)
        trace = strain[:, 0, 0] + strain[:, 1, 1]
        stress = lam * trace[:, None, None] * np.eye(2) + 2.0 * mu * strain
        piola = areas[:, None, None] * np.einsum("tik,tkj->tij", rot, stress)
        out = np.zeros_like(x)
        np.add.at(out, scene.triangles, np.einsum("tij,taj->tai", piola, gradients))
        tangent = 0.5 * (x[side_a[:, 1]] + x[side_b[:, 1]] - x[side_a[:, 0]] - x[side_b[:, 0]])
        tangent /= np.linalg.norm(tangent, axis=1)[:, None]
        normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
        for j in range(2):
            gap = x[side_b[:, j]] - x[side_a[:, j]]
            dn = np.sum(gap * normal, axis=1)
            ds = np.sum(gap * tangent, axis=1)
            pull = w[:, None] * (law.kn * dn[:, None] * normal + law.ks * ds[:, None] * tangent)
            np.add.at(out, side_a[:, j], -pull)
            np.add.at(out, side_b[:, j], pull)
        return out.ravel()

    return forces


def damping_load(scene, u: np.ndarray, d: float) -> np.ndarray:
    """The solver's damping force at the quasi-static velocity ``speed u / d``.

    With a constant contact set ``u`` is linear in ``d``; the damping force
    ``-alpha m (v - v_aff)``, ``v_aff = (0, -speed (y - y_b) / H)``, is then a steady body
    load. Its rigid x translation and rotation (mass-weighted), which the run does not
    make, are removed, so it has no net x force and no moment.
    """
    points = np.asarray(scene.points)
    mass = np.repeat(scene.masses, 2)
    velocity = scene.loading.speed * u / d
    velocity[1::2] += scene.loading.speed * (points[:, 1] - scene.y_bottom) / scene.height
    centre = scene.masses @ points / scene.masses.sum()
    rotation = np.column_stack([-(points[:, 1] - centre[1]), points[:, 0] - centre[0]]).ravel()
    modes = np.column_stack([np.tile([1.0, 0.0], scene.n_nodes), rotation])
    gram = modes.T @ (mass[:, None] * modes)
    velocity -= modes @ np.linalg.solve(gram, modes.T @ (mass * velocity))
    return -scene.damping_coefficient * mass * velocity


def _dynamic(damping_reference):
    theta = np.linspace(0.0, 2.0 * np.pi, 4000, endpoint=False)
    disc = RADIUS * np.column_stack([np.cos(theta), np.sin(theta)])
    # frictionless, as the static reference is (the package default is friction 0.5)
    scene = fdem.compression_scene(disc, fdem.SANDSTONE, mesh_size=SIZE,
                                   stop=fdem.Stop(strain=0.005, first_failure=True),
                                   platens=fdem.Platens(friction=0.0),
                                   loading=fdem.Loading(speed=0.1),
                                   damping=fdem.Damping(ratio=DAMPING, reference=damping_reference))
    start = time.perf_counter()
    result = fdem.run(scene)
    wall = time.perf_counter() - start
    history = result.history
    force = 0.5 * (history["force_top"] + history["force_bottom"])
    first_damage = int(np.argmax(history["max_damage"] > 0.0))
    assert history["max_damage"][first_damage] > 0.0, "no damage before the stop"
    peak = force[first_damage]
    start_index = int(np.argmax(force >= 0.1 * peak))
    compared = np.unique(np.linspace(start_index, first_damage, 10).round().astype(int))
    print(f"\ndynamic run: {result.steps} steps in {wall:.1f} s, stop {result.stop_reason}; "
          f"first damage at d = {history['displacement'][first_damage]:.4e} m, "
          f"F = {peak:.5e} N/m")
    return {"scene": scene, "result": result, "force": force, "peak": peak,
            "displacement": history["displacement"], "compared": compared}


@pytest.fixture(scope="module")
def dynamic():
    """Damping on the velocity relative to each node's running mean (no steady load)."""
    return _dynamic("mean")


@pytest.fixture(scope="module")
def dynamic_affine():
    """Damping on the velocity relative to the platens' affine field."""
    return _dynamic("affine")


def _reference(dynamic, skfem_system):
    start = time.perf_counter()
    scene = dynamic["scene"]
    static = StaticReference(scene, skfem_system(scene)[0])
    states = [static.solve(dynamic["displacement"][i]) for i in dynamic["compared"]]
    print(f"\nstatic reference: {len(states)} solves in {time.perf_counter() - start:.1f} s, "
          f"active sets {sorted({s['active'] for s in states})}")
    return static, states


@pytest.fixture(scope="module")
def reference(dynamic, skfem_system):
    return _reference(dynamic, skfem_system)


@pytest.fixture(scope="module")
def reference_affine(dynamic_affine, skfem_system):
    return _reference(dynamic_affine, skfem_system)


def test_static_reference_is_well_posed(dynamic, reference):
    _, states = reference
    for state in states:
        force = 0.5 * (state["force_top"] + state["force_bottom"])
        assert np.abs(state["reaction"]).max() < 1e-9 * force  # x constraint: no load
        assert abs(state["force_top"] - state["force_bottom"]) < 1e-9 * force
        assert min(state["active"]) >= 1


def relative_differences(dynamic, states) -> np.ndarray:
    static = np.array([0.5 * (s["force_top"] + s["force_bottom"]) for s in states])
    dyn = dynamic["force"][dynamic["compared"]]
    rel = (dyn - static) / static
    for d, f, r in zip(dynamic["displacement"][dynamic["compared"]], dyn, rel, strict=True):
        print(f"  d = {d:.4e} m  F_dyn = {f:.5e} N/m  (F_dyn - F_static) / F_static = {r:+.4f}")
    return rel


def test_dynamic_force_matches_static_reference(dynamic, reference):
    rel = relative_differences(dynamic, reference[1])
    print(f"  max |relative difference| {np.abs(rel).max():.4f}")
    assert np.all(np.abs(rel) < 0.02)


def test_affine_damping_reference_carries_a_steady_load(dynamic_affine, reference_affine):
    """Measured: with damping relative to the affine field F_dyn sits about 3 % below the
    static force at the 10 % point (a constant ~390 N/m): the disc's quasi-static velocity
    field is not affine, so the damping pushes its upper half down. This is why the
    "mean" reference exists; the next test shows the offset is exactly that load."""
    rel = relative_differences(dynamic_affine, reference_affine[1])
    assert rel[0] < -0.02


def test_dynamic_force_matches_static_reference_with_the_damping_load(dynamic_affine,
                                                                       reference_affine):
    """The reference loaded by the damping force of its own quasi-static velocity field."""
    dynamic = dynamic_affine
    static, states = reference_affine
    assert len({s["active"] for s in states}) == 1  # so u is linear in d
    load = damping_load(dynamic["scene"], states[-1]["u"],
                        dynamic["displacement"][dynamic["compared"][-1]])
    loaded = [static.solve(dynamic["displacement"][i], load) for i in dynamic["compared"]]
    for state in loaded:
        assert np.abs(state["reaction"]).max() < 1e-6 * state["force_top"]
    rel = relative_differences(dynamic, loaded)
    shift = 0.5 * (loaded[0]["force_top"] + loaded[0]["force_bottom"]
                   - states[0]["force_top"] - states[0]["force_bottom"])
    print(f"  the damping load changes the static force by {shift:.1f} N/m; "
          f"max |relative difference| {np.abs(rel).max():.4f}")
    assert np.all(np.abs(rel) < 0.01)


def test_geometric_nonlinearity_accounts_for_the_rest(dynamic_affine, reference_affine,
                                                      skfem_system):
    """At first damage: the co-rotational static solution with the damping load.

    The modified Newton iteration on the linear tangent needs the rotation held (the
    contact springs alone leave it nearly free, and the compression softens it): x of the
    top-most node is fixed as well, and its reaction is checked to be small.
    """
    dynamic = dynamic_affine
    scene = dynamic["scene"]
    static, states = reference_affine
    index = dynamic["compared"][-1]
    d = dynamic["displacement"][index]
    held = StaticReference(scene, static.stiffness, fixed_x=("bottom", "top"))
    load = damping_load(scene, states[-1]["u"], d)
    start = time.perf_counter()
    linear = held.solve(d, load)
    nonlinear = held.solve(d, load, internal=corotational_forces(scene))
    wall = time.perf_counter() - start
    force = {name: 0.5 * (s["force_top"] + s["force_bottom"])
             for name, s in (("linear", linear), ("nonlinear", nonlinear))}
    geometric = force["nonlinear"] / force["linear"] - 1.0
    remaining = dynamic["force"][index] / force["nonlinear"] - 1.0
    print(f"\nat d = {d:.4e} m: (nonlinear - linear) / linear = {geometric:+.5f}, "
          f"(F_dyn - nonlinear) / nonlinear = {remaining:+.5f}, x reactions "
          f"{np.array2string(nonlinear['reaction'], precision=3)} N/m, residual "
          f"{nonlinear['residual']:.2e} N/m, {wall:.1f} s")
    assert np.abs(nonlinear["reaction"]).max() < 1e-3 * force["nonlinear"]
    assert nonlinear["residual"] < 1e-9 * force["nonlinear"]
    assert abs(geometric) < 0.01
    assert abs(remaining) < 0.002


def test_platen_forces_balance(dynamic):
    history = dynamic["result"].history
    force, peak = dynamic["force"], dynamic["peak"]
    window = (force >= 0.1 * peak) & (force <= peak)
    imbalance = np.abs(history["force_top"] - history["force_bottom"])[window] / peak
    print(f"\n|F_top - F_bottom| / F_first_damage over {window.sum()} samples: "
          f"max {imbalance.max():.2e}")
    assert window.sum() > 10
    assert np.all(imbalance < 0.02)
