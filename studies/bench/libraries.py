"""Benchmark of particle-library generation for the nine Table 2 targets.

Prints, per target: the acceptance rate (accepted / contours measured), attempts per
particle, wall time per accepted particle and for the 20-particle library, and the
indices the regressions of eqs 22-24 give before any correction (the bias the inverse
Monte Carlo loop removes). Run: ``python -m studies bench-libraries [-n 20]``.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

import shapes
from shapes.indices import measure_valid
from shapes.table2 import TABLE2_GROUPS


def _regression_bias(group, samples: int = 40) -> np.ndarray:
    F = shapes.spectrum(*group.targets)
    return np.array(
        [measure_valid(shapes.synthesize(F, s)).as_array() for s in range(samples)]
    ).mean(axis=0)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(prog="python -m studies bench-libraries",
                                description=__doc__.splitlines()[0])
    p.add_argument("-n", type=int, default=20, help="particles per library")
    p.add_argument("--tolerance", type=float, default=0.05)
    args = p.parse_args(argv)

    # baseline in the same process: one synthesis, one measurement, one F_D
    c = shapes.synthesize(shapes.spectrum(0.75, 0.7, 0.002), 0)
    reps = 50
    t0 = time.perf_counter()
    for s in range(reps):
        shapes.synthesize(shapes.spectrum(0.75, 0.7, 0.002), s)
    t_syn = (time.perf_counter() - t0) / reps
    t0 = time.perf_counter()
    for _ in range(reps):
        measure_valid(c)
    t_meas = (time.perf_counter() - t0) / reps
    t0 = time.perf_counter()
    for _ in range(10):
        shapes.fractal_dimension(c)
    t_fd = (time.perf_counter() - t0) / 10
    print(f"baseline: synthesize {1e3 * t_syn:.2f} ms, measure {1e3 * t_meas:.2f} ms, "
          f"fractal_dimension {1e3 * t_fd:.2f} ms per contour")
    print()
    print(f"{'group':<10} {'regression EI/Rd/Rg':>24} {'accept':>7} {'att/p':>6} "
          f"{'max':>4} {'ms/acc':>7} {'lib s':>6} {'vs base':>8} {'peak MB':>8}")
    totals = []
    for g in TABLE2_GROUPS:
        bias = _regression_bias(g)
        t0 = time.perf_counter()
        lib = shapes.generate_library(*g.targets, args.n, tolerance=args.tolerance, seed=g.seed)
        wall = time.perf_counter() - t0
        # tracemalloc slows allocation about twofold: a second, untimed run for memory
        tracemalloc.start()
        shapes.generate_library(*g.targets, args.n, tolerance=args.tolerance, seed=g.seed)
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        totals.append(wall)
        base = lib.attempts.sum() * (t_syn + t_meas) + len(lib) * t_fd
        print(f"{g.name:<10} {bias[0]:>8.3f}{bias[1]:>8.3f}{bias[2]:>8.4f} "
              f"{lib.overall_acceptance_rate:>7.3f} {lib.attempts.mean():>6.2f} "
              f"{lib.attempts.max():>4d} {1e3 * wall / len(lib):>7.1f} {wall:>6.2f} "
              f"{wall / base:>8.2f} {peak:>8.1f}")
    print(f"\nall nine libraries: {sum(totals):.1f} s; slowest {max(totals):.2f} s "
          f"(aim: under 10 s each). 'vs base' = wall / (attempts x (synthesize + measure) "
          f"+ n x F_D) from the baseline above.")


if __name__ == "__main__":
    main()
