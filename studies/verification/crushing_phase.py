"""The crushing-phase family of the stability suite: runs past the peak, to large strain.

``python -m studies crushing-phase --out docs/stability/crushing [--reduced] [--workers 2]
[--particles NAME ...] [--speeds V ...]`` crushes every particle of :func:`particle_names`
at every post-peak speed of :data:`SPEEDS` to :data:`STRAIN` of platen strain and writes
one JSON file per case to ``OUT/cases`` (an interrupted family resumes where it stopped),
then ``crushing.csv``, ``table.md``, ``cost.md`` and the figures of N_f against strain and
of the fragment sizes.

Particles: the 50 mm disc and two particles of each Table 2 target (seed 003), those of
``shapes.generate_library(EI, Rd, Rg, n=2, tolerance=0.05, seed=SEED)`` kept as data
(:data:`FAMILY_FILE`); the EI and Rd targets at the baseline roughness of today's Table 2
(Rg 0.002, "middle") and at a smooth one (Rg 1e-4, "smooth"). The Rg targets vary the
roughness itself, so they are the same under both baselines and run once; the middle of
each group is the baseline particle, run once and reported under each of its names
(:func:`shared_with`). ``EI=0.75 Rd=0.9 Rg=1e-4`` particle 0 is the particle whose
blow-up the family was made for (:data:`REPRODUCTION`). Each case records the digest of
its contour and the commit it ran at; the table leaves out a case run on another contour.

Settings (Table 2's, and the adaptive loading a user runs to large strain): 1 mm mesh,
platen friction 0.5, :func:`loading` (0.3 m/s on the elastic approach, the scene's
default speed from near the onset of damage through the first major peak, then the
case's post-peak speed), the package defaults otherwise; the default stop is replaced by
:data:`STRAIN`. ``--reduced`` crushes 10 mm particles instead (the tests' size).

Pass rule (:func:`judge`): the run completes (no refusal, no :class:`fdem.InstabilityError`,
which an inverted triangle or a non-finite state raises) with an energy balance error
below :data:`ENERGY_LIMIT`. The deepest overlap (platen, fragment contact, failed faces)
is reported over the mesh size and held to :data:`OVERLAP_LIMIT`.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import fdem
import shapes
from fdem.scene import from_flat_options
from shapes.table2 import TABLE2_GROUPS

from ..cases import COMMIT, ENVIRONMENT, perturbed_mesh, run_cases

log = logging.getLogger(__name__)

#: Post-peak platen speeds (m/s).
SPEEDS = (0.1, 0.3, 1.0)
#: Platen strain at which every run ends.
STRAIN = 0.15
#: Strains at which the fragments are reported (the cost is read at 0.10).
REPORT_STRAINS = (0.02, 0.05, 0.10, 0.15)
#: Strain to which the cost of a run is read.
COST_STRAIN = 0.10
#: Library seed of every target (the seed of the particle that blew up).
SEED = 12
#: Roughness of the baselines of the EI and Rd targets.
BASELINES = {"middle": 0.002, "smooth": 1e-4}
#: The particle the family was made for, the one that blew up: what
#: shapes.generate_library(EI=0.75, Rd=0.9, Rg=1e-4, n=4, tolerance=0.05, seed=12)
#: gave as contours[0] before the roundness of corners changed
#: (tests/data/crushing_reproduction.npz).
REPRODUCTION = "Rd=0.9/smooth/0"
#: The family's Table 2 particles, as data (:func:`family_records`).
FAMILY_FILE = Path(__file__).parent / "crushing_family.json"
#: Samples of the fragments against strain kept per case.
CURVE_POINTS = 300
#: Meshes of the band and the amplitude of their interior-node perturbation over h (the
#: accuracy study's, :func:`studies.cases.perturbed_mesh`).
BAND_MESHES = 5
PERTURBATION = 0.01
ENERGY_LIMIT = 0.02
OVERLAP_LIMIT = 0.05
MESH_SIZE = fdem.DEFAULTS["mesh_size"]
FRICTION = fdem.DEFAULTS["platens.friction"]


def loading(post_peak: float) -> fdem.AdaptiveLoading:
    """The adaptive loading of the family at the post-peak speed ``post_peak`` (m/s)."""
    return fdem.AdaptiveLoading(fast=0.3, onset=0.5, post_peak=post_peak, settle=1)


@dataclass(frozen=True)
class Case:
    """One run: a particle at a post-peak speed."""

    particle: str
    speed: float
    #: Seed of the interior-node perturbation of the mesh (None: the mesh as meshed).
    perturbation: int | None = None

    @property
    def name(self) -> str:
        name = f"{self.particle.replace('/', '_')}@{self.speed:g}"
        return name if self.perturbation is None else f"{name}~p{self.perturbation}"


def particle_names() -> list[str]:
    """Every particle of the family, in order: the disc, then the targets."""
    names = ["disc"]
    for group in TABLE2_GROUPS:
        varied = group.name.split("=")[0]
        for baseline in (("-",) if varied == "Rg" else tuple(BASELINES)):
            names += [f"{group.name}/{baseline}/{i}" for i in range(2)]
    return names


def family_records() -> dict[str, dict]:
    """The family's Table 2 particles as data (:data:`FAMILY_FILE`): per name, the
    targets, the controls and phase seed the contour is synthesised from, and the
    indices measured when it was generated."""
    return json.loads(FAMILY_FILE.read_text())["particles"]


def particle_contour(name: str, diameter: float = 0.05) -> np.ndarray:
    """The contour (m) of a family particle, at the area-equivalent ``diameter``.

    The Table 2 particles are rebuilt from :data:`FAMILY_FILE` (eq 21 from their stored
    controls and phase seed), not generated anew: a change of the shape measures (which
    decide what a library accepts) must not change the family its cases ran on.
    """
    if name == "disc":
        return shapes.disc(diameter, 1024)
    record = family_records().get(name)
    if record is None:
        raise fdem.InvalidInputError(f"{name!r} is not a particle of the crushing family; "
                                     f"the family: {', '.join(particle_names())}")
    F = shapes.amplitudes_from_controls(*record["controls"], record["n_harmonics"],
                                        record["tail"])
    return shapes.synthesize(F, record["phase_seed"], record["n_points"],
                             math.pi * diameter**2 / 4.0)


def shared_with(name: str) -> str:
    """The first family name whose particle is ``name``'s: the middle of each Table 2
    group is the baseline particle itself (EI=0.75, Rd=0.7 and Rg=0.002 at the middle
    baseline are one particle, as are EI=0.75 and Rd=0.7 at the smooth one), so it is
    run once and reported under each name."""
    if name == "disc":
        return name
    records = family_records()
    if name not in records:
        raise fdem.InvalidInputError(f"{name!r} is not a particle of the crushing family; "
                                     f"the family: {', '.join(particle_names())}")

    def key(record):
        return (tuple(record["controls"]), record["phase_seed"], record["n_harmonics"],
                record["tail"], record["n_points"])

    return next(other for other in particle_names()[1:]
                if key(records[other]) == key(records[name]))


def particle_digest(contour) -> str:
    """A digest of a contour's coordinates (16 hex digits of SHA-256), stored with each
    case, so that a case run on another particle than the family's is recognised."""
    data = np.ascontiguousarray(contour, dtype=np.float64)
    return hashlib.sha256(data.tobytes()).hexdigest()[:16]


