"""Slow, obvious reference implementations of the numba kernels (test use only).

Everything here is written from the mathematics stated in the kernels' module docstrings,
one element / node at a time with plain Python floats, and never mutates its inputs: each
function returns fresh arrays (:mod:`.elements`: triangles and cohesive elements;
:mod:`.contact`: the platens, fragment contact, fragments; :mod:`.system`: the energy
account and one step). The kernels are checked against these in tests/test_kernels_*.py.

- :func:`triangle_internal_force`: co-rotational CST with the polar decomposition taken
  from ``U = sqrt(F^T F)`` by an eigen-decomposition (the kernel uses a closed-form angle);
- :func:`cohesive_element`, :func:`cohesive_energy`: the seed 003 law of
  ``fdem/kernels/cohesive.py``;
- :func:`platen_contact`, :func:`platen_energy`: penalty platens with Coulomb friction;
- :func:`energies`: the energy account in the order of ``ENERGY_COLUMNS``;
- :func:`advance_one_step`: one velocity-Verlet step of the whole system.
"""

from .contact import (
    flood_fill,
    overlap_energy,
    pair_energy,
    pair_friction,
    pair_weight,
    platen_contact,
    platen_energy,
    same_partition,
    vertex_distances,
    vertex_energy,
)
from .elements import (
    beyond,
    cohesive_element,
    cohesive_energy,
    cohesive_frame,
    handover,
    midline_guard,
    onset_measure,
    polar_decomposition,
    triangle_internal_force,
    triangle_jacobian,
)
from .system import advance_one_step, energies

__all__ = ["advance_one_step", "beyond", "cohesive_element", "cohesive_energy", "cohesive_frame",
           "energies", "flood_fill", "handover", "midline_guard", "onset_measure",
           "overlap_energy", "pair_energy", "pair_friction", "pair_weight",
           "platen_contact", "platen_energy", "polar_decomposition", "same_partition",
           "triangle_internal_force", "triangle_jacobian", "vertex_distances",
           "vertex_energy"]
