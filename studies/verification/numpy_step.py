"""A pure-numpy, vectorised twin of the numba step driver :func:`fdem.kernels.step.advance`.

It is the baseline of :mod:`studies.bench.solver`: the same velocity-Verlet step, written
with whole-array numpy operations instead of numba loops, mutating the arrays of the same
``fdem.solver.State`` object, so both run side by side in one process and can be
compared step for step.

Every formula follows the numba kernels term by term and in the same order of
operations (the co-rotational CST of :mod:`fdem.kernels.triangle`, the seed 003 cohesive
law of :mod:`fdem.kernels.cohesive` with its branches as ``np.where`` / boolean masks,
the penalty platens with Coulomb friction of :mod:`fdem.kernels.platen`, and the
damping, the damping-work and external-work trapezoids of
:mod:`fdem.kernels.step`). The element forces go into a row buffer of its own,
row-major (triangle ``t`` rows ``3 t + a``, not the kernel's component-major layout);
each node sums its rows in the CSR order of ``scene.force_slots`` (through a padded CSR
table, or ``np.add.at``), and the platen force totals are running sums, so every sum is
taken in the numba order. The co-rotation needs no trigonometry (the kernel normalises
``(F_00 + F_11, F_10 - F_01)``), ``sqrt`` is correctly rounded in both, and the rare onsets
of the "effective" mixed-mode law are evaluated with Python floats (libm's ``pow``, as in
numba). They agreed bitwise until the kernels were compiled with fused multiply-add
(``fastmath`` ``contract``, :mod:`fdem.config`) and began writing ``-f_int`` directly;
they now agree to round-off (1e-16 of the positions after 50 steps, printed by the
benchmark), which is what the baseline needs.

(``np.add.reduceat`` is not used: along the first axis it does not add a segment's rows
in order, which changes the last bits.)

Example
-------
>>> import numpy as np
>>> import fdem
>>> from fdem.solver import State
>>> from studies.verification.numpy_step import numpy_advance
>>> theta = np.linspace(0.0, 2.0 * np.pi, 200, endpoint=False)
>>> scene = fdem.compression_scene(1e-3 * np.column_stack([np.cos(theta), np.sin(theta)]),
...                                mesh_size=5e-4, damping=fdem.Damping(ratio=0.1))
>>> state = State(scene)
>>> numpy_advance(state, scene, 10, scene.time_step.dt)
(0, 10)
"""

from __future__ import annotations

import math

import numpy as np

from fdem.kernels.columns import (
    DAMAGE,
    DN0,
    DN_MAX,
    DNF,
    DS0,
    DS_MAX,
    DSF,
    EFFECTIVE,
    FAILED,
    FORCE_BOTTOM,
    FORCE_TOP,
    G_I,
    G_II,
    GIC,
    GIIC,
    IMPULSE_BOTTOM,
    IMPULSE_TOP,
    KN,
    KP,
    KS,
    KT,
    MU,
    MU_KN_TS0,
    ONSET,
    POWER,
    SPEED,
    TIME,
    TN0,
    TS0,
    WORK,
    Y_BOTTOM,
    Y_I,
    Y_II,
    Y_TOP,
    Y_TOP0,
)
from fdem.kernels.law import ABSENT
from fdem.kernels.step import FAILURE_EVENT, NOT_FINITE, OK

__all__ = ["GATHERS", "numpy_advance", "numpy_advance_arrays"]

#: Ways of summing the buffer rows into nodal forces (see :func:`_gather`).
GATHERS = ("csr", "add_at")


