"""The size effect on strength and specific fracture energy: the disc and one Table 2
group crushed at several sizes on one element size, under both penalties.

``python -m studies size-effect --out docs/validation/size_effect [--group Rd=0.7] [--particles 20]
[--sizes 10 25 50 100] [--workers 2]`` crushes the disc and the first ``--particles``
particles of the group's library (its Table 2 seed, the package's default design and
roughness reading unless ``--design`` / ``--reading`` say otherwise), each scaled to the
area-equivalent diameter of every size (mm), at the Table 2 settings (``fdem.SANDSTONE``,
the package defaults, the default stop: the first major peak is all a strength needs) on
the fixed element size :data:`MESH_SIZE`, under each penalty of :data:`PENALTIES`:

- ``"table"``: Table 1's kn, part of its calibrated set (the cohesive springs soften the
  particle by an amount that depends on h, not on d);
- ``"alpha50"``: the mesh-objective ``kn = 50 E / h`` (``cohesive_factor=50``), which
  keeps 97 % of the intact stiffness at a time step 5.7-7 times smaller
  (``docs/validation/measurements.md``).

One JSON record per case in ``OUT/cases`` (an interrupted study resumes), cheapest cases
first so that a partial study holds whole small sizes; then ``OUT/size_effect.csv``,
``OUT/size_effect.md`` and ``OUT/size_effect.png``.

Per case: the crushing strength (eq 26 in 2D, ``0.9 F' / d``), the specific fracture
energy (platen work per unit mass to the first major peak, J/kg, Tavares' definition;
:func:`fdem.post.breakage.measures_of`), steps, time step, wall time.

The report fits, per particle set and penalty: the log-log exponent of strength on size,
its apparent 2D Weibull modulus (``-2 / exponent``) and Bazant's size-effect law
(:func:`studies.breakage.size_effect_fit`); Tavares' size law of the median specific
fracture energy (:func:`studies.breakage.tavares_size_fit`, three sizes at least). The
cohesive length ``l_ch = E G_Ic / tn0^2`` of Table 1 is 36 mm, of the particles' size: a
deterministic size effect (a fracture process zone that a small particle cannot hold) is
expected, and the apparent modulus must not be read as flaw statistics.
"""

from __future__ import annotations

import argparse
import csv
import logging
import math
import time
from pathlib import Path

import numpy as np

import fdem
import shapes
from shapes.polygon import scaled_to_diameter
from shapes.table2 import DESIGN, table2_groups

from .breakage import size_effect_fit, tavares_size_fit
from .cases import read_cases, run_cases
from .libraries import write_libraries
from .report import bootstrap_interval

log = logging.getLogger(__name__)

#: Area-equivalent diameters of the particles (mm).
SIZES = (10.0, 25.0, 50.0, 100.0)
#: The fixed element size (m).
MESH_SIZE = 1e-3
#: The penalties: name -> ``cohesive_factor`` of :func:`fdem.compression_scene` (None:
#: Table 1's kn).
PENALTIES = {"table": None, "alpha50": 50.0}
#: The group and the number of its particles crushed by default.
GROUP = "Rd=0.7"
PARTICLES = 20
#: Vertices of the disc.
DISC_VERTICES = 1024
#: Relative cost of a case: triangles x steps grow as d^3 (steps as d at one strain and
#: one time step); the mesh-objective step is about six times smaller.
_COST = {"table": 1.0, "alpha50": 6.0}


def case_name(particle: str, size: float, penalty: str) -> str:
    """The record name of a case: ``<particle>@<size>mm_<penalty>``."""
    return f"{particle.replace('/', '_')}@{size:g}mm_{penalty}"


