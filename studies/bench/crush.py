"""One crushing test of the 50 mm disc to the default stop, and its mesh sensitivity.

``python -m studies bench-crush`` runs ``fdem.crush`` (Table 1 sandstone, the default
platen speed or ``--speed``, damping 0.1, the default post-peak stop) for each mesh size,
penalty and platen choice asked for, and prints the first major peak, crushing and
Brazilian strengths, the displacement at the peak, the failed faces at the stop and how
many of them lie within 5 mm of a platen (local crushing) or not (a split), the energy
balance error, the steps, the wall time and how it splits between the numba step driver
and the Python side (history, guards, stop checks), and the driver's cost in ns per
element (triangle or cohesive element) per step. Beside each run, a baseline timed in the
same process on the same scene from its intact state: ``--baseline-steps`` numba steps
(scaled as h^2 from 1 mm: the same work) and the vectorised numpy twin of the step
(:mod:`studies.verification.numpy_step`), in ns per element per step. The two baselines
tell how fast the machine runs today (its load varies by several times from day to day), so a wall
time is read against them, not against another day's; they do not slow by the same
factor (numba 1.6 times and numpy 2.3 times on one slow day against a fast one), so they
give a range, not one calibration factor. The ratio run / intact numba is
what fracture, fragment contact and the Python side cost on top of the elastic step. The
process's peak resident set closes the table. ``--shear-friction`` gives the law a
Mohr-Coulomb onset (``CohesiveLaw.shear_friction``) and ``--post-peak`` another stop
fraction. ``--strain S --post-peak-speed V`` runs the crushing phase instead: to ``S``
of platen strain, with the crushing-phase family's loading
(``AdaptiveLoading(fast=0.3, onset=0.5, post_peak=V, settle=1)``), where fragment
contact dominates the step. Figures, no assertions.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource

import numba
import numpy as np

import fdem

from .solver import disc, scaled_steps, time_numba, time_numpy


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies bench-crush", description=__doc__)
    p.add_argument("--sizes", type=float, nargs="+", default=[2e-3, 1e-3])
    p.add_argument("--penalties", nargs="+", default=["table", "50"],
                   help="'table' (Table 1 kn) and/or mesh-objective alpha values")
    p.add_argument("--platens", nargs="+", default=["flat"], choices=["flat", "jaws"])
    p.add_argument("--radius", type=float, default=0.025)
    p.add_argument("--speed", type=float, default=None,
                   help="platen speed, m/s (default: the package default)")
    p.add_argument("--shear-friction", type=float, default=0.0,
                   help="Mohr-Coulomb coefficient of the onset shear strength "
                        "(CohesiveLaw.shear_friction; default 0, Table 1 as written)")
    p.add_argument("--post-peak", type=float, default=None,
                   help="stop when the force has fallen to this fraction of the peak "
                        "(default: the package default)")
    p.add_argument("--strain", type=float, default=None,
                   help="stop at this platen strain instead (the crushing phase)")
    p.add_argument("--post-peak-speed", type=float, default=None,
                   help="with --strain: adaptive loading at this speed after the peak, m/s")
    p.add_argument("--baseline-steps", type=int, default=2000,
                   help="numba steps of the same-process baseline at 1 mm (h^2 scaled; the "
                        "numpy twin runs 1/40 of them); 0 leaves the baseline out")
    args = p.parse_args(argv)
    if args.baseline_steps < 0:
        p.error(f"--baseline-steps must be 0 (no baseline) or positive, not "
                f"{args.baseline_steps}")
    options = {} if args.speed is None else {"platen_speed": args.speed}
    if args.post_peak is not None:
        options["stop"] = dataclasses.replace(fdem.scene.DEFAULT_STOP, post_peak=args.post_peak)
    if (args.strain is None) != (args.post_peak_speed is None):
        p.error("--strain and --post-peak-speed go together")
    if args.strain is not None:
        if not (0 < args.strain < 1 and args.post_peak_speed > 0):
            p.error("--strain must lie in (0, 1) and --post-peak-speed be positive")
        options["stop"] = fdem.Stop(strain=args.strain)
        options["loading"] = fdem.AdaptiveLoading(fast=0.3, onset=0.5,
                                                  post_peak=args.post_peak_speed, settle=1)
    law = dataclasses.replace(fdem.SANDSTONE.cohesive, shear_friction=args.shear_friction)
    options["material"] = fdem.SANDSTONE.with_cohesive(law)
    print(f"{'platens':>7} {'h mm':>5} {'penalty':>8} {'F peak kN/m':>11} {'sigma_f MPa':>11} "
          f"{'sigma_t/tn0':>11} {'d_peak mm':>9} {'failed (near platen)':>20} "
          f"{'parts >10%':>10} {'crack deg, mm':>13} {'E err':>8} {'steps':>7} "
          f"{'wall s':>7} {'driver s':>8} {'search s':>8} {'ns/el-st':>8} "
          f"{'intact ns':>9} {'numpy ns':>8} {'run/intact':>10}")
    shape = disc(args.radius)
    for platens in args.platens:
        for h in args.sizes:
            mesh = fdem.mesh_contour(shape, h)
            for penalty in args.penalties:
                factor = None if penalty == "table" else float(penalty)
                scene = fdem.compression_scene(mesh, mesh_size=h, cohesive_factor=factor,
                                               platens=fdem.Platens(kind=platens), **options)
                intact, numpy_cost = baseline(scene, h, args.baseline_steps)
                result = fdem.run(scene)
                spent = {"driver": result.timings["steps"],
                         "search": result.timings["contact_search"]}
                elements = scene.n_triangles + scene.n_cohesive
                cost = 1e9 * spent["driver"] / (result.steps * elements)
                m = scene.mesh
                mid_y = 0.5 * (m.points[m.cohesive_side_a[:, 0], 1]
                               + m.points[m.cohesive_side_a[:, 1], 1])[result.failed]
                near = int(np.sum((mid_y > scene.y_top - 5e-3) | (mid_y < scene.y_bottom + 5e-3)))
                failed = f"{int(result.failed.sum())} ({near})"
                parts = int((result.fragments.mass_fractions >= 0.1).sum())
                crack = result.separating_crack
                where = (f"{crack.angle:.1f}, {crack.offset * 1e3:.1f}" if crack.found
                         else "-")
                split = result.brazilian_strength / scene.law.tn0
                print(f"{platens:>7} {h * 1e3:>5.2g} {penalty:>8} "
                      f"{result.peak_force * 1e-3:>11.1f} {result.crushing_strength / 1e6:>11.3f} "
                      f"{split:>11.3f} "
                      f"{result.displacement_at_peak * 1e3:>9.4f} {failed:>20} {parts:>10} "
                      f"{where:>13} {result.energy_balance_error:>8.1e} {result.steps:>7} "
                      f"{result.wall_time:>7.2f} {spent['driver']:>8.2f} "
                      f"{spent['search']:>8.2f} {cost:>8.1f} {intact:>9.1f} "
                      f"{numpy_cost:>8.1f} {cost / intact:>10.2f}", flush=True)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"peak resident set {peak:.0f} MB; load {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


def baseline(scene, h: float, steps_at_1mm: int) -> tuple[float, float]:
    """ns per element per step of ``scene`` from its intact state: numba on all threads
    (best of 2; ``steps_at_1mm`` scaled as h^2) and the numpy twin (1/40 of them); NaN if
    ``steps_at_1mm`` is 0."""
    if steps_at_1mm == 0:
        return float("nan"), float("nan")
    elements = scene.n_triangles + scene.n_cohesive
    n_numba = scaled_steps(steps_at_1mm, h)
    n_numpy = scaled_steps(max(steps_at_1mm // 40, 1), h, minimum=5)
    numba_time, _ = time_numba(scene, n_numba, numba.config.NUMBA_NUM_THREADS, 2)
    numpy_time, _ = time_numpy(scene, n_numpy, 1)
    return 1e9 * numba_time / (n_numba * elements), 1e9 * numpy_time / (n_numpy * elements)


if __name__ == "__main__":
    raise SystemExit(main())
