"""The crushing-phase family's report: ``crushing.csv``, ``table.md``, ``cost.md``,
``band.md``, the figures, and the command line (``python -m studies crushing-phase``)."""

from __future__ import annotations

import argparse
import csv
import logging
import math
from pathlib import Path

import numpy as np

from ...cases import run_cases
from .family import (
    OVERLAP_LIMIT,
    REPORT_STRAINS,
    REPRODUCTION,
    SPEEDS,
    STRAIN,
    band_cases,
    band_rows,
    case_rows,
    case_task,
    cases,
    family_rows,
    particle_names,
    shared_with,
)

log = logging.getLogger(__name__)

__all__ = ["COLUMNS", "HEADERS", "TABLE2_CASES", "WORKERS", "band_summary", "cost_summary", "main",
           "markdown", "passing", "plot_curves", "plot_sizes", "run_family",
           "write_table"]


def run_family(out, reduced: bool = False, workers: int = 2, names=None,
               speeds=SPEEDS, band: int = 0) -> list[dict]:
    """Run (or resume) the family into ``out``; return its rows. With ``band`` > 0, run
    instead the band of :func:`band_cases` (``names`` default the disc and the
    reproduction, each speed of ``speeds``) on ``band`` perturbed meshes, and write
    ``band.md`` from every band case in ``out`` (:func:`band_rows`)."""
    out = Path(out)
    folder = out / "cases"
    diameter = 0.01 if reduced else 0.05
    if band:
        chosen = [c for speed in speeds for c in band_cases(
            names or ("disc", REPRODUCTION), speed, band)]
    else:
        wanted = None if names is None else {shared_with(name) for name in names}
        chosen = [c for c in cases(speeds) if wanted is None or c.particle in wanted]
    # the slowest first, so that the last ones do not leave a worker idle
    order = sorted(chosen, key=lambda c: c.speed)
    run_cases(folder, [(c.name, (c, diameter)) for c in order], case_task, workers,
              "crushing phase")
    rows = case_rows(folder, chosen)
    if band:
        (out / "band.md").write_text(band_summary(band_rows(out)))
    else:
        write_table(family_rows(out), out)
    return rows


COLUMNS = ("case", "same_as", "outcome", "energy_error", "steps", "wall_time", "steps_10",
           "wall_10", "peak_force", "n_fragments_2", "n_fragments_5", "n_fragments_10",
           "n_fragments_15", "median_diameter_15", "n_pieces", "deepest_overlap_h",
           "platen_overlap_h", "fragment_overlap_h", "failed_overlap_h", "n_ejected",
           "dt_start", "dt_end", "dt_limiting_end", "created_fraction")

HEADERS = {"case": "case", "same_as": "run as", "outcome": "outcome",
           "energy_error": "energy error",
           "steps": "steps", "wall_time": "run (s)", "steps_10": "steps to 10 %",
           "wall_10": "run to 10 % (s)", "peak_force": "F' (kN/m)",
           "n_fragments_2": "N_f 2 %", "n_fragments_5": "N_f 5 %",
           "n_fragments_10": "N_f 10 %", "n_fragments_15": "N_f 15 %",
           "median_diameter_15": "median d 15 % (mm)", "n_pieces": "pieces",
           "deepest_overlap_h": "deepest overlap / h", "platen_overlap_h": "platen / h",
           "fragment_overlap_h": "fragment / h", "failed_overlap_h": "failed faces / h",
           "n_ejected": "ejected", "dt_start": "dt start (s)", "dt_end": "dt end (s)",
           "dt_limiting_end": "dt limited by", "created_fraction": "created / W"}