class _Plan:
    """Index arrays and views derived once per call from the state's arrays."""

    def __init__(self, x, triangles, side_a, side_b, contact_nodes, slot_ptr, slot_rows,
                 buffer):
        n_nodes = len(x)
        n_triangles = len(triangles)
        n_cohesive = len(side_a)
        n_resisting = 3 * n_triangles
        self.contact_row = n_resisting + 4 * n_cohesive
        self.n_contacts = len(contact_nodes)
        self.i0, self.i1, self.i2 = (np.ascontiguousarray(triangles[:, a]) for a in range(3))
        self.a_a, self.b_a = (np.ascontiguousarray(side_a[:, j]) for j in range(2))
        self.a_b, self.b_b = (np.ascontiguousarray(side_b[:, j]) for j in range(2))
        # the buffer's blocks as views: triangle t owns rows 3 t + a, element k rows
        # R_c + 4 k + j (a_A, b_A, a_B, b_B), contact j row R_p + j
        self.tri_out = buffer[:n_resisting].reshape(n_triangles, 3, 2)
        self.coh_out = buffer[n_resisting:self.contact_row].reshape(n_cohesive, 4, 2)
        self.contact_out = buffer[self.contact_row:self.contact_row + self.n_contacts]
        # gather in the CSR order: the rows of node i are slot_rows[ptr[i]:ptr[i+1]];
        # resisting (triangle) rows count negative
        n_rows = len(buffer)
        self.row_sign = np.where(np.arange(n_rows) < n_resisting, -1.0, 1.0)[:, None]
        self.signed = np.zeros((n_rows + 1, 2))  # the last row stays 0: padding
        counts = np.diff(slot_ptr)
        # padded CSR table (n_nodes, max rows per node), column s = the node's s-th row
        width = int(counts.max()) if n_nodes else 0
        self.table = np.full((n_nodes, width), n_rows, dtype=np.int64)
        position = np.arange(len(slot_rows)) - np.repeat(slot_ptr[:-1], counts)
        self.slot_nodes = np.repeat(np.arange(n_nodes), counts)
        self.table[self.slot_nodes, position] = slot_rows
        self.slot_rows = slot_rows
        self.n_nodes = n_nodes


def _triangle_forces(x, plan, gradients, areas, lam, mu):
    """Co-rotational CST resisting forces of every triangle, into the buffer's rows."""
    g = gradients
    x0, x1, x2 = x[plan.i0], x[plan.i1], x[plan.i2]
    f00 = x0[:, 0] * g[:, 0, 0] + x1[:, 0] * g[:, 1, 0] + x2[:, 0] * g[:, 2, 0]
    f01 = x0[:, 0] * g[:, 0, 1] + x1[:, 0] * g[:, 1, 1] + x2[:, 0] * g[:, 2, 1]
    f10 = x0[:, 1] * g[:, 0, 0] + x1[:, 1] * g[:, 1, 0] + x2[:, 1] * g[:, 2, 0]
    f11 = x0[:, 1] * g[:, 0, 1] + x1[:, 1] * g[:, 1, 1] + x2[:, 1] * g[:, 2, 1]
    # cos and sin of the polar angle atan2(f10 - f01, f00 + f11), without trigonometry
    c = f00 + f11
    s = f10 - f01
    norm = np.sqrt(c * c + s * s)
    c = c / norm
    s = s / norm
    u00 = c * f00 + s * f10
    u01 = c * f01 + s * f11
    u10 = -s * f00 + c * f10
    u11 = -s * f01 + c * f11
    e00 = u00 - 1.0
    e11 = u11 - 1.0
    e01 = 0.5 * (u01 + u10)
    trace = e00 + e11
    s00 = lam * trace + 2.0 * mu * e00
    s11 = lam * trace + 2.0 * mu * e11
    s01 = 2.0 * mu * e01
    p00 = areas * (c * s00 - s * s01)
    p01 = areas * (c * s01 - s * s11)
    p10 = areas * (s * s00 + c * s01)
    p11 = areas * (s * s01 + c * s11)
    out = plan.tri_out
    for a in range(3):
        out[:, a, 0] = p00 * g[:, a, 0] + p01 * g[:, a, 1]
        out[:, a, 1] = p10 * g[:, a, 0] + p11 * g[:, a, 1]


