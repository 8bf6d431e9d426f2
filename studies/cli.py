"""Command line: ``python -m studies <command>`` (or ``fdem-particles <command>``).

Commands
--------
demo
    The small default job: four particles of each of three roundness groups, their
    libraries, crushing tests (2 mm mesh), Weibull summary, tables and figures.
table2
    The nine Table 2 libraries of seed 003 (20 particles each by default).
library
    One library for given targets.
bench
    Speed of the explicit solver (``python -m studies bench --help``; the same as
    ``python -m studies.bench_solver``).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import shapes
from shapes.table2 import TABLE2_GROUPS

from .libraries import write_libraries

DEMO_GROUPS = ("Rd=0.5", "Rd=0.7", "Rd=0.9")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m studies", description=__doc__.splitlines()[0])
    p.add_argument("-v", "--verbose", action="store_true", help="log progress")
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("demo", help="small default job (a few particles, figure, table)")
    d.add_argument("--out", type=Path, default=Path("demo-output"))
    d.add_argument("-n", type=int, default=4, help="particles per group (default 4)")
    d.add_argument("--mesh-size", type=float, default=2e-3,
                   help="mesh size of the crushing tests, m (default 2e-3)")

    t = sub.add_parser("table2", help="the nine Table 2 libraries")
    t.add_argument("--out", type=Path, default=Path("table2-libraries"))
    t.add_argument("-n", type=int, default=20)
    t.add_argument("--tolerance", type=float, default=0.05)

    lib = sub.add_parser("library", help="one library for given targets")
    lib.add_argument("--EI", type=float, required=True)
    lib.add_argument("--Rd", type=float, required=True)
    lib.add_argument("--Rg", type=float, required=True)
    lib.add_argument("-n", type=int, default=20)
    lib.add_argument("--tolerance", type=float, default=0.05)
    lib.add_argument("--seed", type=int, default=0)
    lib.add_argument("--out", type=Path, required=True, help="library file (.npz)")
    lib.add_argument("--figure", type=Path, help="also draw the library to this image")

    sub.add_parser("bench", add_help=False,
                   help="solver speed: ns per element-step, threads, numpy baseline, compile, "
                        "memory (options: python -m studies bench --help)")
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:
        from .bench_solver import main as bench

        return bench(argv[1:])
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        if args.command == "demo":
            from .demo import crush_libraries, summarise

            groups = [g for g in TABLE2_GROUPS if g.name in DEMO_GROUPS]
            libs = write_libraries(args.out, groups, n=args.n)
            _summary(libs, args.out)
            summarise(args.out, crush_libraries(args.out, libs, mesh_size=args.mesh_size))
        elif args.command == "table2":
            libs = write_libraries(args.out, TABLE2_GROUPS, n=args.n, tolerance=args.tolerance)
            _summary(libs, args.out)
        elif args.command == "library":
            lib = shapes.generate_library(args.EI, args.Rd, args.Rg, args.n,
                                          tolerance=args.tolerance, seed=args.seed)
            lib.save(args.out)
            if args.figure:
                shapes.plot_library(lib).savefig(args.figure, dpi=120)
            _summary({f"EI={args.EI:g} Rd={args.Rd:g} Rg={args.Rg:g}": lib}, args.out)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


def _summary(libraries: dict, out) -> None:
    print(f"{'group':<12} {'n':>3} {'accept':>7} {'EI':>13} {'Rd':>13} {'Rg':>15} {'F_D':>13}")
    for name, lib in libraries.items():
        m, s = lib.measured.mean(axis=0), lib.measured.std(axis=0)
        fd = lib.fractal_dimension
        print(f"{name:<12} {len(lib):>3} {lib.overall_acceptance_rate:>7.2f} "
              f"{m[0]:.3f}+-{s[0]:.3f} {m[1]:.3f}+-{s[1]:.3f} {m[2]:.4f}+-{s[2]:.4f} "
              f"{fd.mean():.3f}+-{fd.std():.3f}")
    print(f"written to {out}")