def cases(speeds=SPEEDS) -> list[Case]:
    """The runs of the family: each distinct particle (:func:`shared_with`) at each
    speed."""
    return [Case(name, speed) for name in particle_names() if shared_with(name) == name
            for speed in speeds]


def band_cases(particles=("disc", REPRODUCTION), speed: float = 0.1,
               n: int = BAND_MESHES) -> list[Case]:
    """The run-to-run band a lever is held to: each of ``particles`` on ``n`` meshes
    whose interior nodes are moved by up to :data:`PERTURBATION` h (seeds 1 to ``n``)."""
    return [Case(name, speed, seed) for name in particles for seed in range(1, n + 1)]


def _strain_index(history: dict, height: float, strain: float) -> int | None:
    """First sample at or past ``strain`` of platen strain (None if the run stopped
    before)."""
    reached = np.flatnonzero(history["displacement"] >= strain * height * (1 - 1e-9))
    return int(reached[0]) if reached.size else None


def measure(result: fdem.Result, wall_at: dict) -> dict:
    """The row of one completed run (JSON-ready); ``wall_at`` holds the clock
    (``time.perf_counter``) when the run passed :data:`COST_STRAIN` and at its end
    (``"end"``)."""
    h = result.history
    scene = result.scene
    height, size = scene.height, scene.info["mesh_size"]
    row = {"steps": result.steps, "wall_time": result.wall_time,
           "energy_error": result.energy_balance_error, "peak_force": result.peak_force,
           "crushing_strength": result.crushing_strength,
           "platen_overlap_h": result.max_penetration / size,
           "fragment_overlap_h": float(h["fragment_penetration"].max()) / size,
           "failed_overlap_h": float(h["failed_overlap"].max()) / size,
           "dt_start": float(h["dt"][0]), "dt_end": float(h["dt"][-1]),
           "dt_limit_end": float(h["dt_limit"][-1]),
           "dt_limiting_end": fdem.result.LIMITING_TERMS[int(h["dt_limiting"][-1])],
           "n_ejected": int(h["n_ejected"][-1]),
           "ejected_fraction": float(h["ejected"][-1] / h["external_work"][-1]),
           "created_fraction": float(abs(h["fragment_created"][-1]) / h["external_work"][-1]),
           "n_pieces": int(h["n_pieces"][-1])}
    row["deepest_overlap_h"] = max(row["platen_overlap_h"], row["fragment_overlap_h"],
                                   row["failed_overlap_h"])
    for strain in REPORT_STRAINS:
        i = _strain_index(h, height, strain)
        key = f"{100 * strain:g}"
        row[f"n_fragments_{key}"] = None if i is None else int(h["n_fragments"][i])
        row[f"median_diameter_{key}"] = None if i is None else float(
            h["median_fragment_diameter"][i])
        # every piece's area (m^2, largest first), so that a size distribution or another
        # fragment threshold can be read from the record
        row[f"piece_areas_{key}"] = None if i is None else [
            float(a) for a in result.fragments_at(i).areas]
    i = _strain_index(h, height, COST_STRAIN)
    row["steps_10"] = None if i is None else int(h["steps"][i])
    # the run's wall time (numba's compilation left out) less what it spent past the
    # strain: compilation happens at the first steps and the first failures, before it
    reached = wall_at.get(COST_STRAIN)
    row["wall_10"] = (None if reached is None
                      else max(0.0, result.wall_time - (wall_at["end"] - reached)))
    # the fragments against strain, at up to CURVE_POINTS samples
    n = len(h["time"])
    kept = np.unique(np.linspace(0, n - 1, min(n, CURVE_POINTS)).round().astype(int))
    row["curve"] = {"strain": (h["displacement"][kept] / height).tolist(),
                    "n_fragments": h["n_fragments"][kept].astype(int).tolist(),
                    "median_diameter": h["median_fragment_diameter"][kept].tolist(),
                    "force": (0.5 * (h["force_top"] + h["force_bottom"]))[kept].tolist()}
    return row


