"""The crushing-phase family of the stability suite: runs past the peak, to large strain.

``python -m studies crushing-phase --out docs/validation/stability/crushing [--reduced]
[--workers 2] [--particles NAME ...] [--speeds V ...]`` crushes every particle of
:func:`particle_names` at every post-peak speed of :data:`SPEEDS` to :data:`STRAIN` of
platen strain and writes one JSON file per case to ``OUT/cases`` (an interrupted family
resumes where it stopped), then ``crushing.csv``, ``table.md``, ``cost.md`` and the
figures of N_f against strain and of the fragment sizes.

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

from .family import (
    BAND_MESHES,
    BASELINES,
    COST_STRAIN,
    CURVE_POINTS,
    ENERGY_LIMIT,
    FAMILY_FILE,
    FRICTION,
    MESH_SIZE,
    OVERLAP_LIMIT,
    PERTURBATION,
    REPORT_STRAINS,
    REPRODUCTION,
    SEED,
    SPEEDS,
    STRAIN,
    Case,
    band_cases,
    band_rows,
    cases,
    family_records,
    family_rows,
    judge,
    loading,
    measure,
    particle_contour,
    particle_digest,
    particle_names,
    run_case,
    shared_with,
)
from .report import (
    COLUMNS,
    HEADERS,
    TABLE2_CASES,
    WORKERS,
    band_summary,
    cost_summary,
    main,
    markdown,
    passing,
    plot_curves,
    plot_sizes,
    run_family,
    write_table,
)

__all__ = ["BAND_MESHES", "BASELINES", "COLUMNS", "COST_STRAIN", "CURVE_POINTS", "Case",
           "ENERGY_LIMIT", "FAMILY_FILE", "FRICTION", "HEADERS", "MESH_SIZE",
           "OVERLAP_LIMIT", "PERTURBATION", "REPORT_STRAINS", "REPRODUCTION", "SEED",
           "SPEEDS", "STRAIN", "TABLE2_CASES", "WORKERS", "band_cases", "band_rows",
           "band_summary", "cases", "cost_summary", "family_records", "family_rows",
           "judge", "loading", "main", "markdown", "measure", "particle_contour",
           "particle_digest", "particle_names", "passing", "plot_curves", "plot_sizes",
           "run_case", "run_family", "shared_with", "write_table"]
