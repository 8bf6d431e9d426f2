"""The Table 2 designs: where the smooth baseline comes from, and what each design's
particles look like: ``python -m studies designs [--out docs/validation/table2]``.

1. **The smallest baseline Rg.** For each roughness reading and each candidate of
   :data:`RG_CANDIDATES`, smallest first: the six groups that do not vary Rg (EI=0.6,
   EI=0.75, EI=0.9, Rd=0.5, Rd=0.7, Rd=0.9, each with its own seed) at that baseline Rg,
   a library of :data:`N` particles each within eq 25's tolerance :data:`TOLERANCE`. The
   smallest candidate every group reaches is the ``"smooth"`` design's baseline under
   that reading (:data:`shapes.DESIGNS`); the study fails if the declared one differs.
   A group that does not reach a candidate stops at the first particle not found within
   the generator's ``max_attempts``.
2. **Examples.** Four particles of each of the nine groups, per design and reading (the
   paper's figure 8): ``designs_<design>_<reading>.png``.

Writes ``designs.md`` and ``designs.csv`` (every group and candidate tried).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

from matplotlib.figure import Figure

import shapes
from shapes.table2 import DESIGNS, table2_groups

#: Baseline Rg candidates, smallest first.
RG_CANDIDATES = (5e-5, 1e-4, 2e-4, 3e-4, 5e-4, 1e-3)
#: Particles per library (as many as a Table 2 group) and their tolerance (eq 25).
N = 20
TOLERANCE = 0.05
#: Particles per group in the example figures.
EXAMPLES = 4


def baseline_groups(rg: float, reading: str) -> list[shapes.TargetGroup]:
    """The six groups that do not vary Rg, at baseline ``rg`` (names and seeds of Table
    2's)."""
    groups = []
    for g in table2_groups("middle", reading):
        if not g.name.startswith("Rg="):
            groups.append(shapes.TargetGroup(g.name, g.EI, g.Rd, rg, g.seed))
    return groups


def try_candidate(group: shapes.TargetGroup, reading: str, n: int = N) -> dict:
    """Generate the group's library; its outcome, acceptance and time."""
    start = time.perf_counter()
    row = {"reading": reading, "group": group.name, "EI": group.EI, "Rd": group.Rd,
           "Rg": group.Rg, "n": n}
    try:
        lib = shapes.generate_library(group.EI, group.Rd, group.Rg, n, tolerance=TOLERANCE,
                                      seed=group.seed, reading=reading)
    except shapes.ShapesError as error:
        row.update(reached=False, acceptance=math.nan, why=str(error).splitlines()[0])
    else:
        row.update(reached=True, acceptance=lib.overall_acceptance_rate, why="")
    row["seconds"] = time.perf_counter() - start
    return row


def smallest_rg(reading: str, candidates=RG_CANDIDATES, n: int = N, rows=None) -> float:
    """The smallest candidate every baseline group reaches under ``reading`` (nan if
    none); every attempt is appended to ``rows``."""
    for rg in candidates:
        reached = True
        for group in baseline_groups(rg, reading):
            row = try_candidate(group, reading, n)
            if rows is not None:
                rows.append(row)
            if not row["reached"]:
                reached = False
                break
        if reached:
            return rg
    return math.nan


def example_figure(design: str, reading: str, path: Path, n: int = EXAMPLES) -> Path:
    """Four particles of each of the nine groups of ``design`` under ``reading``, one row
    per group, on one scale (mm)."""
    groups = table2_groups(design, reading)
    fig = Figure(figsize=(1.6 * n, 1.6 * len(groups) + 0.5))
    axes = fig.subplots(len(groups), n, squeeze=False)
    libraries = [shapes.generate_library(g.EI, g.Rd, g.Rg, n, tolerance=TOLERANCE,
                                         seed=g.seed, reading=reading) for g in groups]
    half = 1.05e3 * max(float(abs(lib.contours).max()) for lib in libraries)
    for row, (group, lib) in zip(axes, zip(groups, libraries, strict=True), strict=True):
        for k, ax in enumerate(row):
            c = 1e3 * lib.contours[k]
            ax.fill(c[:, 0], c[:, 1], color="0.75", edgecolor="k", linewidth=0.5)
            ax.set_xlim(-half, half)
            ax.set_ylim(-half, half)
            ax.set_aspect("equal")
            ax.set_axis_off()
            if k == 0:
                ax.set_title(f"{group.name}: EI {group.EI:g}, Rd {group.Rd:g}, "
                             f"Rg {group.Rg:g}", fontsize=7, loc="left")
    fig.suptitle(f"design {design}, {reading} reading: {n} particles per group "
                 f"(tolerance {TOLERANCE:g}), one scale, {2 * half:.0f} mm across",
                 fontsize=8)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    return path


def read_rows(path: Path) -> list[dict]:
    """The rows of a ``designs.csv``, typed."""
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    for r in rows:
        for key in ("EI", "Rd", "Rg", "acceptance", "seconds"):
            r[key] = float(r[key])
        r["n"] = int(r["n"])
        r["reached"] = r["reached"] == "True"
    return rows


def _smallest_reached(rows, reading: str) -> float:
    """The smallest Rg at which every baseline group of ``reading`` was reached."""
    groups = {g.name for g in baseline_groups(1e-4, reading)}
    for rg in sorted({r["Rg"] for r in rows if r["reading"] == reading}):
        reached = {r["group"] for r in rows
                   if r["reading"] == reading and r["Rg"] == rg and r["reached"]}
        if reached == groups:
            return rg
    return math.nan


def report(out: Path, rows: list[dict], found: dict[str, float], figures: list[Path],
           machine: str = "", commit: str = "") -> Path:
    columns = ["reading", "group", "EI", "Rd", "Rg", "n", "reached", "acceptance", "seconds",
               "why"]
    with open(out / "designs.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, columns)
        writer.writeheader()
        writer.writerows(rows)
    lines = ["# Table 2 designs", ""]
    if machine or commit:
        lines += [f"Measured on {machine} at commit {commit}.", ""]
    lines += [
        "Written by `python -m studies designs` (method in its docstring). A design names "
        "the baseline of the indices a group does not vary:", "",
        "| design | EI | Rd | Rg (moving_average) | Rg (lowpass) | source |",
        "|---|---|---|---|---|---|"]
    for name, d in DESIGNS.items():
        b = {r: d.baseline(r) for r in shapes.ROUGHNESS_READINGS}
        lines.append(f"| {name} | {d.EI:g} | {d.Rd:g} | {b['moving_average']['Rg']:g} | "
                     f"{b['lowpass']['Rg']:g} | {d.source} |")
    lines += [
        "", "## The smallest baseline Rg", "",
        f"Each of the six groups that do not vary Rg (EI=0.6 to Rd=0.9, their Table 2 "
        f"seeds), {N} particles within tolerance {TOLERANCE:g}, at each candidate Rg from "
        "the smallest up; a group that fails stops the candidate.", "",
        "| reading | Rg | group | reached | acceptance | seconds | why not |",
        "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['reading']} | {r['Rg']:g} | {r['group']} | "
                     f"{'yes' if r['reached'] else 'no'} | "
                     + ("-" if not math.isfinite(r["acceptance"]) else f"{r['acceptance']:.3f}")
                     + f" | {r['seconds']:.1f} | {r['why'] or '-'} |")
    lines += ["", "Smallest reached by all six: " + ", ".join(
        f"**{rg:g}** ({reading})" for reading, rg in found.items()) + ".", "",
        "## Examples", ""]
    lines += [f"![{p.stem}]({p.name})" for p in figures]
    path = out / "designs.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies designs", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=Path("docs/validation/table2"))
    p.add_argument("--report-only", action="store_true",
                   help="read the search from designs.csv; redraw the figures, rewrite the page")
    p.add_argument("--machine", default="")
    p.add_argument("--commit", default="")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows, found = [], {}
    if args.report_only:
        rows = read_rows(args.out / "designs.csv")
        found = {reading: _smallest_reached(rows, reading) for reading in shapes.ROUGHNESS_READINGS}
    else:
        for reading in shapes.ROUGHNESS_READINGS:
            found[reading] = smallest_rg(reading, rows=rows)
            print(f"{reading}: smallest baseline Rg {found[reading]:g}", flush=True)
    figures = [example_figure(design, reading, args.out / f"designs_{design}_{reading}.png")
               for design in DESIGNS for reading in shapes.ROUGHNESS_READINGS]
    print(report(args.out, rows, found, figures, args.machine, args.commit))
    declared = {r: DESIGNS["smooth"].baseline(r)["Rg"] for r in shapes.ROUGHNESS_READINGS}
    if declared != found:
        print(f"the smooth design declares {declared}, the study finds {found}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