def particles(group: str = GROUP, n: int = PARTICLES, design: str = DESIGN,
              reading: str = shapes.ROUGHNESS_READING, folder=None) -> dict:
    """``{name: contour}``: the disc and the first ``n`` particles of the Table 2 group
    ``group`` of ``design`` under ``reading`` (its library written to ``folder``)."""
    chosen = [g for g in table2_groups(design, reading) if g.name == group]
    if not chosen:
        names = ", ".join(g.name for g in table2_groups(design, reading))
        raise fdem.InvalidInputError(f"group {group!r} is not a Table 2 group; allowed: {names}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise fdem.InvalidInputError(f"n must be an integer >= 0 (particles), got {n!r}")
    out = {"disc": shapes.disc(0.05, DISC_VERTICES)}
    if n:
        library = write_libraries(folder or Path("."), chosen, n=n, figures=False,
                                  reading=reading)[group]
        out.update({f"{group}/{i:02d}": np.asarray(c) for i, c in
                    enumerate(library.contours[:n])})
    return out


def cases(contours: dict, sizes=SIZES, penalties=tuple(PENALTIES)) -> list:
    """``(name, item)`` of every case, cheapest first (:data:`_COST` x d^3)."""
    for size in sizes:
        if not (isinstance(size, int | float) and math.isfinite(size) and size > 0):
            raise fdem.InvalidInputError(f"sizes must be diameters in mm (> 0), got {size!r}")
    for penalty in penalties:
        if penalty not in PENALTIES:
            raise fdem.InvalidInputError(f"penalty {penalty!r}: allowed {', '.join(PENALTIES)}")
    items = [(case_name(p, s, k), (p, s, k, c)) for k in penalties for s in sizes
             for p, c in contours.items()]
    return sorted(items, key=lambda item: _COST[item[1][2]] * item[1][1] ** 3)


def run_case(item) -> dict:
    """Crush one case ``(particle, size in mm, penalty, contour)``; never raises a run's
    error (it is the case's outcome)."""
    particle, size, penalty, contour = item
    start = time.perf_counter()
    row = {"particle": particle, "set": particle.split("/")[0], "size_mm": size,
           "penalty": penalty}
    try:
        scene = fdem.compression_scene(scaled_to_diameter(contour, size * 1e-3),
                                       mesh_size=MESH_SIZE, material=fdem.SANDSTONE,
                                       cohesive_factor=PENALTIES[penalty])
        result = fdem.run(scene)
        energy = fdem.post.breakage.measures_of(result)["specific_fracture_energy"]
        row.update(crushing_strength=result.crushing_strength,
                   brazilian_strength=result.brazilian_strength,
                   peak_force=result.peak_force, peak_is_fracture=result.peak_is_fracture,
                   specific_fracture_energy=energy, steps=result.steps, dt=result.dt,
                   n_triangles=scene.n_triangles, wall_time=result.wall_time,
                   energy_balance_error=result.energy_balance_error,
                   stop_reason=result.stop_reason)
    except fdem.errors.FdemError as error:
        row["error"] = f"{type(error).__name__}: {error}"
    row["case_time"] = time.perf_counter() - start
    return row


COLUMNS = ("particle", "set", "size_mm", "penalty", "crushing_strength",
           "brazilian_strength", "peak_force",
           "peak_is_fracture", "specific_fracture_energy", "steps", "dt", "n_triangles",
           "wall_time", "energy_balance_error", "stop_reason", "error")


def write_table(rows, path) -> Path:
    """The records as CSV, ``COLUMNS`` in order."""
    path = Path(path)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for row in sorted(rows, key=lambda r: (r["penalty"], r["set"], r["size_mm"],
                                               r["particle"])):
            writer.writerow({k: row.get(k, "") for k in COLUMNS})
    return path


def summary(rows) -> list[dict]:
    """Per particle set, penalty and size: the strengths and specific fracture energies
    of the fracture peaks, their means and 90 % bootstrap intervals, the median energy
    and the cost."""
    keys = sorted({(r["set"], r["penalty"], r["size_mm"]) for r in rows})
    out = []
    for name, penalty, size in keys:
        chosen = [r for r in rows
                  if (r["set"], r["penalty"], r["size_mm"]) == (name, penalty, size)]
        used = [r for r in chosen if not r.get("error") and r.get("peak_is_fracture")]
        s = np.array([r["crushing_strength"] for r in used], dtype=float)
        e = np.array([r["specific_fracture_energy"] for r in used], dtype=float)
        e = e[np.isfinite(e)]
        out.append({
            "set": name, "penalty": penalty, "size_mm": size, "cases": len(chosen),
            "used": len(used), "errors": sum(1 for r in chosen if r.get("error")),
            "strength": float(s.mean()) if len(s) else math.nan,
            "strength_interval": (bootstrap_interval(s) if len(s) > 1
                                  else (math.nan, math.nan)),
            "energy": float(e.mean()) if len(e) else math.nan,
            "energy_median": float(np.median(e)) if len(e) else math.nan,
            "steps": sum(int(r.get("steps") or 0) for r in chosen),
            "wall_time": sum(float(r.get("wall_time") or 0.0) for r in chosen),
        })
    return out


def fits(table: list[dict]) -> list[dict]:
    """The size-effect fits per particle set and penalty, from :func:`summary`."""
    out = []
    for name, penalty in sorted({(t["set"], t["penalty"]) for t in table}):
        chosen = [t for t in table if (t["set"], t["penalty"]) == (name, penalty)
                  and math.isfinite(t["strength"])]
        row = {"set": name, "penalty": penalty, "sizes": len(chosen)}
        if len(chosen) >= 2:
            d = np.array([t["size_mm"] for t in chosen]) * 1e-3
            fit = size_effect_fit(d, [t["strength"] for t in chosen])
            row.update(exponent=fit.exponent, apparent_m=fit.apparent_m,
                       bazant_strength=fit.bazant_strength, bazant_d0=fit.bazant_d0)
        energies = [t for t in chosen if math.isfinite(t["energy_median"])]
        if len(energies) >= 3:
            try:
                e_inf, d0, phi = tavares_size_fit([t["size_mm"] * 1e-3 for t in energies],
                                                  [t["energy_median"] for t in energies])
                row.update(tavares_e_inf=e_inf, tavares_d0=d0, tavares_phi=phi)
            except (RuntimeError, fdem.InvalidInputError) as error:  # no least-squares fit
                row["tavares_error"] = str(error)
        out.append(row)
    return out


def _number(value, scale=1.0, digits=3) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value * scale:.{digits}g}"


