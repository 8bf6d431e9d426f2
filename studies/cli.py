"""Command line: ``python -m studies <command>`` (or ``fdem-particles <command>``).

Commands
--------
demo
    The small default job: four particles of each of three roundness groups, their
    libraries, crushing tests (2 mm mesh), Weibull summary, tables and figures.
table2
    Table 2 of seed 003 in full: the nine groups x 20 particles crushed on a 1 mm mesh
    (``fdem.SANDSTONE``, platen friction 0.5) through :mod:`studies.sweep`
    (``--libraries-only``: only the nine libraries).
sweep
    A sweep file (TOML, :mod:`studies.sweep`): libraries, every particle crushed with every
    solver setting on local processes or a Dask cluster, one row per case in
    ``results.csv``; an interrupted sweep resumes.
crush
    One particle (a library file and index, or a contour file): a result file and its
    measures.
library
    One library for given targets.
weibull
    Weibull fits (eqs 27-29 and maximum likelihood) of a column of a sweep table, per group.
report
    A sweep table beside seed 003: per-group statistics, the F_D-strength line, the paper's
    findings tested by bootstrap, figures (:mod:`studies.report`).
bench
    Speed of the explicit solver (``python -m studies bench --help``; the same as
    ``python -m studies.bench_solver``).
accuracy
    Error against run time (:mod:`studies.accuracy`): the disc and three Table 2 particles
    over platen speed, adaptive loading, damping, safety factor, mesh and penalty, against
    converged references; a CSV, a summary and the error-time figure with its Pareto front.
stability
    The numerical stability suite on stiff and extreme cases (:mod:`studies.stability`):
    each case completes with a small energy error or is refused with a clear error.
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

    t = sub.add_parser("table2", help="Table 2 of seed 003: 9 groups x 20 particles crushed",
                       description="Table 2 of seed 003: the nine groups x n particles "
                       "crushed (fdem.SANDSTONE, platen friction 0.5) as a sweep; an "
                       "interrupted run resumes.")
    t.add_argument("--out", type=Path,
                   help="output folder (default table2-output, or table2-libraries with "
                        "--libraries-only)")
    t.add_argument("-n", "--n", type=int, default=20, help="particles per group (default 20)")
    t.add_argument("--mesh-size", type=float, default=1e-3,
                   help="mesh size of the crushing tests, m (default 1e-3)")
    t.add_argument("--tolerance", type=float, default=0.05,
                   help="library tolerance of eq 25 (default 0.05)")
    _add_run_options(t)
    t.add_argument("--libraries-only", action="store_true",
                   help="only generate the nine libraries, their figures and particles.csv")

    s = sub.add_parser("sweep", help="run a sweep file (TOML): every particle of every group "
                       "crushed with every solver setting",
                       description="Run or resume a sweep file (TOML; see "
                       "studies/sweeps/*.toml and the studies.sweep docstring).")
    s.add_argument("file", type=Path, help="sweep file (.toml)")
    s.add_argument("--out", type=Path, help="output folder (default <file name>-output)")
    _add_run_options(s)

    c = sub.add_parser("crush", help="crush one particle: a result file and its measures",
                       description="Crush one particle between rigid platens (fdem.crush, "
                       "fdem.SANDSTONE); write its result file and print its measures.")
    source = c.add_mutually_exclusive_group(required=True)
    source.add_argument("--library", type=Path, help="a library file (.npz) ...")
    source.add_argument("--contour", type=Path,
                        help="... or a contour file: .npy or text, (n, 2) x y in metres")
    c.add_argument("--index", type=int, default=0, help="particle of the library (default 0)")
    c.add_argument("--mesh-size", type=float, default=1e-3, help="m (default 1e-3)")
    c.add_argument("--friction", type=float, default=0.5,
                   help="Coulomb coefficient of the platens (default 0.5, as in the demo)")
    c.add_argument("--speed", type=float, help="top platen speed, m/s (default: fdem's)")
    c.add_argument("--damping", type=float, help="fraction of critical (default: fdem's)")
    c.add_argument("--strain", type=float,
                   help="stop at this platen strain (default: fdem's stop, 5 %% strain or "
                        "the force down to half its first major peak)")
    c.add_argument("--out", type=Path, default=Path("crush.npz"),
                   help="result file (default crush.npz)")

    lib = sub.add_parser("library", help="one library for given targets")
    lib.add_argument("--EI", type=float, required=True)
    lib.add_argument("--Rd", type=float, required=True)
    lib.add_argument("--Rg", type=float, required=True)
    lib.add_argument("-n", type=int, default=20)
    lib.add_argument("--tolerance", type=float, default=0.05)
    lib.add_argument("--seed", type=int, default=0)
    lib.add_argument("--out", type=Path, required=True, help="library file (.npz)")
    lib.add_argument("--figure", type=Path, help="also draw the library to this image")

    w = sub.add_parser("weibull", help="Weibull fits of a sweep table's strengths, per group")
    w.add_argument("table", type=Path, help="results.csv of a sweep (or its folder)")
    w.add_argument("--column", default="crushing_strength",
                   help="column to fit (default crushing_strength)")
    w.add_argument("--confidence", type=float, default=0.90)

    r = sub.add_parser("report", help="a sweep table beside seed 003: statistics, findings, "
                                      "figures")
    r.add_argument("table", type=Path, help="results.csv of a sweep (or its folder)")
    r.add_argument("--out", type=Path, required=True, help="folder for report.md and figures")
    r.add_argument("--disc", action="store_true",
                   help="also crush the disc of the same area with the table's settings "
                        "(the paper's reference)")
    r.add_argument("--title", default="Table 2")

    sub.add_parser("bench", add_help=False,
                   help="solver speed: ns per element-step, threads, numpy baseline, compile, "
                        "memory (options: python -m studies bench --help)")
    sub.add_parser("accuracy", add_help=False,
                   help="error against run time, adaptive loading, defaults (options: "
                        "python -m studies accuracy --help)")
    sub.add_parser("stability", add_help=False,
                   help="stability suite on stiff and extreme cases (options: "
                        "python -m studies stability --help)")
    return p


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--workers", type=int,
                        help="local worker processes (default: the number of cores; 0: in "
                             "this process)")
    parser.add_argument("--scheduler",
                        help="address of a Dask scheduler (tcp://host:8786): run there")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress line on stderr")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:
        from .bench_solver import main as bench

        return bench(argv[1:])
    if argv[:1] == ["accuracy"]:
        from .accuracy import main as accuracy

        return accuracy(argv[1:])
    if argv[:1] == ["stability"]:
        from .stability import main as stability

        return stability(argv[1:])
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
        elif args.command == "table2" and args.libraries_only:
            out = args.out or Path("table2-libraries")
            libs = write_libraries(out, TABLE2_GROUPS, n=args.n, tolerance=args.tolerance)
            _summary(libs, out)
        elif args.command == "table2":
            from .sweep import table2_sweep

            sweep = table2_sweep(n=args.n, mesh_size=args.mesh_size, tolerance=args.tolerance)
            _run(sweep, args.out or Path("table2-output"), args)
        elif args.command == "sweep":
            from .sweep import load_sweep

            _run(load_sweep(args.file), args.out or Path(f"{args.file.stem}-output"), args)
        elif args.command == "crush":
            return _crush(args)
        elif args.command == "weibull":
            _weibull(args)
        elif args.command == "report":
            _report(args)
        elif args.command == "library":
            lib = shapes.generate_library(args.EI, args.Rd, args.Rg, args.n,
                                          tolerance=args.tolerance, seed=args.seed)
            lib.save(args.out)
            if args.figure:
                shapes.plot_library(lib).savefig(args.figure, dpi=120)
            _summary({f"EI={args.EI:g} Rd={args.Rd:g} Rg={args.Rg:g}": lib}, args.out)
    except (ValueError, ImportError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:  # a busy output folder, an unreachable scheduler, a bug
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


def _run(sweep, out: Path, args) -> None:
    """Run a sweep and print its table per group."""
    from .sweep import read_table, run_sweep, summary_by_group

    done = run_sweep(sweep, out, workers=args.workers, scheduler=args.scheduler,
                     progress=not args.no_progress)
    print(f"{'group':<14} {'cases':>5} {'failed':>6} {'peaks':>5} {'mean strength (MPa)':>20} "
          f"{'fragments':>9} {'max energy error':>16}")
    for g in summary_by_group(read_table(done.table)):
        print(f"{g['group']:<14} {g['cases']:>5} {g['failed']:>6} {g['fracture_peaks']:>5} "
              f"{g['mean_strength'] / 1e6:>20.3f} {g['mean_fragments']:>9.2f} "
              f"{g['max_energy_error']:>16.3g}")
    print(f"{done.cases} cases: {done.run} run now ({done.wall_time:.0f} s), {done.skipped} "
          f"found done, {done.failed} failed (see the error column); table {done.table}")


def _weibull(args) -> None:
    import numpy as np

    from .sweep import read_table
    from .weibull import fit_mle, fit_rank_regression

    rows = read_table(args.table)
    if rows and args.column not in rows[0]:
        raise ValueError(f"no column {args.column!r}; columns: {sorted(rows[0])}")
    print(f"{'group':<12} {'n':>3} {'m (eq 28)':>9} {'sigma0':>11} {'R^2':>6} "
          f"{'m MLE unbiased':>15} {'bounds':>16}")
    for group in dict.fromkeys(r["group"] for r in rows):
        values = np.array([r[args.column] for r in rows if r["group"] == group
                           and not r.get("error") and r.get("peak_is_fracture", True)],
                          dtype=float)
        values = values[np.isfinite(values)]
        if len(values) < 3:
            print(f"{group:<12} {len(values):>3} (fewer than 3 values)")
            continue
        rank, mle = fit_rank_regression(values), fit_mle(values, args.confidence)
        print(f"{group:<12} {len(values):>3} {rank.m:>9.2f} {rank.sigma0:>11.4g} "
              f"{rank.r2:>6.3f} {mle.m_unbiased:>15.2f} "
              f"[{mle.m_bounds[0]:.2f}, {mle.m_bounds[1]:.2f}]")


def _report(args) -> None:
    from .report import write_report

    disc = None
    if args.disc:
        disc = _disc_reference(args.table)
    path = write_report(args.table, args.out, disc_strength=disc, title=args.title)
    print(f"written {path}")


def _disc_reference(table: Path) -> float:
    """Crushing strength of the disc with the area of the table's particles, crushed with
    the first row's settings."""
    import math

    import numpy as np

    import fdem

    from .sweep import crush_options, read_table

    rows = [r for r in read_table(table) if not r.get("error")]
    row = rows[0]
    diameter = 0.9 * row["peak_force"] / row["crushing_strength"]
    theta = np.linspace(0.0, 2.0 * math.pi, 1024, endpoint=False)
    disc = 0.5 * diameter * np.column_stack([np.cos(theta), np.sin(theta)])
    options = crush_options(row)
    options.pop("particle", None)
    result = fdem.crush(disc, **options)
    print(f"disc reference: d = {diameter * 1e3:.2f} mm, {result.crushing_strength / 1e6:.3f} "
          f"MPa (peak with a crack: {result.peak_is_fracture})")
    return result.crushing_strength


