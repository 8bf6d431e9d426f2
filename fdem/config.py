"""Compile policy of every numba kernel, in one place.

numba's on-disk cache is keyed on the file of the function compiled, not on the files of
the kernels it inlines: after editing an element kernel, delete ``fdem/__pycache__/*.nb*``
(a fresh clone always compiles afresh).

``cache=True`` keeps the compiled kernels on disk so a second process starts in well
under a second. Of the fast-math flags only ``contract`` (fused multiply-add) and
``arcp`` (reciprocal instead of division) are on: no ``nnan``/``ninf``, so the NaN and
infinity guards work, and no reassociation, so a sum is evaluated in the order written.
Results are bitwise reproducible for one machine and numba version, and independent of
the number of threads. ``error_model="numpy"`` lets a division by zero give inf (caught
by the guards in Python) instead of raising inside a kernel.
"""

from __future__ import annotations

import numba

#: Scenes with fewer elements (triangles + cohesive) than this run their parallel loops on
#: one thread: below it the barriers of the parallel regions cost more than they save
#: (measured: ``docs/validation/measurements.md``, *Figures that stood in docstrings*).
PARALLEL_MIN_ELEMENTS = 10_000

#: Options of every compiled function.
COMMON = {"cache": True, "fastmath": {"contract", "arcp"}, "error_model": "numpy",
          "nogil": True}

#: The small element kernels are inlined into their callers at numba IR level: a call
#: with a dozen array arguments per element costs more than the element itself.
KERNEL = {**COMMON, "inline": "always"}

#: Options of the drivers that loop over elements and time steps.
DRIVER = {**COMMON, "parallel": True}

kernel = numba.njit(**KERNEL)
driver = numba.njit(**DRIVER)

#: A function compiled on its own and called (a block kernel: one call per block of
#: elements, so array arguments are reference-counted once per block, not per element).
outlined = numba.njit(**COMMON)
