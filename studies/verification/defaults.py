"""The defaults of a crushing test, at the settings where they are used:
``python -m studies defaults``.

Two questions, each with its criterion fixed before the runs:

1. **Platen friction.** Candidates :data:`FRICTIONS`, each run on the demo's twelve
   particles (three roundness groups of Table 2, four particles each, as ``python -m
   studies demo`` generates them) on the default 1 mm mesh at the default speed. The
   criterion: the default is the candidate under which the fewest first major peaks are
   not a fracture (:attr:`fdem.Result.peak_is_fracture` false: the particle tipped over
   between the platens and its force fell without a crack); of equals, the smallest
   friction, the least confinement the test adds.
2. **Platen speed.** For the disc and the three particles of
   :mod:`studies.verification.accuracy`, at the default friction and at friction 0: the
   constant speeds :data:`SPEEDS` on the mesh gmsh makes, and the default speed on
   :data:`PERTURBED_RUNS` meshes whose interior nodes are moved by up to
   :data:`PERTURBATION` of h. The spread is the range
   (max - min) of those perturbed peaks over their mean: the scatter of a single run
   that no speed removes. The reference is the slowest speed; it is converged if its
   peak moves from the next faster speed's by no more than the spread. Where it is not
   (and its peak is a fracture), the next of :data:`SLOWER_SPEEDS` is run, and so on
   until it converges or the slowest of them has run; the row says which. The default
   speed's error is
   ``|F(v_default) - F(reference)| / F(reference)``, reported beside the spread: an
   error below the spread is below what one run can tell.

Every run passes only ``mesh_size``, ``platen_speed`` and ``friction``: every other
option is the package's (:data:`fdem.DEFAULTS`). Each case is one JSON file in
``<out>/cases`` written when it finishes (an interrupted study resumes);
``defaults.csv`` and ``defaults.md`` are written from them at the end and by
``--report-only``.
"""

from __future__ import annotations

import argparse
import csv
import logging
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

import fdem

from ..cases import done_cases, perturbed_mesh, read_cases, run_cases
from .accuracy import particle_contour

log = logging.getLogger(__name__)

#: Platen friction candidates.
FRICTIONS = (0.0, 0.25, 0.5)
#: The particles of the speed question (those of :mod:`studies.verification.accuracy`).
PARTICLES = ("disc", "EI=0.6/0", "Rd=0.5/0", "Rg=0.003/2")
#: Constant platen speeds (m/s) every particle runs, fastest first ...
SPEEDS = (0.1, 0.03, 0.01, 0.003)
#: ... and those tried in turn where the slowest so far has not converged; a run at
#: 0.0003 m/s takes 4-10 million steps, up to an hour on one core.
SLOWER_SPEEDS = (0.001, 0.0003)
ALL_SPEEDS = (*SPEEDS, *SLOWER_SPEEDS)
#: Perturbed meshes per particle and friction, and their amplitude (of h, interior nodes).
PERTURBED_RUNS = 5
PERTURBATION = 0.01
#: Peak-force error the default speed is meant to meet.
TARGET_ERROR = 0.02
#: Groups and particles per group of the friction question (those of the demo).
DEMO_GROUPS = ("Rd=0.5", "Rd=0.7", "Rd=0.9")
DEMO_PARTICLES = 4


@dataclass(frozen=True)
class Case:
    """One run: ``question`` "friction" or "speed"; ``particle`` "disc", a study particle
    "<group>/<index>" or a demo particle "demo:<group>/<index>"."""

    question: str
    particle: str
    friction: float
    platen_speed: float
    seed: int = 0

    @property
    def case_id(self) -> str:
        name = self.particle.replace("/", "-").replace("=", "").replace(":", "-")
        parts = [self.question, name, f"f{self.friction:g}", f"v{self.platen_speed:g}"]
        if self.seed:
            parts.append(f"p{PERTURBATION:g}-{self.seed}")
        return "_".join(parts)