def _mode_damage(d_max, d0, df):
    """Eqs 5-6 elementwise: 0 if absent or below onset, 1 beyond ``df``, linear softening."""
    with np.errstate(divide="ignore", invalid="ignore"):
        softening = df * (d_max - d0) / (d_max * (df - d0))
    return np.where((d0 <= 0.0) | (d_max <= d0), 0.0, np.where(d_max >= df, 1.0, softening))


def _effective_onset(dn0, ds0, law):
    """``(dm0, dmf)`` of the effective-separation law at onset, one element at a time.

    Onsets are rare events (a few elements in a step), so this loops in Python with
    ``math`` and float ``**``, libm's ``pow`` as in the kernel (numpy's vectorised
    ``power`` may differ in the last bit).
    """
    kn, ks, gic, giic, p = (float(law[i]) for i in (KN, KS, GIC, GIIC, POWER))
    dm0 = np.empty(len(dn0))
    dmf = np.empty(len(dn0))
    for j, (n0, s0) in enumerate(zip(dn0.tolist(), ds0.tolist(), strict=True)):
        e_i = kn * n0 * n0
        e_ii = ks * s0 * s0
        energy = e_i + e_ii
        toughness = ((e_i / energy / gic) ** p + (e_ii / energy / giic) ** p) ** (-1.0 / p)
        dm0[j] = math.sqrt(n0 * n0 + s0 * s0)
        dmf[j] = max(2.0 * toughness * dm0[j] / energy, dm0[j] * (1.0 + 1e-12))
    return dm0, dmf


