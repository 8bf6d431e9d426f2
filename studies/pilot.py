"""The pilot of the Table 2 fidelity criterion (:mod:`studies.fidelity`): every candidate
(design x roughness reading) crushed on small groups, and the disc beside them.

``python -m studies pilot --out docs/validation/table2/pilot [--workers 2]`` runs, for every
candidate of :data:`studies.fidelity.CANDIDATES`, the nine Table 2 groups of
:data:`studies.fidelity.PILOT_PARTICLES` particles each at the Table 2 settings (a sweep
per candidate, ``OUT/<design>_<reading>/``), and the 50 mm disc on
:data:`studies.fidelity.DISC_MESHES` perturbed meshes under the same settings
(``OUT/disc/``); an interrupted pilot resumes. It then writes ``OUT/pilot.md``: the group
mean strengths with 90 % bootstrap intervals beside the disc and the paper, and every
statement of the criterion judged for every candidate.

The pilot's libraries have seeds of their own (:func:`pilot_groups`: the group's name
prefixed with ``"pilot "``, through :func:`shapes.seed_from_name`), disjoint from those
of Table 2 itself, so that the rerun that follows the choice is not read on the particles
that chose it.

Two stages. The statements read at the first major peak (:data:`FIRST_PEAK`: strength and
the elastic energy at the peak, eq 26) are final once the first stage ran. Those that
need the fragments or the broken outline (:data:`END_OF_TEST`: d, e1, e2) are final only
at the end of test of ``docs/validation/table2/end_of_test.md``; the first stage runs to the default
half-peak stop, so it judges them there and the report marks them provisional. The
second stage runs to the end of test only the candidates whose first-peak count plus
the number of end-of-test statements can still reach the best first-peak count
(:func:`still_possible`); the others cannot be chosen whatever the end of test shows.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
from pathlib import Path

import numpy as np

import fdem
import shapes
from shapes.table2 import TargetGroup, table2_groups

from . import fidelity
from .cases import perturbed_mesh, read_cases, run_cases
from .report import PAPER, bootstrap_interval, group_summaries
from .sweep import crush_settings, measures, read_table, run_sweep, table2_sweep

log = logging.getLogger(__name__)

#: Statements read at the first major peak, and those that need the end of test.
FIRST_PEAK = ("a1", "a2", "b1", "b2", "c1", "c2", "f")
END_OF_TEST = ("d", "e1", "e2")
#: Prefix of the names the pilot's library seeds derive from.
SEED_PREFIX = "pilot "
#: The disc: area-equivalent diameter (m), vertices, and the amplitude of the
#: interior-node perturbation of its meshes over h (the crushing-phase band's).
DISC_DIAMETER = 0.05
DISC_VERTICES = 1024
PERTURBATION = 0.01


def candidate_name(candidate: tuple[str, str]) -> str:
    """The folder name of a candidate: ``<design>_<reading>``."""
    design, reading = candidate
    return f"{design}_{reading}"


def pilot_groups(design: str, reading: str) -> tuple[TargetGroup, ...]:
    """The nine Table 2 groups of ``design`` under ``reading``, with the pilot's seeds."""
    return tuple(TargetGroup(g.name, g.EI, g.Rd, g.Rg, shapes.seed_from_name(SEED_PREFIX + g.name),
                             g.design) for g in table2_groups(design, reading))


def pilot_sweep(design: str, reading: str, n: int = fidelity.PILOT_PARTICLES):
    """The first-stage sweep of one candidate: Table 2's settings, the pilot's groups."""
    return dataclasses.replace(table2_sweep(n=n, design=design, reading=reading),
                               groups=list(pilot_groups(design, reading)))


def _disc_options() -> dict:
    return crush_settings(table2_sweep().settings()[0])


def run_disc(seed: int) -> dict:
    """Crush the 50 mm disc on the mesh perturbed with ``seed`` at the Table 2 settings;
    its :func:`studies.sweep.measures`, or its error (never raises a run's error)."""
    options = _disc_options()
    size = options["mesh_size"]
    mesh = perturbed_mesh(fdem.mesh_contour(shapes.disc(DISC_DIAMETER, DISC_VERTICES), size),
                          PERTURBATION, seed, size)
    row = {"perturbation": seed, "diameter": DISC_DIAMETER}
    try:
        row.update(measures(fdem.crush(mesh, **options)))
    except fdem.errors.FdemError as error:
        row["error"] = f"{type(error).__name__}: {error}"
    return row


