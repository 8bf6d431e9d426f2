"""The accuracy study's table, figures and summary, and its command line."""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from .analysis import (
    _front_families,
    _label,
    _particle_order,
    ceiling_rows,
    group_spread,
    pareto_front,
    setting_key,
    shared_front,
    speedups,
    spreads,
    weibull_cv,
    with_errors,
)
from .runs import (
    PERTURBATION,
    PERTURBED_RUNS,
    REFERENCE_SPEED,
    SHORT_SETTLE,
    TARGET_ERROR,
    plan,
    read_study,
    run_study,
)

CSV_COLUMNS = ("case_id", "family", "particle", "mesh_size", "penalty", "platen_speed",
               "loading", "damping", "safety", "perturbation", "seed", "density_scale",
               "diameter", "peak_force", "ref_peak_force", "error_peak_force",
               "crushing_strength", "error_crushing_strength", "displacement_at_peak",
               "error_displacement_at_peak", "peak_is_fracture", "n_fragments", "n_pieces",
               "energy_balance_error", "dt", "dt_limit", "steps", "wall_time", "n_triangles",
               "stop_reason", "speed_change_work", "external_work", "time_first_damage",
               "time_peak", "time_peak_found", "final_time", "settle_period", "error")


def write_csv(rows: list[dict], path) -> Path:
    path = Path(path)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for r in rows:
            writer.writerow([_csv_cell(r.get(c)) for c in CSV_COLUMNS])
    return path


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, list | tuple):
        return "/".join(f"{v:g}" for v in value)
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def plot_error_time(rows: list[dict], path) -> Path:
    """Log-log peak-force error against wall time per particle (1 mm, Table 1 kn), the
    Pareto front drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    particles = sorted({r["particle"] for r in rows}, key=_particle_order)
    fig, axes = plt.subplots(1, len(particles), figsize=(4.2 * len(particles), 3.8),
                             squeeze=False)
    styles = {"speed": ("o", "C0", "constant speed"), "adaptive": ("s", "C3", "adaptive"),
              "damping": ("^", "C2", "damping"), "safety": ("v", "C4", "safety factor")}
    for ax, p in zip(axes[0], particles, strict=True):
        group = [r for r in rows if r["particle"] == p and r["mesh_size"] == 1e-3
                 and r["penalty"] == "table" and r["perturbation"] == 0.0
                 and r["density_scale"] == 1.0 and r["family"] in styles
                 and "error" not in r and np.isfinite(r["error_peak_force"])]
        if not group:
            continue
        floor = 1e-4
        for family, (marker, colour, label) in styles.items():
            sub = [r for r in group if r["family"] == family]
            if sub:
                ax.scatter([r["wall_time"] for r in sub],
                           [max(r["error_peak_force"], floor) for r in sub], marker=marker,
                           color=colour, label=label, zorder=3)
        for r in group:
            if r["family"] == "speed":
                ax.annotate(f"{r['platen_speed']:g}", (r["wall_time"],
                            max(r["error_peak_force"], floor)), fontsize=7,
                            xytext=(3, 3), textcoords="offset points")
        front = pareto_front([r["wall_time"] for r in group],
                             [max(r["error_peak_force"], floor) for r in group])
        ax.step([group[i]["wall_time"] for i in front],
                [max(group[i]["error_peak_force"], floor) for i in front], where="post",
                color="k", lw=1, label="Pareto front")
        ax.axhline(TARGET_ERROR, color="0.5", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time of the run (s)")
        ax.set_title(p, fontsize=10)
    axes[0, 0].set_ylabel("peak-force error vs 0.01 m/s")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)


def _percent(x) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{100 * x:.2f} %"


def summary_markdown(rows: list[dict], table2=None) -> str:
    """The study's findings as markdown tables."""
    lines = ["# Error against run time", "",
             "Errors are relative to the reference run of the same particle, mesh and "
             f"penalty (constant {REFERENCE_SPEED:g} m/s unless noted). Wall time: "
             "`fdem.run` only, two runs side by side on the 2 cores, one numba thread each "
             "(at times beside a third process: the steps are the cost measure that does "
             "not depend on the load of the machine). Adaptive runs read "
             "'fast m/s to QUADS onset, then slow m/s'.", "",
             "These runs set damping, safety and friction explicitly and ran at the fragment "
             "contact of their time (factors 1 and 0); the defaults as shipped, with a "
             "converged reference and the spread over perturbed meshes, are in "
             "[defaults/defaults.md](defaults/defaults.md) (`python -m studies defaults`).", ""]
    main = [r for r in rows if r["mesh_size"] == 1e-3 and r["penalty"] == "table"
            and r["perturbation"] == 0.0 and r["density_scale"] == 1.0]
    spread = spreads(rows)
    twins = {s["key"]: s for s in spread if s["family"] == "perturbed"}

    def fragments(r):  # this mesh's count, and the mean and sd over its perturbed twins
        twin = twins.get(setting_key(r))
        spread = "" if twin is None else (f" ({twin['fragments_mean']:.1f} ± "
                                          f"{twin['fragments_sd']:.1f}, {twin['runs']})")
        return f"{r['n_fragments']}{spread}"

    lines += ["## 1 mm mesh, Table 1 kn", "",
              f"Fragments: this mesh's count (mean ± sd over the {PERTURBED_RUNS} perturbed "
              "meshes of the setting, and how many of them ran).", "",
              "| particle | setting | peak (kN/m) | error peak | error d_peak | fragments | "
              "energy error | steps | wall (s) | on front |", "|---" * 10 + "|"]
    for p in sorted({r["particle"] for r in main}, key=_particle_order):
        group = [r for r in main if r["particle"] == p and "error" not in r]
        if not group:
            continue
        fronted = [r for r in group if _front_families(r)]
        front = {fronted[i]["case_id"] for i in pareto_front(
            [r["wall_time"] for r in fronted], [r["error_peak_force"] for r in fronted])}
        for r in sorted(group, key=lambda r: (r["family"] != "reference", r["family"],
                                              -r["platen_speed"], r["damping"], r["safety"])):
            lines.append(
                f"| {p} | {r['family']}: {_label(r)} | {r['peak_force'] / 1e3:.1f} | "
                f"{_percent(r['error_peak_force'])} | {_percent(r['error_displacement_at_peak'])}"
                f" | {fragments(r)} | {r['energy_balance_error']:.2%} | {r['steps']} | "
                f"{r['wall_time']:.1f} | {'yes' if r['case_id'] in front else ''} |")
    shared = shared_front(rows)
    if shared:
        lines += ["", "## One default for every particle", "",
                  "The settings run on all the particles above: the worst peak-force error "
                  "over them against the wall time summed over them, with its front.", "",
                  "| setting | worst error | of | steps (sum) | wall (s, sum) | on front |",
                  "|---|---|---|---|---|---|"]
        for r in shared:
            lines.append(f"| {r['family']}: {r['label']} | {_percent(r['worst_error'])} | "
                         f"{r['worst']} | {r['steps']} | {r['wall_time']:.1f} | "
                         f"{'yes' if r['on_front'] else ''} |")
    lines += ["", f"## Adaptive loading against constant speed (peak error <= "
              f"{TARGET_ERROR:.0%})", "",
              "The runs within the error that take the fewest steps.", "",
              "| particle | constant speed | steps | wall (s) | adaptive | steps | wall (s) | "
              "saving (steps) | (wall) |", "|---" * 9 + "|"]
    for s in speedups(rows):
        c, a = s["constant"], s["adaptive"]
        lines.append(f"| {s['particle']} | {_label(c)} | {c['steps']} | {c['wall_time']:.1f} | "
                     if c else f"| {s['particle']} | none | - | - | ")
        lines[-1] += (f"{_label(a)} | {a['steps']} | {a['wall_time']:.1f} | "
                      f"{s['steps_ratio']:.2f} x | {s['ratio']:.2f} x |" if a
                      else "none | - | - | - | - |")
    lines += ["", "## What any such controller can save", "",
              "Read from each constant-speed run's history: the first damage t_d, the "
              "first major peak t_p and the sample whose drop identifies it t_x, over the "
              "run's time T. A controller slow from the first damage through the peak and "
              "infinitely fast elsewhere saves at most T / (t_p - t_d) of that run "
              "(loose); one that must also find the peak (its drop) and settle 5 periods "
              "2 H / c_p after slowing, as `fdem.AdaptiveLoading` does by default, "
              "T / (t_x - t_d + 5 P) (strict), and T / (t_x - t_d + 5 P + (t_d + T - t_x) "
              "/ 10) if it is 10 times faster elsewhere (finite).", "",
              f"The last two columns settle {SHORT_SETTLE:g} period instead of 5.", "",
              "| particle | speed (m/s) | error peak | steps | t_d / T | t_p / T | t_x / T | "
              "loose | strict | finite | strict, 1 P | finite, 1 P |", "|---" * 12 + "|"]
    for c in ceiling_rows(rows):
        total = c["final_time"]
        lines.append(f"| {c['particle']} | {c['platen_speed']:g} | "
                     f"{_percent(c['error_peak_force'])} | {c['steps']} | "
                     f"{c['time_first_damage'] / total:.3f} | {c['time_peak'] / total:.3f} | "
                     f"{c['time_peak_found'] / total:.3f} | {c['loose']:.2f} x | "
                     f"{c['strict']:.2f} x | {c['finite']:.2f} x | "
                     f"{c['strict_short']:.2f} x | {c['finite_short']:.2f} x |")
    lines += ["", "## Mesh and penalty (disc; reference speed)", "",
              "| mesh (mm) | penalty | reference peak (kN/m) | crushing strength (MPa) | "
              "d_peak (mm) | fragments | dt (ns) | reference wall (s) |",
              "|---|---|---|---|---|---|---|---|"]
    for r in sorted((r for r in rows if r["family"] == "reference" and r["particle"] == "disc"
                     and "error" not in r),
                    key=lambda r: (r["penalty"], -r["mesh_size"])):
        lines.append(f"| {r['mesh_size'] * 1e3:g} | {r['penalty']} ({_label(r)}) | "
                     f"{r['peak_force'] / 1e3:.1f} | {r['crushing_strength'] / 1e6:.3f} | "
                     f"{r['displacement_at_peak'] * 1e3:.4f} | {fragments(r)} | "
                     f"{r['dt'] * 1e9:.1f} | "
                     f"{r['wall_time']:.1f} |")
    other = [r for r in rows if (r["mesh_size"] != 1e-3 or r["penalty"] != "table")
             and r["family"] in ("speed", "adaptive") and "error" not in r]
    if other:
        lines += ["", "| particle | mesh (mm) | penalty | setting | peak (kN/m) | error | "
                  "fragments | wall (s) |", "|---|---|---|---|---|---|---|---|"]
        for r in sorted(other, key=lambda r: (r["particle"], r["penalty"], -r["mesh_size"],
                                              r["family"], -r["platen_speed"])):
            lines.append(f"| {r['particle']} | {r['mesh_size'] * 1e3:g} | {r['penalty']} | "
                         f"{r['family']}: {_label(r)} | {r['peak_force'] / 1e3:.1f} | "
                         f"{_percent(r['error_peak_force'])} | {fragments(r)} | "
                         f"{r['wall_time']:.1f} |")
    mass = [r for r in rows if r["family"] == "mass_scaling" and "error" not in r]
    for r in mass:
        twin = next((t for t in rows if t["family"] in ("speed", "reference")
                     and t["particle"] == r["particle"] and t["diameter"] == r["diameter"]
                     and t["mesh_size"] == r["mesh_size"] and t["penalty"] == r["penalty"]
                     and t["perturbation"] == 0.0 and t["density_scale"] == 1.0
                     and math.isclose(t["platen_speed"],
                                      r["platen_speed"] * math.sqrt(r["density_scale"]))), None)
        if twin is not None:
            lines += ["", "## Mass scaling", "",
                      f"Density x {r['density_scale']:g} at {r['platen_speed']:g} m/s against "
                      f"the density at {twin['platen_speed']:g} m/s: peak "
                      f"{r['peak_force']:.6g} and {twin['peak_force']:.6g} N/m (relative "
                      f"difference {abs(r['peak_force'] / twin['peak_force'] - 1):.1e}), "
                      f"steps {r['steps']} and {twin['steps']}, dt {r['dt']:.4g} and "
                      f"{twin['dt']:.4g} s: the same run, so mass scaling by s buys nothing "
                      f"a speed times sqrt(s) does not."]
    if spread:
        lines += ["", "## Spread over perturbed meshes", "",
                  f"Each setting is also run on {PERTURBED_RUNS} meshes whose interior nodes "
                  f"are moved by up to {100 * PERTURBATION:g} % of h (family 'perturbed'); the "
                  "mesh scatter moves them by up to 15 %.", "",
                  "| family | particle | setting | runs | peak mean (kN/m) | peak CV | "
                  "fragments mean | fragments sd |", "|---|---|---|---|---|---|---|---|"]
        for s in spread:
            lines.append(f"| {s['family']} | {s['particle']} | {s['label']} | {s['runs']} | "
                         f"{s['peak_mean'] / 1e3:.1f} | {_percent(s['peak_cv'])} | "
                         f"{s['fragments_mean']:.2f} | {s['fragments_sd']:.2f} |")
        scatter = [s for s in spread if s["family"] == "mesh_scatter"]
        for s in scatter:
            group = group_spread(table2, s["particle"].split("/")[0]) if "/" in s["particle"] \
                else None
            if group is not None:
                lines += ["", f"Mesh-induced scatter of {s['particle']}: strength CV "
                          f"{_percent(s['peak_cv'])} over {s['runs']} meshes, against CV "
                          f"{_percent(group['cv'])} of the {group['n']} fracture strengths of "
                          f"its Table 2 group (unbiased ML Weibull m {group['m']:.2f}, "
                          f"whose CV is {_percent(weibull_cv(group['m']))}). A group's "
                          f"variance holds the mesh variance: the shape-driven part is "
                          f"about {_percent(_shape_cv(group['cv'], s['peak_cv']))}."]
    return "\n".join(lines) + "\n"


