"""Breakage outputs for population-balance and DEM breakage models.

- :mod:`.fits`: the population fits (Vogel & Peukert, Tavares, JKMRC, the size effect,
  the breakage matrix, batch grinding), each with its equation and source;
- :mod:`.export`: a sweep's breakage data (``python -m studies breakage FOLDER``).
"""

from .export import FORMAT, PARTICLE_COLUMNS, VERSION, export
from .fits import (
    DIAGONALS,
    JKFit,
    SizeEffectFit,
    TavaresFit,
    VogelPeukertFit,
    batch_grinding,
    breakage_column,
    breakage_matrix,
    class_of,
    hazen_positions,
    jk_fit,
    jk_t10,
    size_effect_fit,
    size_grid,
    tavares_cdf,
    tavares_fit,
    tavares_quantile,
    tavares_size_fit,
    tavares_size_law,
    vogel_peukert_breakage,
    vogel_peukert_breakage_fit,
    vogel_peukert_fit,
    vogel_peukert_probability,
    vogel_peukert_quantile,
)

__all__ = ["FORMAT", "PARTICLE_COLUMNS", "VERSION", "export", "DIAGONALS", "JKFit", "SizeEffectFit",
           "TavaresFit", "VogelPeukertFit", "batch_grinding", "breakage_column",
           "hazen_positions", "breakage_matrix", "class_of", "jk_fit", "jk_t10",
           "size_effect_fit", "size_grid", "tavares_cdf", "tavares_fit",
           "tavares_quantile", "tavares_size_fit", "tavares_size_law",
           "vogel_peukert_breakage", "vogel_peukert_breakage_fit", "vogel_peukert_fit",
           "vogel_peukert_probability", "vogel_peukert_quantile"]