def _cell(column: str, value) -> str:
    if value is None or value == "":
        return ""
    if column == "peak_force":
        return f"{value * 1e-3:.1f}"
    if column == "median_diameter_15":
        return f"{value * 1e3:.2f}"
    if column in ("energy_error", "created_fraction"):
        return f"{value:.2e}"
    if column in ("dt_start", "dt_end"):
        return f"{value:.3e}"
    if column in ("wall_time", "wall_10"):
        return f"{value:.0f}"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def markdown(rows: list[dict]) -> str:
    lines = ["| " + " | ".join(HEADERS[c] for c in COLUMNS) + " |",
             "|" + "---|" * len(COLUMNS)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(c, row.get(c)).replace("|", "/")
                                       for c in COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def _listed(key: str) -> bool:
    """A record's field that holds a list (the curves, the piece areas), not a cell."""
    return key == "curve" or key.startswith("piece_areas_")


def write_table(rows: list[dict], out) -> Path:
    """``crushing.csv`` (every field but the curves and piece areas, full precision),
    ``table.md`` and ``cost.md`` (:func:`cost_summary`) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fields = sorted({key for row in rows for key in row if not _listed(key)})
    with open(out / "crushing.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()
                             if not _listed(k)})
    (out / "table.md").write_text(markdown(rows))
    (out / "cost.md").write_text(cost_summary(rows))
    return out


#: Particles of Table 2 (9 groups of 20) and the processes this machine runs them on, for
#: the cost's projection.
TABLE2_CASES = 180
WORKERS = 2


def _spread(rows: list[dict], key: str, fmt, mean: bool = False) -> str:
    """``min-max`` of ``key`` over ``rows`` (``mean (min-max)`` with ``mean``)."""
    values = [r[key] for r in rows if r.get(key) is not None]
    if not values:
        return ""
    text = f"{fmt(min(values))}-{fmt(max(values))}"
    return f"{fmt(np.mean(values))} ({text})" if mean else text


def cost_summary(rows: list[dict]) -> str:
    """Per post-peak speed, over the distinct runs of ``rows`` (a shared particle's row
    counted once): runs and completed runs, energy error range, deepest overlap range and
    the runs above :data:`OVERLAP_LIMIT`, steps and wall time to :data:`COST_STRAIN`
    (mean and range), and the time of Table 2's :data:`TABLE2_CASES` particles to that
    strain on :data:`WORKERS` processes at the mean wall time (a Markdown table)."""
    lines = ["| post-peak speed (m/s) | runs | completed | energy error | deepest overlap / h "
             "| over 5 % h | steps to 10 % (mean, range) | wall to 10 % (mean, range) "
             "| Table 2 to 10 % |", "|" + "---|" * 9]
    distinct = [r for r in rows if not r.get("same_as")]
    for speed in sorted({r["speed"] for r in distinct}, reverse=True):
        runs = [r for r in distinct if r["speed"] == speed]
        done = [r for r in runs if r.get("passed")]
        walls = [r["wall_10"] for r in done if r.get("wall_10") is not None]
        hours = (TABLE2_CASES * np.mean(walls) / WORKERS / 3600) if walls else None
        over = sum(1 for r in done if not r["deepest_overlap_h"] < OVERLAP_LIMIT)
        lines.append(
            f"| {speed:g} | {len(runs)} | {len(done)} | "
            f"{_spread(done, 'energy_error', lambda v: f'{100 * v:.3f} %')} | "
            f"{_spread(done, 'deepest_overlap_h', lambda v: f'{v:.3f}')} | {over} | "
            f"{_spread(done, 'steps_10', lambda v: f'{v:,.0f}', mean=True)} | "
            f"{_spread(done, 'wall_10', lambda v: f'{v:.0f} s', mean=True)} | "
            + (f"{hours:.1f} h |" if hours is not None else " |"))
    return "\n".join(lines) + "\n"


def band_summary(rows: list[dict]) -> str:
    """Mean and standard deviation (n - 1) of N_f at each reported strain and of the
    median fragment diameter at the last, per particle and speed, over the band's
    meshes (a Markdown table): a lever is kept only if its N_f and median diameter lie
    within mean +- 2 sd."""
    keys = [f"n_fragments_{100 * s:g}" for s in REPORT_STRAINS]
    last = f"median_diameter_{100 * REPORT_STRAINS[-1]:g}"
    lines = ["| particle | speed (m/s) | meshes | " + " | ".join(
        f"N_f {100 * s:g} %" for s in REPORT_STRAINS) + f" | median d {100 * REPORT_STRAINS[-1]:g}"
        " % (mm) |", "|" + "---|" * (4 + len(keys))]
    groups: dict = {}
    for row in rows:
        if row.get("passed"):
            groups.setdefault((row["particle"], row["speed"]), []).append(row)
    for (particle, speed), members in groups.items():
        cells = []
        for key in keys + [last]:
            values = np.array([m[key] for m in members if m.get(key) is not None], float)
            scale = 1e3 if key == last else 1.0
            if values.size > 1:
                cells.append(f"{scale * values.mean():.2f} +- {scale * values.std(ddof=1):.2f}")
            else:
                cells.append("")
        lines.append(f"| {particle} | {speed:g} | {len(members)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_curves(rows: list[dict], path, particles=None):
    """N_f and the mean platen force against platen strain, a line per case (the cases
    of ``particles``, default all), written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = [r for r in rows if "curve" in r and (particles is None
                                                    or r["particle"] in particles)]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for r in chosen:
        c = r["curve"]
        strain = 100 * np.asarray(c["strain"])
        label = f"{r['particle']}, {r['speed']:g} m/s after the peak"
        line, = bottom.plot(strain, c["n_fragments"], label=label)
        top.plot(strain, 1e-3 * np.asarray(c["force"]), color=line.get_color())
    top.set_ylabel("mean platen force (kN/m)")
    bottom.set_ylabel("fragments N_f (>= 0.1 % of the area)")
    bottom.set_xlabel("platen strain (%)")
    bottom.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def passing(areas) -> tuple[np.ndarray, np.ndarray]:
    """The size distribution of pieces of ``areas``: area-equivalent diameters ascending
    and the area (mass) fraction of the pieces no larger than each, every piece counted."""
    areas = np.sort(np.asarray(areas, dtype=np.float64))
    return np.sqrt(4.0 * areas / math.pi), np.cumsum(areas) / areas.sum()


def plot_sizes(rows: list[dict], path, strain: float = STRAIN):
    """The fragment size distributions (area fraction passing against the area-equivalent
    diameter) at ``strain``, a line per distinct run whose record holds its piece areas,
    coloured by post-peak speed, written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    key = f"piece_areas_{100 * strain:g}"
    chosen = [r for r in rows if r.get(key) and not r.get("same_as")]
    speeds = sorted({r["speed"] for r in chosen})
    colours = dict(zip(speeds, plt.rcParams["axes.prop_cycle"].by_key()["color"],
                       strict=False))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for speed in speeds:
        runs = [r for r in chosen if r["speed"] == speed]
        for i, r in enumerate(runs):
            size, fraction = passing(r[key])
            ax.step(1e3 * size, fraction, where="post", color=colours[speed], lw=0.8,
                    alpha=0.7, label=(f"{speed:g} m/s after the peak ({len(runs)} runs)"
                                      if i == 0 else None))
    ax.set_xscale("log")
    ax.set_xlabel("area-equivalent diameter (mm)")
    ax.set_ylabel(f"area fraction passing at {100 * strain:g} % strain")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    from . import __doc__ as description

    p = argparse.ArgumentParser(prog="python -m studies crushing-phase", description=description,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="folder of the cases and tables")
    p.add_argument("--reduced", action="store_true", help="10 mm particles (the tests' size)")
    p.add_argument("--workers", type=int, default=2, help="processes (0: in this one)")
    p.add_argument("--particles", nargs="+", metavar="NAME", choices=particle_names(),
                   help="particles to run (default all)")
    p.add_argument("--speeds", nargs="+", type=float, default=list(SPEEDS),
                   help="post-peak platen speeds, m/s (default %(default)s)")
    p.add_argument("--band", type=int, default=0, metavar="N",
                   help="run the particles (default the disc and the reproduction) on N "
                        "perturbed meshes instead: the band a lever is held to")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    rows = run_family(args.out, args.reduced, args.workers, args.particles, tuple(args.speeds),
                      args.band)
    if args.band:
        print((args.out / "band.md").read_text())  # run_family wrote it from every band case
    else:
        family = family_rows(args.out)
        plot_curves(family, args.out / "fragments_strain.png", ("disc", REPRODUCTION))
        plot_sizes(family, args.out / "fragment_sizes.png")
    print(markdown(rows))
    failed = [row["case"] for row in rows if not row["passed"]]
    print(f"{len(rows) - len(failed)} of {len(rows)} cases passed"
          + (f"; failed: {failed}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
