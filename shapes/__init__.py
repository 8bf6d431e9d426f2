"""Realistic 2D particle shapes with controlled elongation, roundness and roughness.

Fourier synthesis (seed 003, eqs 16-24), shape indices (eqs 12-14), box-counting
fractal dimension (eq 15) and inverse Monte Carlo libraries (section 2.4).
"""

from .closed_form import ellipse, rippled_disc, rounded_triangle, sharp_triangle
from .errors import DamagedFileError, InvalidContourError, InvalidInputError, ShapesError
from .fourier import (
    DEFAULT_AREA,
    amplitudes_from_controls,
    control_amplitudes,
    spectrum,
    synthesize,
)
from .fractal import box_counting_dimension, fractal_dimension
from .indices import ROUGHNESS_READING, ROUGHNESS_READINGS, Indices, measure
from .library import ParticleLibrary, generate_library, load_library, seed_from_name
from .plot import plot_library
from .polygon import disc
from .table2 import DESIGN, DESIGNS, TABLE2_GROUPS, Design, TargetGroup, table2_groups

__all__ = [
    "DamagedFileError",
    "InvalidContourError",
    "InvalidInputError",
    "ShapesError",
    "DEFAULT_AREA",
    "DESIGN",
    "DESIGNS",
    "Design",
    "ROUGHNESS_READING",
    "ROUGHNESS_READINGS",
    "Indices",
    "ParticleLibrary",
    "TABLE2_GROUPS",
    "TargetGroup",
    "amplitudes_from_controls",
    "box_counting_dimension",
    "control_amplitudes",
    "disc",
    "ellipse",
    "rippled_disc",
    "rounded_triangle",
    "sharp_triangle",
    "fractal_dimension",
    "generate_library",
    "load_library",
    "measure",
    "plot_library",
    "seed_from_name",
    "spectrum",
    "synthesize",
    "table2_groups",
]
