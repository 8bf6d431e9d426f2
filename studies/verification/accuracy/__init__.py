"""Error against run time: ``python -m studies accuracy``.

Crushes the 50 mm disc and three Table 2 particles (one per index: ``EI=0.6`` particle 0,
``Rd=0.5`` particle 0, ``Rg=0.003`` particle 2, the first of its group whose peak is a
fracture) over the numerical settings of a run, and measures each run's error against
a reference run of the same particle, mesh and penalty:

- platen speed (10, 3, 1, 0.3, 0.1, 0.03 m/s); the reference is 0.01 m/s;
- adaptive loading (:class:`fdem.AdaptiveLoading`: 0.1-3 m/s on the approach, the
  slow speed from a QUADS measure ``onset`` through the first major peak, searched from
  5 or 1 periods after the switch), and the most any such controller can save, read
  from the constant-speed runs' histories (:func:`adaptive_ceiling`);
- damping (fraction of critical of the first mode) and time-step safety factor;
- mesh size (2, 1, 0.5 mm) and penalty (Table 1 kn, the mesh-objective kn = alpha E / h
  with alpha 50), for the disc (and the penalty for one particle);
- mass scaling: density times ``s`` at speed ``v`` against density at ``v sqrt(s)``,
  once (the two runs are the same run in displacement, :func:`mass_scaling`);
- small node perturbations (1 % of h, interior nodes): every setting of the reference,
  speed, adaptive, damping and safety families is also run on 5 perturbed meshes, for
  the mean and spread of the peak force and of the fragment count (which has no
  converged value);
- mesh-induced scatter: one shape on 10 meshes (interior nodes moved by up to 15 % of
  h) at the default settings, beside the Weibull spread of its Table 2 group.

Errors: ``|q - q_ref| / q_ref`` for the peak force, the crushing strength (0.9 F'/d: the
same relative error as the peak force, d being fixed) and the displacement at the peak.
The Pareto front of each particle is the set of runs that no other run beats in both
wall time and peak-force error; the shared front (:func:`shared_front`) is that of the
worst error over the particles against their summed wall time.

Every case is one JSON file in ``<out>/cases/`` written atomically when it finishes, so
an interrupted study resumes where it stopped; a finished one packs them into
``<out>/cases.jsonl`` (:func:`studies.cases.pack_cases`); ``accuracy.csv`` (one row per
case with its errors), ``summary.md`` and the figures are written from them at the end
(and by ``--report-only``). Runs use local worker processes with numba on one thread each;
wall times are those of ``fdem.run`` (not meshing or compiling), measured with the
workers side by side.

Modules: :mod:`~studies.verification.accuracy.runs` (the settings, one run, the plan and
the running), :mod:`~studies.verification.accuracy.analysis` (errors, fronts, speed-ups,
spreads) and :mod:`~studies.verification.accuracy.report` (table, figures, summary,
command line).
"""

from .analysis import (
    adaptive_ceiling,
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
from .report import CSV_COLUMNS, main, plot_error_time, summary_markdown, write_csv, write_report
from .report import _parser as _parser  # the command line's parser, for its help texts
from .runs import (
    ADAPTIVE,
    DEFAULT,
    FRICTION,
    PARTICLES,
    PERTURBATION,
    PERTURBED_FAMILIES,
    PERTURBED_RUNS,
    REFERENCE_SPEED,
    SPEEDS,
    TARGET_ERROR,
    Setting,
    particle_contour,
    perturbed_twins,
    plan,
    read_study,
    run_setting,
    run_study,
)

__all__ = [
    "ADAPTIVE", "CSV_COLUMNS", "DEFAULT", "FRICTION", "PARTICLES", "PERTURBATION",
    "PERTURBED_FAMILIES", "PERTURBED_RUNS", "REFERENCE_SPEED", "SPEEDS", "TARGET_ERROR",
    "Setting", "adaptive_ceiling", "ceiling_rows", "group_spread", "main", "pareto_front",
    "particle_contour", "perturbed_twins", "plan", "plot_error_time", "read_study",
    "run_setting", "run_study", "setting_key", "shared_front", "speedups", "spreads",
    "summary_markdown", "weibull_cv", "with_errors", "write_csv", "write_report",
]
