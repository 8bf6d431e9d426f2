"""Numerical stability suite: stiff penalties, extreme materials, shapes, sizes and speeds
(``python -m studies stability``; the pass rule and the sizes in :mod:`.run`).

- :mod:`.cases`: the sizes, the cases and what each one crushes;
- :mod:`.run`: running and judging a case, the suite, its table, the time-step scan and
  the command line.
"""

from .cases import (
    CASE_NAMES,
    CASES,
    COLUMNS,
    ENERGY_LIMIT,
    FRACTURE_ENERGY_LIMIT,
    FULL,
    MAX_EDGE_RATIO,
    PAIR_ALPHA,
    PAIR_DIAMETERS,
    PAIR_STOP,
    PEAK_IMBALANCE,
    PLATEN_SPEED,
    REDUCED,
    REFERENCE_DIAMETER,
    REFUSED_DT_FACTOR,
    SHORT_STOP,
    SIZES,
    UNSTABLE_DT_FACTOR,
    Call,
    Case,
    Size,
    active_limit,
    brittle_law,
    case_mesh,
    characteristic_length,
    disc_call,
    scaled_law,
    stiffer_cohesive,
)
from .run import (
    BudgetExceeded,
    judge,
    main,
    markdown,
    run_case,
    run_suite,
    time_step_scan,
    write_table,
)

__all__ = ["BudgetExceeded", "CASES", "CASE_NAMES", "COLUMNS", "ENERGY_LIMIT",
           "FRACTURE_ENERGY_LIMIT", "FULL", "MAX_EDGE_RATIO", "PAIR_ALPHA", "PAIR_DIAMETERS",
           "PAIR_STOP", "PEAK_IMBALANCE", "PLATEN_SPEED", "REDUCED", "REFERENCE_DIAMETER",
           "REFUSED_DT_FACTOR", "SHORT_STOP", "SIZES", "UNSTABLE_DT_FACTOR", "Call", "Case",
           "Size", "active_limit", "brittle_law", "case_mesh", "characteristic_length",
           "disc_call", "judge", "main", "markdown", "run_case", "run_suite", "scaled_law",
           "stiffer_cohesive", "time_step_scan", "write_table"]