def markdown(rows) -> str:
    """``size_effect.md`` from the records ``rows``."""
    table = summary(rows)
    law = fdem.SANDSTONE
    l_ch = law.solid.E * law.cohesive.GIc / law.cohesive.tn0**2
    lines = ["# Size effect: strength and specific fracture energy against size", "",
             "Written by `python -m studies size-effect` (module docstring: the cases, the "
             f"settings, the fits). Element size {MESH_SIZE * 1e3:g} mm at every size; the "
             f"cohesive length E G_Ic / tn0^2 of Table 1 is {l_ch * 1e3:.0f} mm.", "",
             "| set | penalty | d (mm) | used / cases | strength MPa [90 %] | specific "
             "fracture energy J/kg (mean, median) | steps | CPU time (min) |",
             "|---|---|---|---|---|---|---|---|"]
    for t in table:
        low, high = t["strength_interval"]
        lines.append(
            f"| {t['set']} | {t['penalty']} | {t['size_mm']:g} | {t['used']} / {t['cases']}"
            f" | {_number(t['strength'], 1e-6)} [{_number(low, 1e-6)}, {_number(high, 1e-6)}]"
            f" | {_number(t['energy'])}, {_number(t['energy_median'])} | {t['steps']:,} | "
            f"{t['wall_time'] / 60:.1f} |")
    lines += ["", "## Fits", "",
              "| set | penalty | sizes | exponent of strength on d | apparent m (-2 / "
              "exponent) | Bazant B f_t (MPa) | Bazant d0 (mm) | Tavares E_inf (J/kg) | "
              "Tavares d0 (mm) | Tavares phi |", "|---|---|---|---|---|---|---|---|---|---|"]
    for f in fits(table):
        lines.append(
            f"| {f['set']} | {f['penalty']} | {f['sizes']} | {_number(f.get('exponent'))} | "
            f"{_number(f.get('apparent_m'))} | {_number(f.get('bazant_strength'), 1e-6)} | "
            f"{_number(f.get('bazant_d0'), 1e3)} | {_number(f.get('tavares_e_inf'))} | "
            f"{_number(f.get('tavares_d0'), 1e3)} | {_number(f.get('tavares_phi'))} |")
    errors = [r for r in rows if r.get("error")]
    lines += ["", f"Cases with an error: {len(errors)}"
              + "".join(f"; {case_name(r['particle'], r['size_mm'], r['penalty'])}: "
                        f"{r['error']}" for r in errors) + ".", ""]
    return "\n".join(lines)