def _cohesive_forces(x, plan, weights, law, state):
    """Update the damage of every element and write its forces; return the number failed now."""
    if not len(weights):
        return 0
    xa_a, xb_a, xa_b, xb_b = x[plan.a_a], x[plan.b_a], x[plan.a_b], x[plan.b_b]
    tx = 0.5 * (xb_a[:, 0] + xb_b[:, 0] - xa_a[:, 0] - xa_b[:, 0])
    ty = 0.5 * (xb_a[:, 1] + xb_b[:, 1] - xa_a[:, 1] - xa_b[:, 1])
    length = np.sqrt(tx * tx + ty * ty)
    tx = tx / length
    ty = ty / length
    nx = ty
    ny = -tx
    dax = xa_b[:, 0] - xa_a[:, 0]
    day = xa_b[:, 1] - xa_a[:, 1]
    dbx = xb_b[:, 0] - xb_a[:, 0]
    dby = xb_b[:, 1] - xb_a[:, 1]
    dn_a = dax * nx + day * ny
    ds_a = dax * tx + day * ty
    dn_b = dbx * nx + dby * ny
    ds_b = dbx * tx + dby * ty
    kn = law[KN]
    ks = law[KS]

    active = state[:, FAILED] == 0.0
    effective = law[EFFECTIVE] != 0.0
    dn = 0.5 * (dn_a + dn_b)
    ds = 0.5 * (ds_a + ds_b)
    dn_pos = np.maximum(dn, 0.0)
    ds_abs = np.abs(ds)
    # onset by QUADS (Mohr-Coulomb shear strength), projected back onto the surface
    # along the current direction
    strength = law[TS0] * (1.0 + law[MU_KN_TS0] * np.maximum(-dn, 0.0))
    q = (kn * dn_pos / law[TN0]) ** 2 + (ks * ds_abs / strength) ** 2
    onset = np.flatnonzero(active & (state[:, ONSET] == 0.0) & (q >= 1.0))
    if len(onset):
        r = 1.0 / np.sqrt(q[onset])
        dn0 = dn_pos[onset] * r
        ds0 = ds_abs[onset] * r
        state[onset, ONSET] = 1.0
        if effective:
            state[onset, DN0], state[onset, DS0] = _effective_onset(dn0, ds0, law)
            state[onset, DN_MAX] = np.sqrt(dn_pos[onset] * dn_pos[onset]
                                           + ds_abs[onset] * ds_abs[onset])
        else:
            # a component at round-off level is an absent mode
            state[onset, DN0] = np.where(dn0 < ABSENT * law[TN0] / kn, 0.0, dn0)
            state[onset, DS0] = np.where(ds0 < ABSENT * law[TS0] / ks, 0.0, ds0)
            state[onset, DN_MAX] = dn_pos[onset]
            state[onset, DS_MAX] = ds_abs[onset]
    damage_old = state[:, DAMAGE].copy()
    softening = active & (state[:, ONSET] != 0.0)
    if effective:
        dm = np.sqrt(dn_pos * dn_pos + ds_abs * ds_abs)
        state[:, DN_MAX] = np.where(softening, np.maximum(state[:, DN_MAX], dm),
                                    state[:, DN_MAX])
        damage = _mode_damage(state[:, DN_MAX], state[:, DN0], state[:, DS0])
    else:
        state[:, DN_MAX] = np.where(softening, np.maximum(state[:, DN_MAX], dn_pos),
                                    state[:, DN_MAX])
        state[:, DS_MAX] = np.where(softening, np.maximum(state[:, DS_MAX], ds_abs),
                                    state[:, DS_MAX])
        d_n = _mode_damage(state[:, DN_MAX], state[:, DN0], law[DNF])
        d_s = _mode_damage(state[:, DS_MAX], state[:, DS0], law[DSF])
        damage = np.minimum(1.0, np.sqrt(d_n * d_n + d_s * d_s))
    state[:, DAMAGE] = np.where(softening & (damage > damage_old), damage, damage_old)
    # dissipation, trapezoidal in D over the step
    pa = np.maximum(dn_a, 0.0)
    pb = np.maximum(dn_b, 0.0)
    y_i = 0.25 * kn * (pa * pa + pb * pb)
    y_ii = 0.25 * ks * (ds_a * ds_a + ds_b * ds_b)
    increment = state[:, DAMAGE] - damage_old
    grows = active & (increment > 0.0)
    state[:, G_I] = np.where(grows, state[:, G_I] + 0.5 * (y_i + state[:, Y_I]) * increment,
                             state[:, G_I])
    state[:, G_II] = np.where(grows, state[:, G_II] + 0.5 * (y_ii + state[:, Y_II]) * increment,
                              state[:, G_II])
    # eq 11, checked where G_I or G_II grew
    ratio_i = state[:, G_I] / law[GIC]
    ratio_ii = state[:, G_II] / law[GIIC]
    if law[POWER] == 2.0:
        criterion = ratio_i * ratio_i + ratio_ii * ratio_ii
    else:
        criterion = ratio_i ** law[POWER] + ratio_ii ** law[POWER]
    failed_now = grows & ((state[:, DAMAGE] >= 1.0) | (criterion >= 1.0))
    state[failed_now, FAILED] = 1.0
    state[failed_now, DAMAGE] = 1.0
    state[:, Y_I] = np.where(active, y_i, state[:, Y_I])
    state[:, Y_II] = np.where(active, y_ii, state[:, Y_II])
    # tractions at pair a and pair b (compression undamaged), opposite on the two sides,
    # and past onset the turning frame's force c n, + on pair a's nodes and - on pair b's
    remaining = 1.0 - state[:, DAMAGE]
    out = plan.coh_out
    tn_a = kn * dn_a * np.where(dn_a >= 0.0, remaining, 1.0)
    ts_a = remaining * ks * ds_a
    tn_b = kn * dn_b * np.where(dn_b >= 0.0, remaining, 1.0)
    ts_b = remaining * ks * ds_b
    c = weights * (ts_a * dn_a - tn_a * ds_a + ts_b * dn_b - tn_b * ds_b) / (2.0 * length)
    # (not for elements locked in the elastic zone: onset at infinite separations)
    c = np.where((state[:, ONSET] != 0.0) & (state[:, DN0] != np.inf), c, 0.0)
    cx = c * nx
    cy = c * ny
    for pair, tn, ts, sign in ((0, tn_a, ts_a, 1.0), (1, tn_b, ts_b, -1.0)):
        fx = weights * (tn * nx + ts * tx)
        fy = weights * (tn * ny + ts * ty)
        out[:, pair, 0] = fx + sign * cx
        out[:, pair, 1] = fy + sign * cy
        out[:, pair + 2, 0] = sign * cx - fx
        out[:, pair + 2, 1] = sign * cy - fy
    return int(np.count_nonzero(failed_now))