def judge(row: dict) -> tuple[bool, str]:
    """``(passed, outcome)`` under the module's pass rule."""
    if row.get("error"):
        return False, f"FAILED: {row['error'].split(':')[0]}"
    problems = []
    if not row["energy_error"] < ENERGY_LIMIT:
        problems.append(f"energy error {row['energy_error']:.3g}")
    if problems:
        return False, "FAILED: " + "; ".join(problems)
    if not row["deepest_overlap_h"] < OVERLAP_LIMIT:
        return True, f"completed, overlap {row['deepest_overlap_h']:.3f} h"
    return True, "completed"


def run_case(case: Case, diameter: float = 0.05, **options) -> dict:
    """Crush one case; never raises (an error is the case's outcome). ``options`` go to
    :func:`fdem.crush` beside the family's settings (a lever's, a perturbed mesh)."""
    start = time.perf_counter()
    particle = options.pop("particle", None)
    if particle is None:
        particle = particle_contour(case.particle, diameter)
    digest = particle_digest(particle) if isinstance(particle, np.ndarray) else None
    if case.perturbation is not None:
        size = options.get("mesh_size", MESH_SIZE)
        particle = perturbed_mesh(fdem.mesh_contour(particle, size), PERTURBATION,
                                  case.perturbation, size)
    row = {"case": case.name, "particle": case.particle, "speed": case.speed,
           "perturbation": case.perturbation,
           "diameter": diameter, "particle_digest": digest,
           "commit": COMMIT, "environment": ENVIRONMENT,
           **{k: v for k, v in options.items()
                                   if isinstance(v, int | float | str | bool)}}
    wall_at: dict = {}

    def progress(fraction: float) -> None:
        if COST_STRAIN not in wall_at and fraction >= COST_STRAIN / STRAIN:
            wall_at[COST_STRAIN] = time.perf_counter()

    try:
        settings = dict(mesh_size=MESH_SIZE, friction=FRICTION, loading=loading(case.speed),
                        stop=fdem.Stop(strain=STRAIN))
        settings.update(options)
        scene = fdem.compression_scene(particle, **from_flat_options(settings))
        result = fdem.run(scene, progress=progress)
        wall_at["end"] = time.perf_counter()
        row.update(measure(result, wall_at))
    except fdem.errors.FdemError as error:
        row["error"] = f"{type(error).__name__}: {error}"
    row["case_time"] = time.perf_counter() - start
    row["passed"], row["outcome"] = judge(row)
    return row