def plan(frictions=FRICTIONS, speed_frictions=None) -> list[Case]:
    """The cases, most needed first: the friction question, then the speed question at
    each of ``speed_frictions`` (default: 0.5 and 0)."""
    v = fdem.DEFAULTS["loading.speed"]
    out = [Case("friction", f"demo:{g}/{i}", mu, v)
           for mu in frictions for g in DEMO_GROUPS for i in range(DEMO_PARTICLES)]
    for mu in speed_frictions or (0.5, 0.0):
        for p in PARTICLES:
            out += [Case("speed", p, mu, s) for s in SPEEDS]
            out += [Case("speed", p, mu, v, seed=k) for k in range(1, PERTURBED_RUNS + 1)]
    # cheapest first within a question, so an interrupted study has the most for its time
    return sorted(out, key=lambda c: (c.question != "friction", c.friction != 0.5,
                                      1.0 / c.platen_speed))


def contour_of(particle: str, folder: Path) -> np.ndarray:
    if particle.startswith("demo:"):
        from shapes.table2 import TABLE2_GROUPS

        from ..libraries import write_libraries

        group, index = particle.removeprefix("demo:").split("/")
        chosen = [g for g in TABLE2_GROUPS if g.name == group]
        libraries = write_libraries(folder / "demo", chosen, n=DEMO_PARTICLES, figures=False)
        return np.array(libraries[group].contours[int(index)])
    return particle_contour(particle, folder / "accuracy")


def run_case(case: Case, contour: np.ndarray) -> dict:
    """Crush one case at the package defaults but for mesh size, speed and friction."""
    h = fdem.DEFAULTS["mesh_size"]
    mesh = fdem.mesh_contour(contour, h)
    if case.seed:
        mesh = perturbed_mesh(mesh, PERTURBATION, case.seed, h)
    result = fdem.crush(mesh, mesh_size=h, platens=fdem.Platens(friction=case.friction),
                        loading=fdem.Loading(speed=case.platen_speed))
    return {
        **asdict(case), "case_id": case.case_id,
        "peak_force": result.peak_force, "peak_is_fracture": bool(result.peak_is_fracture),
        "peak_imbalance": result.peak_imbalance,
        "crushing_strength": result.crushing_strength,
        "displacement_at_peak": result.displacement_at_peak,
        "n_fragments": result.n_fragments,
        "energy_balance_error": result.energy_balance_error, "steps": result.steps,
        "wall_time": result.wall_time, "dt": result.dt,
        "n_triangles": result.scene.n_triangles, "stop_reason": result.stop_reason,
        "damping": result.scene.damping.ratio, "safety": result.scene.numerics.safety,
        "fragment_penalty": result.scene.contact.face_factor,
        "corner_penalty": result.scene.contact.corner_factor,
    }


def _task(item) -> dict:
    case, contour = item
    try:
        return run_case(case, contour)
    except fdem.FdemError as error:
        return {**asdict(case), "case_id": case.case_id,
                "error": f"{type(error).__name__}: {error}"}


def slower_cases(records) -> list[Case]:
    """The next slower speed, of :data:`SLOWER_SPEEDS`, for each particle and friction
    whose reference is a fracture that has not converged, with its perturbed spread
    known; none once the slowest has run."""
    out = []
    for r in speed_rows(records):
        v = r["reference"]
        if (r["converged"] or r["fracture"][v] is not True or not math.isfinite(r["spread"])
                or v == ALL_SPEEDS[-1]):
            continue
        out.append(Case("speed", r["particle"], r["friction"],
                        ALL_SPEEDS[ALL_SPEEDS.index(v) + 1]))
    return out


def run_study(out, cases, workers: int = 2) -> list[dict]:
    """Run (or resume) ``cases`` into ``out``, then the :func:`slower_cases` their
    records call for, round after round; return the records."""
    out = Path(out)
    cases = list(cases)
    while True:
        ids = {c.case_id for c in cases}
        done = done_cases(out / "cases")
        missing = [c for c in cases if c.case_id not in done]
        contours = {p: contour_of(p, out / "libraries") for p in {c.particle for c in missing}}
        # the cases with a record are skipped: they need no contour
        run_cases(out / "cases", [(c.case_id, (c, contours.get(c.particle))) for c in cases],
                  _task, workers, "defaults")
        records = read_cases(out / "cases", ids)
        extra = [c for c in slower_cases(records) if c.case_id not in ids]
        if not extra:
            return records
        cases += extra