def _load_contour(path: Path):
    import numpy as np

    if path.suffix == ".npz":
        raise ValueError(f"{path}: a .npz is read as a library: use --library {path}")
    try:
        contour = (np.load(path, allow_pickle=False) if path.suffix == ".npy"
                   else np.loadtxt(path, delimiter="," if "," in path.read_text() else None))
    except (OSError, ValueError) as error:
        raise ValueError(f"cannot read the contour file {path}: {error}") from None
    if contour.ndim != 2 or contour.shape[1] != 2:
        raise ValueError(f"{path}: a contour is (n, 2) x y in metres, got shape "
                         f"{contour.shape}")
    return contour


def _crush(args) -> int:
    import fdem

    from .sweep import measures

    if args.library is not None:
        library = shapes.load_library(args.library)
        if not 0 <= args.index < len(library):
            raise ValueError(f"--index {args.index}: {args.library} holds particles 0 to "
                             f"{len(library) - 1}")
        contour = library.contours[args.index]
    else:
        contour = _load_contour(args.contour)
    options = {"mesh_size": args.mesh_size, "friction": args.friction}
    if args.speed is not None:
        options["platen_speed"] = args.speed
    if args.damping is not None:
        options["damping"] = args.damping
    if args.strain is not None:
        options["stop"] = fdem.Stop(strain=args.strain)
    try:
        result = fdem.crush(contour, **options)
    except fdem.InstabilityError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    path = result.save(args.out)
    for name, value in measures(result).items():
        print(f"{name:<24} {value:.6g}" if isinstance(value, float) else f"{name:<24} {value}")
    print(f"written to {path}")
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