def still_possible(first_counts: dict) -> list:
    """The candidates whose first-peak count plus ``len(END_OF_TEST)`` reaches the best
    first-peak count: the only ones the end of test can still make the default."""
    if not first_counts:
        raise fdem.InvalidInputError("first_counts must be a non-empty {candidate: count}")
    best = max(first_counts.values())
    return [c for c, n in first_counts.items() if n + len(END_OF_TEST) >= best]


def run_pilot(out, workers: int = 2, progress: bool = False) -> None:
    """Run (or resume) the first stage of the pilot into ``out``."""
    out = Path(out)
    run_cases(out / "disc", [(f"p{k}", k) for k in range(1, fidelity.DISC_MESHES + 1)],
              run_disc, workers, "pilot disc")
    for candidate in fidelity.CANDIDATES:
        summary = run_sweep(pilot_sweep(*candidate), out / candidate_name(candidate),
                            workers=workers, progress=progress)
        log.info("%s: %d cases, %d failed, %.0f s", candidate_name(candidate),
                 summary.cases, summary.failed, summary.wall_time)


def disc_strength(out) -> tuple[float, np.ndarray]:
    """The mean crushing strength of the pilot's disc meshes (Pa), and the strengths."""
    rows = [r for r in read_cases(Path(out) / "disc") if not r.get("error")]
    if not rows:
        raise fdem.InvalidInputError(f"{out}/disc holds no finished disc mesh")
    strengths = np.array([r["crushing_strength"] for r in rows], dtype=float)
    return float(strengths.mean()), strengths


def judge_candidate(rows, contours, disc: float) -> dict:
    """One candidate judged: its group summaries, statements, the first-peak count, the
    end-of-test count at the stop its rows ran to, the spectrum deviation of its
    ``contours`` and the cost of its ``rows`` (those of :func:`studies.sweep.read_table`)
    against the disc's mean strength ``disc`` (Pa)."""
    summaries = group_summaries(rows, fidelity.CONFIDENCE)
    said = fidelity.statements(summaries, disc)
    return {
        "rows": rows, "summaries": summaries, "statements": said,
        "first_peak": sum(1 for s in said if s["id"] in FIRST_PEAK and s["held"] is True),
        "provisional": sum(1 for s in said if s["id"] in END_OF_TEST and s["held"] is True),
        "deviation": fidelity.spectrum_deviation(contours),
        "wall_time": sum(float(r.get("wall_time") or 0.0) for r in rows),
        "steps": sum(int(r.get("steps") or 0) for r in rows),
    }


def judge(out) -> dict:
    """Every candidate of the pilot in ``out`` that has run, judged
    (:func:`judge_candidate`): ``{candidate: dict}``."""
    out = Path(out)
    disc, _ = disc_strength(out)
    judged = {}
    for candidate in fidelity.CANDIDATES:
        table = out / candidate_name(candidate) / "results.csv"
        if not table.exists():
            continue
        contours = []
        for library in sorted((table.parent / "libraries").glob("*.npz")):
            contours += list(shapes.load_library(library).contours)
        judged[candidate] = judge_candidate(read_table(table), contours, disc)
    return judged


def _mark(held) -> str:
    return {True: "held", False: "failed", None: "not judged"}[held]