# --- analysis ---------------------------------------------------------------------------

def friction_rows(records) -> list[dict]:
    """Per friction candidate: runs, peaks that are not a fracture, strengths."""
    rows = []
    for mu in sorted({r["friction"] for r in records if r["question"] == "friction"}):
        runs = [r for r in records if r["question"] == "friction" and r["friction"] == mu]
        ok = [r for r in runs if "error" not in r]
        tipped = [r["particle"].removeprefix("demo:") for r in ok if not r["peak_is_fracture"]]
        strengths = [r["crushing_strength"] for r in ok if r["peak_is_fracture"]]
        rows.append({
            "friction": mu, "runs": len(runs), "failed": len(runs) - len(ok),
            "not_fracture": len(tipped), "which": tipped,
            "strength_mean": float(np.mean(strengths)) if strengths else math.nan,
            "fragments_mean": float(np.mean([r["n_fragments"] for r in ok])) if ok
            else math.nan,
            "imbalance_max": max((r["peak_imbalance"] for r in ok
                                  if math.isfinite(r["peak_imbalance"])), default=math.nan),
            "energy_error_max": max((r["energy_balance_error"] for r in ok), default=math.nan),
        })
    return rows


def chosen_friction(rows) -> float:
    """The criterion of question 1: fewest peaks without a fracture (a failed run counts
    as one), then the smallest friction."""
    complete = [r for r in rows if r["runs"] == len(DEMO_GROUPS) * DEMO_PARTICLES]
    if not complete:
        return math.nan
    return min(complete, key=lambda r: (r["not_fracture"] + r["failed"], r["friction"]))[
        "friction"]


def speed_rows(records) -> list[dict]:
    """Per particle and friction: the peak at each speed, the perturbed spread, the
    reference the criterion picks and the default speed's error against it."""
    v0 = fdem.DEFAULTS["loading.speed"]
    rows = []
    keys = sorted({(r["particle"], r["friction"]) for r in records if r["question"] == "speed"},
                  key=lambda k: (-k[1], PARTICLES.index(k[0]) if k[0] in PARTICLES else 99))
    for particle, mu in keys:
        runs = [r for r in records if r["question"] == "speed" and r["particle"] == particle
                and r["friction"] == mu]
        nominal = {r["platen_speed"]: r for r in runs if not r["seed"]}
        perturbed = [r["peak_force"] for r in runs if r["seed"] and "error" not in r]
        # the speeds run, down to the first slower one missing
        speeds = SPEEDS
        for v in SLOWER_SPEEDS:
            if v not in nominal:
                break
            speeds = (*speeds, v)
        peaks = {v: (nominal[v]["peak_force"] if v in nominal and "error" not in nominal[v]
                     else math.nan) for v in ALL_SPEEDS}
        spread = ((max(perturbed) - min(perturbed)) / float(np.mean(perturbed))
                  if len(perturbed) >= 2 else math.nan)
        moves = {slower: abs(peaks[slower] - peaks[faster]) / peaks[slower]
                 for faster, slower in zip(speeds[:-1], speeds[1:], strict=True)}
        reference = speeds[-1]
        converged = moves[reference] <= spread  # False where a run is missing (nan)
        ref_peak = peaks[reference]
        rows.append({
            "particle": particle, "friction": mu, "peaks": peaks,
            "steps": {v: nominal[v].get("steps") if v in nominal else None
                      for v in ALL_SPEEDS},
            "fracture": {v: nominal[v].get("peak_is_fracture") if v in nominal else None
                         for v in ALL_SPEEDS},
            "fragments": {v: nominal[v].get("n_fragments") if v in nominal else None
                          for v in ALL_SPEEDS},
            "speeds": speeds,
            "moves": moves, "perturbed": perturbed, "spread": spread,
            "perturbed_mean": float(np.mean(perturbed)) if perturbed else math.nan,
            "reference": reference, "converged": converged,
            "default_error": abs(peaks[v0] - ref_peak) / ref_peak if math.isfinite(ref_peak)
            else math.nan,
            # what meeting the target would cost: the fastest speed from which every
            # slower one meets it too
            "fastest_within": next((v for i, v in enumerate(speeds) if math.isfinite(ref_peak)
                                    and all(abs(peaks[u] - ref_peak) <= TARGET_ERROR * ref_peak
                                            for u in speeds[i:])), math.nan),
            "energy_error_max": max((r["energy_balance_error"] for r in runs
                                     if "error" not in r), default=math.nan),
            "failed": [r["case_id"] for r in runs if "error" in r],
        })
    return rows


