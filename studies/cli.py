"""Command line: ``python -m studies <command>`` (or ``fdem-particles <command>``).

Commands
--------
demo
    The small default job: four particles of each of three roundness groups, their
    libraries, crushing tests (2 mm mesh), Weibull summary, tables and figures.
table2
    Table 2 of seed 003 in full: the nine groups x 20 particles crushed on a 1 mm mesh
    (``fdem.SANDSTONE``, the package's defaults) through :mod:`studies.sweep`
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
breakage
    A sweep's breakage data for population-balance and DEM breakage models
    (:mod:`studies.breakage`): per-particle measures, fragments, fits, breakage matrix.
Studies that verify the solver, study the paper's choices and time the code, each a module
of its own with its own options (``python -m studies <command> --help``), listed in
:data:`FORWARDED`: ``bench`` (:mod:`studies.bench.solver`), ``bench-crush``,
``bench-meshing``, ``bench-libraries`` (:mod:`studies.bench`); ``accuracy``,
``stability``, ``crushing-phase``, ``brazilian``, ``penalty-report``, ``defaults``,
``reference-runs`` (:mod:`studies.verification`); ``designs``, ``roughness-readings``,
``pilot``, ``size-effect``, ``end-of-test`` (the Table 2 fidelity and the size effect).
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
from pathlib import Path

import shapes
from fdem.scene import DEFAULTS, MESH_SIZE
from shapes.table2 import DESIGN, TABLE2_GROUPS

from . import commands
from .libraries import write_libraries

DEMO_GROUPS = ("Rd=0.5", "Rd=0.7", "Rd=0.9")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m studies", description=__doc__.splitlines()[0],
                                epilog=EXIT_CODES,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-v", "--verbose", action="store_true", help="log progress")
    p.add_argument("--debug", action="store_true",
                   help="show the Python traceback of an error (default: a one-line message)")
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("demo", help="small default job (a few particles, figure, table)",
                       description="The README's main job: three roundness groups of Table 2, "
                       "n particles each, crushed and summarised; an interrupted demo resumes.")
    d.add_argument("--out", type=Path, default=Path("demo-output"),
                   help="output folder (default demo-output)")
    d.add_argument("-n", type=int, default=4, help="particles per group (default 4)")
    d.add_argument("--mesh-size", type=float, default=2e-3,
                   help="mesh size of the crushing tests, m (default 2e-3)")
    _add_progress(d)

    t = sub.add_parser("table2", help="Table 2 of seed 003: 9 groups x 20 particles crushed",
                       description="Table 2 of seed 003: the nine groups x n particles "
                       "crushed (fdem.SANDSTONE, fdem's defaults) as a sweep; an "
                       "interrupted run resumes.", epilog=EXIT_CODES,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    t.add_argument("--out", type=Path,
                   help="output folder (default table2-output, or table2-libraries with "
                        "--libraries-only)")
    t.add_argument("-n", "--n", type=int, default=20, help="particles per group (default 20)")
    t.add_argument("--mesh-size", type=float, default=1e-3,
                   help="mesh size of the crushing tests, m (default 1e-3)")
    t.add_argument("--tolerance", type=float, default=0.05,
                   help="library tolerance of eq 25, relative (default 0.05)")
    t.add_argument("--design", default=DESIGN,
                   help="the baseline of the indices a group does not vary: "
                        + ", ".join(f"{k} ({v.source})" for k, v in shapes.DESIGNS.items())
                        + f" (default {DESIGN})")
    _add_reading(t)
    _add_run_options(t)
    t.add_argument("--libraries-only", action="store_true",
                   help="only generate the nine libraries, their figures and particles.csv")

    s = sub.add_parser("sweep", help="run a sweep file (TOML): every particle of every group "
                       "crushed with every solver setting",
                       description="Run or resume a sweep file (TOML; see "
                       "studies/sweeps/*.toml and the studies.sweep docstring).",
                       epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("file", type=Path, help="sweep file (.toml)")
    s.add_argument("--out", type=Path, help="output folder (default <file name>-output)")
    _add_run_options(s)

    c = sub.add_parser("crush", help="crush one particle: a result file and its measures",
                       description="Crush one particle between rigid platens (fdem.crush, "
                       "fdem.SANDSTONE); write its result file and print its measures.")
    source = c.add_mutually_exclusive_group(required=True)
    source.add_argument("--library", type=Path,
                        help="a library file (.npz) ... (one of the two is required)")
    source.add_argument("--contour", type=Path,
                        help="... or a contour file: .npy or text, (n, 2) x y in metres "
                             "(required if no --library)")
    c.add_argument("--index", type=int, default=0, help="particle of the library (default 0)")
    c.add_argument("--mesh-size", type=float, default=MESH_SIZE,
                   help=f"mesh size, m (default {MESH_SIZE:g})")
    friction = DEFAULTS["platens.friction"]
    c.add_argument("--friction", type=float, default=friction,
                   help=f"Coulomb coefficient of the platens (default {friction:g}, fdem's)")
    c.add_argument("--speed", type=float,
                   help=f"top platen speed, m/s (default {DEFAULTS['loading.speed']:g}, "
                        "fdem's)")
    c.add_argument("--damping", type=float,
                   help=f"fraction of critical damping (default {DEFAULTS['damping.ratio']:g}, "
                        "fdem's)")
    c.add_argument("--strain", type=float,
                   help="stop at this platen strain (default: fdem's stop, 5 %% strain or "
                        "the force down to half its first major peak)")
    c.add_argument("--out", type=Path, default=Path("crush.npz"),
                   help="result file (default crush.npz)")
    _add_progress(c)

    lib = sub.add_parser("library", help="one library for given targets",
                         description="One particle library (inverse Monte Carlo, seed 003 "
                         "section 2.4) for targets EI, Rd, Rg: a .npz file and a table.")
    lib.add_argument("--EI", type=float, required=True,
                     help="target elongation index, minimum / maximum Feret diameter "
                          f"({_range('EI_RANGE')})")
    lib.add_argument("--Rd", type=float, required=True,
                     help=f"target roundness, eq 13 ({_range('RD_RANGE')})")
    lib.add_argument("--Rg", type=float, required=True,
                     help=f"target roughness, eq 14 ({_range('RG_RANGE')})")
    lib.add_argument("-n", type=int, default=20, help="particles (default 20)")
    lib.add_argument("--tolerance", type=float, default=0.05,
                     help="largest relative error of each index, eq 25 (default 0.05)")
    lib.add_argument("--seed", type=int, default=0, help="library seed, >= 0 (default 0)")
    lib.add_argument("--area", type=float, default=shapes.DEFAULT_AREA,
                     help=f"area of every particle, m^2 (default {shapes.DEFAULT_AREA:.4g}, "
                          "a 50 mm disc's)")
    _add_reading(lib)
    lib.add_argument("--out", type=Path, required=True, help="library file (.npz)")
    lib.add_argument("--figure", type=Path, help="also draw the library to this image "
                                                 "(.png, .pdf, ...; default none)")
    _add_progress(lib)

    w = sub.add_parser("weibull", help="Weibull fits of a sweep table's strengths, per group",
                       description="Weibull fits of a column of a sweep table, per group: "
                       "rank regression (eqs 27-29) and maximum likelihood.")
    w.add_argument("table", type=Path, help="results.csv of a sweep (or its folder)")
    w.add_argument("--column", default="crushing_strength",
                   help="column to fit, in its unit (default crushing_strength, Pa)")
    w.add_argument("--confidence", type=float, default=0.90,
                   help="confidence of the bounds on the modulus, in (0, 1) (default 0.90)")

    b = sub.add_parser("breakage", help="breakage data of a sweep for population-balance "
                                        "and DEM breakage models",
                       description="Breakage data of a sweep's results for population-"
                       "balance and DEM breakage models (studies.breakage): breakage.csv "
                       "(a row per particle, units in the column names), fragments.csv, "
                       "breakage_model.json (Vogel & Peukert, Tavares and JK fits per "
                       "group, the breakage matrix columns) and figures.")
    b.add_argument("results", type=Path, help="the folder of a sweep (its results.csv and "
                                              "results/)")
    b.add_argument("--out", type=Path, required=True, help="folder for the files")
    b.add_argument("--classes", type=int, default=12,
                   help="size classes of the sqrt(2) grid (default 12)")
    b.add_argument("--diagonal", choices=("retained", "excluded"), default="retained",
                   help="the breakage matrix's diagonal: the mass left in the feed class, "
                        "or none (default retained)")

    r = sub.add_parser("report", help="a sweep table beside seed 003: statistics, findings, "
                                      "figures",
                       description="A sweep table beside seed 003: per-group statistics, "
                       "the F_D-strength line, the paper's findings, figures.")
    r.add_argument("table", type=Path, help="results.csv of a sweep (or its folder)")
    r.add_argument("--out", type=Path, required=True, help="folder for report.md and figures")
    r.add_argument("--disc", action="store_true",
                   help="also crush the disc of the same area with the table's settings "
                        "(the paper's reference)")
    r.add_argument("--title", default="Table 2", help="title of the report (default Table 2)")

    for name, (_, text) in FORWARDED.items():
        sub.add_parser(name, add_help=False,
                       help=f"{text} (options: python -m studies {name} --help)")
    return p


def _range(name: str) -> str:
    low, high = getattr(shapes.fourier, name)
    return f"{low:g} to {high:g}"


def _add_reading(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--reading", default=shapes.ROUGHNESS_READING,
                        help="outline r' of the roughness, eq 14: "
                             + ", ".join(f"{k} ({v})"
                                         for k, v in shapes.ROUGHNESS_READINGS.items())
                             + f" (default {shapes.ROUGHNESS_READING})")


def _add_progress(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar on stderr (there is none when stderr is not "
                             "a terminal)")


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--workers", type=int,
                        help="local worker processes (default: the number of cores; 0: in "
                             "this process)")
    parser.add_argument("--scheduler",
                        help="address of a Dask scheduler (tcp://host:8786): run there "
                             "(default: local processes)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar on stderr (off too when stderr is not a "
                             "terminal: one line per case then)")


#: Exit codes of every subcommand (also in the README).
EXIT_CODES = """exit codes:
  0  done (the demo: always, once it ran)
  1  some cases failed (their rows hold the error), a run went unstable, or an
     internal error
  2  bad input: an argument, a sweep file, a missing or damaged file
  130 interrupted (Ctrl-C); what was finished is kept"""

#: Commands run by a study module's own ``main``: name -> (module, what it does).
FORWARDED = {
    "bench": ("bench.solver", "solver speed: ns per element-step, threads, numpy baseline, "
                              "compile, memory"),
    "bench-crush": ("bench.crush", "time whole crushing runs: jaws and flat platens, "
                                   "penalties, the crushing phase"),
    "bench-meshing": ("bench.meshing", "time the meshing and the cohesive insertion"),
    "bench-libraries": ("bench.libraries", "time the generation of particle libraries"),
    "accuracy": ("verification.accuracy", "error against run time, adaptive loading, "
                                          "defaults"),
    "stability": ("verification.stability", "stability suite on stiff and extreme cases"),
    "crushing-phase": ("verification.crushing_phase", "the crushing-phase family: runs past "
                                                      "the peak to 15 % strain"),
    "brazilian": ("verification.brazilian", "the Brazilian disc: splitting stress and "
                                            "crack path"),
    "penalty-report": ("verification.penalty_report", "stiffness and time step of the "
                                                      "cohesive penalties"),
    "defaults": ("verification.defaults", "the study behind the package's defaults"),
    "reference-runs": ("verification.reference_runs", "five reference runs and their "
                                                      "bitwise digest"),
    "designs": ("designs", "the smooth Table 2 design: the smallest Rg the generator "
                           "reaches"),
    "roughness-readings": ("roughness_readings", "the roughness readings on the Table 2 "
                                                 "targets"),
    "pilot": ("pilot", "the pilot of the Table 2 criterion over every candidate"),
    "size-effect": ("size_effect", "strength and specific fracture energy against size"),
    "end-of-test": ("end_of_test", "where the fragment count settles, from the "
                                   "crushing-phase records"),
}

#: Errors that mean the input is wrong: a one-line message and exit code 2.
_BAD_INPUT = (shapes.ShapesError, ValueError, OSError, ImportError)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = argv[:1] == ["--debug"]
    name = argv[debug] if len(argv) > debug else None
    if name in FORWARDED:
        import functools
        import importlib
        import inspect

        entry = importlib.import_module(f"studies.{FORWARDED[name][0]}").main
        keywords = ({"prog": f"python -m studies {name}"}
                    if "prog" in inspect.signature(entry).parameters else {})
        return _guarded(functools.partial(entry, argv[debug + 1:], **keywords), debug)
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    return _guarded(lambda: _command(args), args.debug)


def _guarded(command, debug: bool) -> int:
    """Run ``command``; an error becomes one line on stderr and an exit code
    (:data:`EXIT_CODES`), with its traceback only if ``debug``."""
    import fdem

    try:
        return command()
    except KeyboardInterrupt:
        if debug:
            raise
        print("interrupted; what was finished is kept (run the same command to resume)",
              file=sys.stderr)
        return 130
    except Exception as error:
        if debug:
            raise
        bad_input = isinstance(error, _BAD_INPUT) and not isinstance(error,
                                                                     fdem.InstabilityError)
        text = " ".join(str(error).split()) or type(error).__name__
        if isinstance(error, OSError) and error.filename is not None:
            text = f"{error.filename}: {error.strerror or text}"
        ours = isinstance(error, fdem.FdemError | shapes.ShapesError | RuntimeError)
        internal = "" if bad_input or ours else (
            f"internal error ({type(error).__name__}; --debug shows the traceback): ")
        print(f"error: {internal}{text}", file=sys.stderr)
        return 2 if bad_input else 1


def _command(args) -> int:
    """Run the parsed subcommand; its exit code."""
    progress = not getattr(args, "no_progress", False)
    if args.command == "demo":
        from .demo import crush_libraries, summarise

        if not (math.isfinite(args.mesh_size) and args.mesh_size > 0.0):
            # before three libraries are generated for nothing
            raise shapes.InvalidInputError(f"--mesh-size {args.mesh_size:g}: a mesh size is "
                                           "a positive length in metres")
        groups = [g for g in TABLE2_GROUPS if g.name in DEMO_GROUPS]
        libs = write_libraries(args.out, groups, n=args.n, progress=progress)
        commands.library_summary(libs, args.out)
        summarise(args.out, crush_libraries(args.out, libs, mesh_size=args.mesh_size,
                                            progress=progress))
    elif args.command == "table2" and args.libraries_only:
        out = args.out or Path("table2-libraries")
        libs = write_libraries(out, shapes.table2_groups(args.design, args.reading), n=args.n,
                               tolerance=args.tolerance, progress=progress,
                               reading=args.reading)
        commands.library_summary(libs, out)
    elif args.command == "table2":
        from .sweep import table2_sweep

        sweep = table2_sweep(n=args.n, mesh_size=args.mesh_size, tolerance=args.tolerance,
                             design=args.design, reading=args.reading)
        return commands.run_sweep_table(sweep, args.out or Path("table2-output"), args)
    elif args.command == "sweep":
        from .sweep import load_sweep

        return commands.run_sweep_table(load_sweep(args.file),
                                        args.out or Path(f"{args.file.stem}-output"), args)
    elif args.command == "crush":
        return commands.crush(args, progress)
    elif args.command == "weibull":
        commands.weibull(args)
    elif args.command == "report":
        commands.report(args)
    elif args.command == "breakage":
        from .breakage import export

        for kind, path in export(args.results, args.out, args.classes,
                                 args.diagonal).items():
            print(f"{kind}: {path}")
    elif args.command == "library":
        lib = shapes.generate_library(args.EI, args.Rd, args.Rg, args.n,
                                      tolerance=args.tolerance, seed=args.seed,
                                      area=args.area, progress=progress,
                                      reading=args.reading)
        lib.save(args.out)
        if args.figure:
            shapes.plot_library(lib).savefig(args.figure, dpi=120)
        commands.library_summary({f"EI={args.EI:g} Rd={args.Rd:g} Rg={args.Rg:g}": lib},
                                 args.out)
    return 0