def plot(rows, path) -> Path:
    """Strength and specific fracture energy against size, per set and penalty."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = summary(rows)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for name, penalty in sorted({(t["set"], t["penalty"]) for t in table}):
        chosen = [t for t in table if (t["set"], t["penalty"]) == (name, penalty)]
        d = [t["size_mm"] for t in chosen]
        style = "-o" if penalty == "table" else "--s"
        axes[0].plot(d, [t["strength"] * 1e-6 for t in chosen], style, label=f"{name}, {penalty}")
        axes[1].plot(d, [t["energy_median"] for t in chosen], style, label=f"{name}, {penalty}")
    for ax, label in zip(axes, ("crushing strength (MPa)",
                                "median specific fracture energy (J/kg)"), strict=True):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("area-equivalent diameter (mm)")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def run(out, group: str = GROUP, n: int = PARTICLES, sizes=SIZES, penalties=tuple(PENALTIES),
        design: str = DESIGN, reading: str = shapes.ROUGHNESS_READING, workers: int = 2) -> list:
    """Run (or resume) the study into ``out`` and write its table, report and figure;
    return the records."""
    out = Path(out)
    contours = particles(group, n, design, reading, out / "libraries")
    chosen = cases(contours, sizes, penalties)
    run_cases(out / "cases", chosen, run_case, workers, "size effect")
    rows = read_cases(out / "cases", [name for name, _ in chosen])
    write_table(rows, out / "size_effect.csv")
    (out / "size_effect.md").write_text(markdown(rows))
    plot(rows, out / "size_effect.png")
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies size-effect", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="folder of the study")
    p.add_argument("--group", default=GROUP, help="Table 2 group (default %(default)s)")
    p.add_argument("--particles", type=int, default=PARTICLES,
                   help="particles of the group (default %(default)s; 0: the disc only)")
    p.add_argument("--sizes", type=float, nargs="+", default=list(SIZES),
                   help="area-equivalent diameters, mm (default %(default)s)")
    p.add_argument("--penalties", nargs="+", default=list(PENALTIES), choices=list(PENALTIES))
    p.add_argument("--design", default=DESIGN, help="Table 2 design (default %(default)s)")
    p.add_argument("--reading", default=shapes.ROUGHNESS_READING,
                   help="roughness reading (default %(default)s)")
    p.add_argument("--workers", type=int, default=2, help="processes (0: in this one)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    try:
        rows = run(args.out, args.group, args.particles, tuple(args.sizes),
                   tuple(args.penalties), args.design, args.reading, args.workers)
    except fdem.InvalidInputError as error:
        p.exit(2, f"error: {error}\n")
    print((args.out / "size_effect.md").read_text())
    return 1 if any(r.get("error") for r in rows) else 0


if __name__ == "__main__":
    raise SystemExit(main())