def _pct(x) -> str:
    return "-" if not math.isfinite(x) else f"{100 * x:.2f} %"


def _kn(x) -> str:
    return "-" if not math.isfinite(x) else f"{x / 1e3:.1f}"


def report(out, records, machine: str = "", commit: str = "") -> Path:
    """Write ``defaults.csv`` (every run) and ``defaults.md``; return the page's path."""
    out = Path(out)
    columns = ["case_id", "question", "particle", "friction", "platen_speed", "seed",
               "peak_force", "peak_is_fracture", "peak_imbalance", "crushing_strength",
               "displacement_at_peak", "n_fragments", "energy_balance_error", "steps",
               "wall_time", "dt", "n_triangles", "stop_reason", "error"]
    with open(out / "defaults.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(sorted(records, key=lambda r: r["case_id"]))
    d = fdem.DEFAULTS
    lines = ["# The defaults of a crushing test", ""]
    if machine or commit:
        lines += [f"Measured on {machine} at commit {commit}.", ""]
    lines += [
        "Written by `python -m studies defaults` (criteria in its docstring). Every run "
        "sets only the mesh size, the platen speed and the platen friction; the rest is "
        "`fdem.DEFAULTS`: " + ", ".join(f"{k} {_show(v)}" for k, v in d.items()) + ".", "",
        "## Platen friction", "",
        f"The demo's {len(DEMO_GROUPS) * DEMO_PARTICLES} particles "
        f"({', '.join(DEMO_GROUPS)}, {DEMO_PARTICLES} each, baseline Rg 0.002) on a "
        f"{d['mesh_size'] * 1e3:g} mm mesh at {d['platen_speed']:g} m/s. Criterion: fewest "
        "first major peaks that are not a fracture (the particle tipped over and its force "
        "fell without a crack; a failed run counts as one), then the smallest friction.", "",
        "| friction | runs | failed | peak not a fracture | which | mean strength of the "
        "fractures (MPa) | mean fragments | largest peak imbalance | largest energy error |",
        "|---|---|---|---|---|---|---|---|---|"]
    frows = friction_rows(records)
    for r in frows:
        lines.append(f"| {r['friction']:g} | {r['runs']} | {r['failed']} | {r['not_fracture']} "
                     f"| {', '.join(r['which']) or '-'} | {r['strength_mean'] / 1e6:.3f} | "
                     f"{r['fragments_mean']:.2f} | {r['imbalance_max']:.3f} | "
                     f"{_pct(r['energy_error_max'])} |")
    mu = chosen_friction(frows)
    lines += ["", f"Chosen by the criterion: **{mu:g}**; the shipped default is "
              f"{d['friction']:g}." if math.isfinite(mu) else "Not all candidates ran.", ""]
    lines += [
        "## Platen speed", "",
        f"Peak force (kN/m) at constant speeds on the mesh gmsh makes; spread: the range of "
        f"the peak over {PERTURBED_RUNS} meshes with interior nodes moved by up to "
        f"{PERTURBATION:g} h, at the default {d['platen_speed']:g} m/s, over their mean. "
        "Move: the change of the peak from the next faster speed. Reference: the slowest "
        "speed, converged if its move is within the spread. A default-speed error below "
        "the spread is below what a single run can tell.", "",
        "| particle | friction | " + " | ".join(
            f"{v:g} m/s" + ("" if v == SPEEDS[0] else " (move)") for v in ALL_SPEEDS)
        + " | perturbed mean | spread | reference converged | error of "
        f"{d['platen_speed']:g} m/s | within {TARGET_ERROR:.0%} or the spread | fastest "
        f"speed within {TARGET_ERROR:.0%} | largest energy error |",
        "|---|---|" + "---|" * (len(ALL_SPEEDS) + 7)]
    rows = speed_rows(records)
    for r in rows:
        peaks = " | ".join(
            "not run" if v not in r["speeds"] else
            _kn(r["peaks"][v]) + ("" if v == SPEEDS[0] else f" ({_pct(r['moves'][v])})")
            + _no_crack(r, v) for v in ALL_SPEEDS)
        ok = r["default_error"] <= max(TARGET_ERROR, r["spread"])
        # a peak of a particle that never cracked is not a strength; one whose force fell
        # before its first failed face, of a particle that broke later, is shown but
        # not judged
        cracked = [r["fracture"][v] is not False or (r["fragments"][v] or 0) > 1
                   for v in (d["platen_speed"], r["reference"])]
        strength = (r["fracture"][d["platen_speed"]] is not False
                    and r["fracture"][r["reference"]] is not False)
        fastest = "-"
        if not all(cracked):
            converged = error = "-"
            verdict = "no crack: not a strength"
        else:
            if math.isfinite(r["fastest_within"]):
                v = r["fastest_within"]
                fastest = (f"{v:g} m/s ({r['steps'][v] / r['steps'][d['platen_speed']]:.2g} "
                           "x the default's steps)")
            converged = ("yes" if r["converged"] else
                         f"no, at {r['reference']:g} m/s, the slowest run")
            error = _pct(r["default_error"])
            verdict = ("reference not run" if not math.isfinite(r["default_error"])
                       else ("yes" if ok else "no") if strength else
                       "not judged: a force fell before the first failed face")
        lines.append(
            f"| {r['particle']} | {r['friction']:g} | {peaks} | {_kn(r['perturbed_mean'])} | "
            f"{_pct(r['spread'])} | {converged} | {error} | {verdict} | {fastest} | "
            f"{_pct(r['energy_error_max'])} |")
        if r["failed"]:
            lines.append(f"| (failed: {', '.join(r['failed'])}) |")
    for r in rows:
        if r["particle"] != "disc":
            continue
        lines += ["", f"The disc at friction {r['friction']:g}"
                  + (" (the default)" if r["friction"] == d["friction"] else "")
                  + f": against the {r['reference']:g} m/s reference, beside the spread "
                  f"{_pct(r['spread'])} over perturbed meshes.", "",
                  "| platen speed | first major peak (kN/m) | against the reference | steps |",
                  "|---|---|---|---|"]
        for v in r["speeds"]:
            error = ((r["peaks"][v] - r["peaks"][r["reference"]]) / r["peaks"][r["reference"]]
                     if v != r["reference"] else math.nan)
            shown = "-" if not math.isfinite(error) else f"{100 * error:+.2f} %"
            mark = " (default)" if v == d["platen_speed"] else ""
            lines.append(f"| {v:g} m/s{mark} | {_kn(r['peaks'][v])} | {shown} | "
                         f"{r['steps'][v] if r['steps'][v] is not None else '-'} |")
    path = out / "defaults.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _no_crack(row, v) -> str:
    """The mark of a peak that is not a fracture (:attr:`fdem.Result.peak_is_fracture`):
    no crack at all, or a force that fell before the first failed face of a particle
    that broke later."""
    if row["fracture"][v] in (True, None):
        return ""
    n = row["fragments"][v]
    return " no crack" if not n or n <= 1 else f" no failed face by the drop ({n} fragments later)"


def _show(value) -> str:
    return f"{value:g}" if isinstance(value, float) else repr(value)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies defaults", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=Path("docs/validation/accuracy/defaults"))
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--questions", nargs="+", choices=("friction", "speed"),
                   default=["friction", "speed"])
    p.add_argument("--speed-frictions", nargs="+", type=float, default=None,
                   help="frictions of the speed question (default 0.5 and 0)")
    p.add_argument("--report-only", action="store_true")
    p.add_argument("--machine", default="")
    p.add_argument("--commit", default="")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    cases = [c for c in plan(speed_frictions=args.speed_frictions)
             if c.question in args.questions]
    records = (read_cases(args.out / "cases") if args.report_only
               else run_study(args.out, cases, workers=args.workers))
    print(report(args.out, records, args.machine, args.commit))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
