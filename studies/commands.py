"""What the commands of :mod:`studies.cli` do once their arguments are parsed: run a sweep
and print its groups, the Weibull fits, the report, one crushing test, a library's
summary."""

from __future__ import annotations

from pathlib import Path

import shapes

__all__ = ["crush", "disc_reference", "library_summary", "load_contour", "report",
           "run_sweep_table", "weibull"]


def run_sweep_table(sweep, out: Path, args) -> int:
    """Run a sweep and print its table per group; 1 if some case failed, else 0."""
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
    return 1 if done.failed else 0


def weibull(args) -> None:
    import numpy as np

    import fdem

    from .sweep import read_table
    from .weibull import fit_mle, fit_rank_regression

    if not 0.0 < args.confidence < 1.0:
        raise fdem.InvalidInputError(f"--confidence {args.confidence:g}: it must lie in "
                                     "(0, 1)")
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


def report(args) -> None:
    from .report import write_report

    disc = None
    if args.disc:
        disc = disc_reference(args.table)
    path = write_report(args.table, args.out, disc_strength=disc, title=args.title)
    print(f"written {path}")


def disc_reference(table: Path) -> float:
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


def load_contour(path: Path):
    import numpy as np

    import fdem

    if path.suffix == ".npz":
        raise fdem.InvalidInputError(f"{path}: a .npz is read as a library: use --library "
                                     f"{path}")
    if not path.is_file():
        raise fdem.DamagedFileError(f"{path} does not exist: expected a contour file (.npy or "
                                    "text, (n, 2) x y in metres)")
    try:
        contour = (np.load(path, allow_pickle=False) if path.suffix == ".npy"
                   else np.loadtxt(path, delimiter="," if "," in path.read_text() else None))
    except (OSError, ValueError, EOFError) as error:
        raise fdem.DamagedFileError(f"cannot read the contour file {path}: {error}") from None
    if contour.ndim != 2 or contour.shape[1] != 2:
        raise fdem.InvalidInputError(f"{path}: a contour is (n, 2) x y in metres, got shape "
                                     f"{contour.shape}")
    return contour


def crush(args, progress: bool) -> int:
    import fdem

    from .sweep import MEASURE_UNITS, measures

    if args.library is not None:
        library = shapes.load_library(args.library)
        if not 0 <= args.index < len(library):
            raise fdem.InvalidInputError(f"--index {args.index}: {args.library} holds "
                                         f"particles 0 to {len(library) - 1}")
        contour = library.contours[args.index]
    else:
        contour = load_contour(args.contour)
    options = {"mesh_size": args.mesh_size, "platens": fdem.Platens(friction=args.friction)}
    if args.speed is not None:
        options["loading"] = fdem.Loading(speed=args.speed)
    if args.damping is not None:
        options["damping"] = fdem.Damping(ratio=args.damping)
    if args.strain is not None:
        options["stop"] = fdem.Stop(strain=args.strain)
    result = fdem.crush(contour, progress=progress, **options)
    path = result.save(args.out)
    print(f"{'measure':<26} {'value':>12}  unit")
    for name, value in measures(result).items():
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        print(f"{name:<26} {shown:>12}  {MEASURE_UNITS.get(name, '')}")
    print(f"written to {path}")
    return 0


def library_summary(libraries: dict, out) -> None:
    print(f"{'group':<12} {'n':>3} {'accept':>7} {'EI':>13} {'Rd':>13} {'Rg':>15} {'F_D':>13}")
    for name, lib in libraries.items():
        m, s = lib.measured.mean(axis=0), lib.measured.std(axis=0)
        fd = lib.fractal_dimension
        print(f"{name:<12} {len(lib):>3} {lib.overall_acceptance_rate:>7.2f} "
              f"{m[0]:.3f}+-{s[0]:.3f} {m[1]:.3f}+-{s[1]:.3f} {m[2]:.4f}+-{s[2]:.4f} "
              f"{fd.mean():.3f}+-{fd.std():.3f}")
    print(f"written to {out}")