def _task(item):
    case, diameter = item
    return run_case(case, diameter)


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
    run_cases(folder, [(c.name, (c, diameter)) for c in order], _task, workers,
              "crushing phase")
    rows = _rows(folder, chosen)
    if band:
        (out / "band.md").write_text(band_summary(band_rows(out)))
    else:
        write_table(family_rows(out), out)
    return rows


def band_rows(out) -> list[dict]:
    """Every band case recorded in ``<out>/cases`` (a record with a perturbation seed),
    by particle (the family's order), speed and seed: ``band.md`` summarises them all,
    whichever run wrote them."""
    order = {name: k for k, name in enumerate(particle_names())}
    rows = [json.loads(path.read_text()) for path in sorted((Path(out) / "cases").glob("*.json"))]
    rows = [r for r in rows if r.get("perturbation") is not None]
    return sorted(rows, key=lambda r: (order.get(r["particle"], len(order)), r["speed"],
                                       r["perturbation"]))


def _rows(folder: Path, chosen) -> list[dict]:
    """The records of the ``chosen`` cases that have one in ``folder``, in that order."""
    return [json.loads((folder / f"{c.name}.json").read_text()) for c in chosen
            if (folder / f"{c.name}.json").exists()]


def family_rows(out) -> list[dict]:
    """The rows of every case of the family in ``<out>/cases``: each family name at each
    of :data:`SPEEDS`, in the family's order, a shared particle's row under each of its
    names (``same_as`` the name it ran under). The table is the family's, so a run of
    some particles or speeds keeps the others' rows (and a band run writes none). A case
    whose particle digest is not the family particle's (run on another contour) is left
    out with a warning."""
    folder = Path(out) / "cases"
    rows = []
    digests: dict = {}  # (particle, diameter): digest, each contour synthesised once
    for name in particle_names():
        run_as = shared_with(name)
        for speed in SPEEDS:
            path = folder / f"{Case(run_as, speed).name}.json"
            if not path.exists():
                continue
            row = json.loads(path.read_text())
            key = (run_as, row["diameter"])
            if key not in digests:
                digests[key] = particle_digest(particle_contour(*key))
            if row.get("particle_digest") != digests[key]:
                log.warning("%s ran on another particle than the family's %s: left out",
                            path.name, name)
                continue
            if run_as != name:
                row.update(case=Case(name, speed).name, particle=name, same_as=row["case"])
            rows.append(row)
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
    p = argparse.ArgumentParser(prog="python -m studies crushing-phase", description=__doc__,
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