def _friction(side, slip, normal_force, kt_w, mu, touching, friction_state, friction_work):
    """Coulomb return mapping of one platen side, elementwise; the force (0 where apart)."""
    trial = friction_state[:, side] - kt_w * slip
    limit = mu * normal_force
    above = touching & (trial > limit)
    below = touching & (trial < -limit)
    with np.errstate(divide="ignore", invalid="ignore"):
        work = np.where(above, limit * (trial - limit) / kt_w,
                        np.where(below, limit * (-limit - trial) / kt_w, 0.0))
    friction_work += np.where(above | below, work, 0.0)
    trial = np.where(above, limit, np.where(below, -limit, trial))
    friction_state[:, side] = np.where(touching, trial, 0.0)
    return np.where(touching, trial, 0.0)


def _platen_forces(x, v_half, dt, y_top, plan, contact_nodes, contact_weights, platen,
                   friction_state, friction_work):
    """Platen contact forces into the buffer's rows; return ``(F_top, F_bottom)``."""
    kp = platen[KP]
    kt = platen[KT]
    mu = platen[MU]
    y = x[contact_nodes, 1]
    w = contact_weights
    fx = np.zeros(len(contact_nodes))
    fy = np.zeros(len(contact_nodes))
    slip = v_half[contact_nodes, 0] * dt
    gap_bottom = platen[Y_BOTTOM] - y
    bottom = gap_bottom > 0.0
    fn_bottom = np.where(bottom, kp * w * gap_bottom, 0.0)
    fy += fn_bottom
    gap_top = y - y_top
    top = gap_top > 0.0
    fn_top = np.where(top, kp * w * gap_top, 0.0)
    fy -= fn_top
    if mu > 0.0:
        # bottom side first, then top, as the kernel accumulates them
        kt_w = kt * w
        fx += _friction(0, slip, fn_bottom, kt_w, mu, bottom, friction_state, friction_work)
        fx += _friction(1, slip, fn_top, kt_w, mu, top, friction_state, friction_work)
    plan.contact_out[:, 0] = fx
    plan.contact_out[:, 1] = fy
    return _running_sum(fn_top), _running_sum(fn_bottom)


def _running_sum(values):
    """``sum(values)`` added left to right from 0.0, as the kernel's loop does."""
    return float(np.cumsum(values)[-1]) if len(values) else 0.0


def _gather(buffer, plan, gather):
    """Nodal force sums of the buffer rows, each node's rows in CSR order, as the kernel.

    "csr" adds column ``s`` of the padded CSR table (each node's ``s``-th row, the zero
    row past its last) for ``s = 0, 1, ...``; "add_at" scatters the rows with
    ``np.add.at``, which also adds them in index order. Both start from 0.0 and add in the
    kernel's order, so the sums are bitwise those of the numba gather.
    """
    signed = plan.signed
    np.multiply(buffer, plan.row_sign, out=signed[:-1])
    if gather == "add_at":
        forces = np.zeros((plan.n_nodes, 2))
        np.add.at(forces, plan.slot_nodes, signed[plan.slot_rows])
        return forces
    table = plan.table
    forces = signed[table[:, 0]]
    for column in range(1, table.shape[1]):
        forces += signed[table[:, column]]
    return forces