def markdown(judged: dict, discs) -> str:
    """The pilot report (``pilot.md``): ``judged`` as :func:`judge` returns it, beside the
    strengths of the disc meshes ``discs`` (Pa)."""
    discs = np.asarray(discs, dtype=float)
    disc = float(discs.mean())
    names = [candidate_name(c) for c in judged]
    low, high = bootstrap_interval(discs, confidence=fidelity.CONFIDENCE)
    lines = ["# The pilot of the Table 2 criterion: every candidate, first stage", "",
             "Written by `python -m studies pilot` (module docstring: the stages, the seeds). "
             f"{fidelity.PILOT_PARTICLES} particles per group and candidate, 1 mm, the Table "
             "2 settings, the default half-peak stop; library seeds of the pilot's own. "
             "Strengths in MPa, means with 90 % percentile-bootstrap intervals over the "
             "particles whose first major peak is a fracture.", "",
             f"The disc (50 mm, {len(discs)} perturbed meshes): "
             f"{disc * 1e-6:.3f} MPa [{low * 1e-6:.3f}, {high * 1e-6:.3f}]; meshes "
             + ", ".join(f"{s * 1e-6:.3f}" for s in discs) + ".", "",
             "## Group mean strengths", "",
             "| group | paper | " + " | ".join(names) + " |",
             "|---|---|" + "---|" * len(names)]
    groups = list(dict.fromkeys(s.name for item in judged.values() for s in item["summaries"]))
    for group in groups:
        paper = PAPER["mean_strength"].get(group)
        cells = []
        for item in judged.values():
            s = next((s for s in item["summaries"] if s.name == group), None)
            cells.append("not run" if s is None else
                         f"{s.mean * 1e-6:.2f} [{s.interval[0] * 1e-6:.2f}, "
                         f"{s.interval[1] * 1e-6:.2f}] ({len(s.strengths)}/{s.cases})")
        lines.append(f"| {group} | {'-' if paper is None else f'{paper:g}'} | "
                     + " | ".join(cells) + " |")
    lines += ["", "Cells: mean [interval] (fracture peaks used / cases). The paper gives "
              "group means for the Rd groups only; it places the EI groups at the disc and "
              "every Rg group below it.", "", "## The statements", "",
              "| statement | stage | " + " | ".join(names) + " |",
              "|---|---|" + "---|" * len(names)]
    for key, text in fidelity.STATEMENTS.items():
        stage = "first peak" if key in FIRST_PEAK else "end of test (provisional)"
        cells = [_mark(next(s for s in item["statements"] if s["id"] == key)["held"])
                 for item in judged.values()]
        lines.append(f"| {key}: {text} | {stage} | " + " | ".join(cells) + " |")
    first = {c: item["first_peak"] for c, item in judged.items()}
    lines += [f"| first-peak statements held (of {len(FIRST_PEAK)}) | | "
              + " | ".join(str(n) for n in first.values()) + " |",
              f"| end-of-test statements held at the half-peak stop (of {len(END_OF_TEST)}) "
              "| | " + " | ".join(str(item["provisional"]) for item in judged.values()) + " |",
              "| spectrum deviation from one power law, 2 <= n <= 20 (log10) | | "
              + " | ".join(f"{item['deviation']:.3f}" for item in judged.values()) + " |",
              "| cost: steps, CPU time | | "
              + " | ".join(f"{item['steps']:,}, {item['wall_time'] / 60:.1f} min"
                           for item in judged.values()) + " |", ""]
    complete = [c for c, item in judged.items() if len(item["rows"])
                >= len(shapes.table2_groups(*c)) * fidelity.PILOT_PARTICLES]
    if len(complete) == len(fidelity.CANDIDATES):
        possible = still_possible(first)
        provisional = fidelity.choose({c: (item["statements"], item["deviation"])
                                       for c, item in judged.items()})
        lines += ["Candidates the end of test can still make the default (first-peak count + "
                  f"{len(END_OF_TEST)} >= the best first-peak count, "
                  f"{max(first.values())}): "
                  + ", ".join(candidate_name(c) for c in possible) + ".", "",
                  f"Provisional choice (all ten statements, the end-of-test ones at the "
                  f"half-peak stop): {candidate_name(provisional)}. It stands only once the "
                  "second stage has judged d, e1 and e2 at the end of test.", ""]
    else:
        lines += [f"{len(complete)} of {len(fidelity.CANDIDATES)} candidates have run every "
                  "group: no choice yet.", ""]
    lines += ["## Evidence", ""]
    for c, item in judged.items():
        lines += [f"### {candidate_name(c)}", ""]
        lines += [f"- {s['id']} ({_mark(s['held'])}): {s['evidence']}" for s in item["statements"]]
        errors = [r for r in item["rows"] if r.get("error")]
        lines += [f"- cases with an error: {len(errors)}"
                  + "".join(f"; {r['case_id']}: {r['error']}" for r in errors), ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies pilot", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="folder of the pilot")
    p.add_argument("--workers", type=int, default=2, help="processes (0: in this one)")
    p.add_argument("--report-only", action="store_true",
                   help="write pilot.md from the runs in OUT without running any")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    if not args.report_only:
        run_pilot(args.out, args.workers)
    text = markdown(judge(args.out), disc_strength(args.out)[1])
    (args.out / "pilot.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