def _shape_cv(group_cv: float, mesh_cv: float) -> float:
    """The CV left to shape once the (independent) mesh variance is taken out."""
    return math.sqrt(max(group_cv**2 - mesh_cv**2, 0.0))


def write_report(rows: list[dict], out, table2=None) -> dict:
    """``accuracy.csv``, ``summary.md`` and ``error_time.png`` in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = with_errors(rows)
    paths = {"csv": write_csv(rows, out / "accuracy.csv"),
             "figure": plot_error_time(rows, out / "error_time.png")}
    (out / "summary.md").write_text(summary_markdown(rows, table2))
    paths["summary"] = out / "summary.md"
    return paths


def _parser(prog: str = "python -m studies accuracy") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description=__doc__.split(
        "\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("accuracy-output"),
                   help="folder of the cases, CSV, summary and figure (default "
                        "accuracy-output)")
    p.add_argument("--reduced", action="store_true",
                   help="a 10 mm disc on a 1 mm mesh: seconds, for the tests")
    p.add_argument("--workers", type=int, default=2,
                   help="worker processes (default 2; 0: in process)")
    p.add_argument("--families", nargs="+", help="only these families of cases (default all)")
    p.add_argument("--report-only", action="store_true", help="write the report from the "
                   "cases already run")
    p.add_argument("--table2", type=Path, default=Path("docs/validation/table2/results.csv"),
                   help="Table 2 results for the group spread beside the mesh scatter "
                        "(default docs/validation/table2/results.csv)")
    return p


def main(argv=None, prog: str = "python -m studies accuracy") -> int:
    args = _parser(prog).parse_args(argv)
    size = "reduced" if args.reduced else "full"
    if args.report_only:
        rows = read_study(args.out, plan(size))
    else:
        rows = run_study(args.out, size, workers=args.workers, families=args.families)
    paths = write_report(rows, args.out, args.table2)
    print(paths["summary"].read_text())
    print(f"wrote {', '.join(str(v) for v in paths.values())}")
    return 0