def numpy_advance_arrays(n_steps, dt, clock, x, v, a, mass, free, triangles, gradients, areas,
                         lam, mu, side_a, side_b, weights, law, state, contact_nodes,
                         contact_weights, platen, friction_state, friction_work, alpha, tau,
                         reference, damping_force, damping_work, slot_ptr, slot_rows, buffer,
                         stop_on_failure, gather="csr"):
    """:func:`fdem.kernels.step.advance` in numpy: same arguments, same mutation, same return.

    ``gather`` is "csr" (the padded CSR table of the rows of each node) or "add_at"
    (``np.add.at`` scattered by node); see :func:`_gather`.
    """
    if gather not in GATHERS:
        raise ValueError(f"gather must be one of {GATHERS}, got {gather!r}")
    plan = _Plan(x, triangles, side_a, side_b, contact_nodes, slot_ptr, slot_rows, buffer)
    speed = platen[SPEED]
    y_bottom = platen[Y_BOTTOM]
    mass2 = mass[:, None]
    status = OK
    done = 0
    for _ in range(n_steps):
        v += 0.5 * dt * a
        x += dt * v
        time = clock[TIME] + dt
        y_top = platen[Y_TOP0] - speed * time
        _triangle_forces(x, plan, gradients, areas, lam, mu)
        failed = _cohesive_forces(x, plan, weights, law, state)
        force_top, force_bottom = _platen_forces(x, v, dt, y_top, plan, contact_nodes,
                                                 contact_weights, platen, friction_state,
                                                 friction_work)
        clock[WORK] += 0.5 * (clock[FORCE_TOP] + force_top) * speed * dt
        clock[IMPULSE_TOP] += 0.5 * (clock[FORCE_TOP] + force_top) * dt
        clock[IMPULSE_BOTTOM] += 0.5 * (clock[FORCE_BOTTOM] + force_bottom) * dt
        clock[TIME] = time
        clock[FORCE_TOP] = force_top
        clock[FORCE_BOTTOM] = force_bottom
        clock[Y_TOP] = y_top
        height = y_top - y_bottom
        forces = _gather(buffer, plan, gather)
        if alpha > 0.0:
            c = alpha * mass
            if tau > 0.0:
                # relative to each node's running mean velocity, updated after use
                dx = -c * (v[:, 0] - reference[:, 0])
                dy = -c * (v[:, 1] - reference[:, 1])
                reference[:, 0] += (v[:, 0] - reference[:, 0]) * (dt / tau)
                reference[:, 1] += (v[:, 1] - reference[:, 1]) * (dt / tau)
            else:
                dx = -c * v[:, 0]
                dy = -c * (v[:, 1] + speed * (x[:, 1] - y_bottom) / height)
            forces[:, 0] += dx
            forces[:, 1] += dy
            # trapezoid over the drift just made: the work the leapfrog does with it
            damping_work -= 0.5 * dt * ((damping_force[:, 0] + dx) * v[:, 0]
                                        + (damping_force[:, 1] + dy) * v[:, 1])
            damping_force[:, 0] = dx
            damping_force[:, 1] = dy
        a[...] = free * forces / mass2
        v[...] = free * (v + 0.5 * dt * a)
        done += 1
        if stop_on_failure and failed > 0:
            status = FAILURE_EVENT
            break
    if not (np.isfinite(x).all() and np.isfinite(v).all()):
        status = NOT_FINITE
    return status, done


def numpy_advance(state, scene, n_steps: int, dt: float, stop_on_failure: bool = False,
                  gather: str = "csr"):
    """Mirror of ``fdem.solver.State.advance`` on the numpy step; ``(status, steps_done)``."""
    state.dt = dt
    return numpy_advance_arrays(
        n_steps, dt, state.clock, state.x, state.v, state.a, scene.masses, scene.free,
        state.triangles, scene.gradients, scene.areas, scene.solid.lame_lambda,
        scene.solid.shear_modulus, state.side_a, state.side_b, state.weights, state.law,
        state.state, state.contact_nodes, state.contact_weights, state.platen,
        state.friction_state, state.friction_work, scene.damping_coefficient,
        scene.damping_time, state.reference, state.damping_force, state.damping_work,
        state.ptr, state.rows, np.zeros((scene.buffer_rows, 2)), stop_on_failure,
        gather=gather)
