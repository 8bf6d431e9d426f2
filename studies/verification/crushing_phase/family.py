"""The crushing-phase family's cases (:mod:`studies.verification.crushing_phase`): the
particles, the settings, one run and its measures, the pass rule, running the family and
the band, and reading their records."""

from __future__ import annotations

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

from ...cases import COMMIT, ENVIRONMENT, case_records, perturbed_mesh, read_cases

__all__ = ["BAND_MESHES", "BASELINES", "COST_STRAIN", "CURVE_POINTS", "Case", "ENERGY_LIMIT",
           "FAMILY_FILE", "FRICTION", "MESH_SIZE", "OVERLAP_LIMIT", "PERTURBATION",
           "REPORT_STRAINS", "REPRODUCTION", "SEED", "SPEEDS", "STRAIN", "band_cases",
           "band_rows", "case_rows", "case_task", "cases", "family_records",
           "family_rows", "judge", "loading", "measure", "particle_contour",
           "particle_digest", "particle_names", "run_case", "shared_with"]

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
FAMILY_FILE = Path(__file__).parents[1] / "crushing_family.json"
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




def case_task(item):
    case, diameter = item
    return run_case(case, diameter)


def band_rows(out) -> list[dict]:
    """Every band case recorded in ``<out>/cases`` (a record with a perturbation seed),
    by particle (the family's order), speed and seed: ``band.md`` summarises them all,
    whichever run wrote them."""
    order = {name: k for k, name in enumerate(particle_names())}
    rows = read_cases(Path(out) / "cases")
    rows = [r for r in rows if r.get("perturbation") is not None]
    return sorted(rows, key=lambda r: (order.get(r["particle"], len(order)), r["speed"],
                                       r["perturbation"]))


def case_rows(folder: Path, chosen) -> list[dict]:
    """The records of the ``chosen`` cases that have one in ``folder``, in that order."""
    records = case_records(folder)
    return [records[c.name] for c in chosen if c.name in records]


def family_rows(out) -> list[dict]:
    """The rows of every case of the family in ``<out>/cases``: each family name at each
    of :data:`SPEEDS`, in the family's order, a shared particle's row under each of its
    names (``same_as`` the name it ran under). The table is the family's, so a run of
    some particles or speeds keeps the others' rows (and a band run writes none). A case
    whose particle digest is not the family particle's (run on another contour) is left
    out with a warning."""
    records = case_records(Path(out) / "cases")
    rows = []
    digests: dict = {}  # (particle, diameter): digest, each contour synthesised once
    for name in particle_names():
        run_as = shared_with(name)
        for speed in SPEEDS:
            case = Case(run_as, speed).name
            if case not in records:
                continue
            row = dict(records[case])
            key = (run_as, row["diameter"])
            if key not in digests:
                digests[key] = particle_digest(particle_contour(*key))
            if row.get("particle_digest") != digests[key]:
                log.warning("%s ran on another particle than the family's %s: left out",
                            case, name)
                continue
            if run_as != name:
                row.update(case=Case(name, speed).name, particle=name, same_as=row["case"])
            rows.append(row)
    return rows
