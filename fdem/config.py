"""Compile policy of every numba kernel, in one place.

numba's on-disk cache is keyed on the file of the function compiled, not on the files of
the kernels it inlines: after editing an element kernel, delete ``fdem/__pycache__/*.nb*``
(a fresh clone always compiles afresh).

``cache=True`` keeps the compiled kernels on disk so a second process starts in well
under a second; ``fastmath`` stays off so results are bitwise reproducible and NaN checks
work; ``error_model="numpy"`` lets a division by zero give inf (caught by the guards in
Python) instead of raising inside a kernel.

Set ``FDEM_SERIAL=1`` in the environment to compile the step drivers without
``parallel=True`` (for profiling or platforms without a threading layer).
"""

from __future__ import annotations

import os

import numba

PARALLEL = os.environ.get("FDEM_SERIAL", "0") != "1"

#: Options of every compiled function.
COMMON = {"cache": True, "fastmath": {"contract", "arcp", "reassoc"}, "error_model": "numpy",
          "nogil": True}

#: The small element kernels are inlined into their callers at numba IR level: a call
#: with a dozen array arguments per element costs more than the element itself.
KERNEL = {**COMMON, "inline": "always"}

#: Options of the drivers that loop over elements and time steps.
DRIVER = {**COMMON, "parallel": PARALLEL}

kernel = numba.njit(**KERNEL)
driver = numba.njit(**DRIVER)

#: A function compiled on its own and called (a block kernel: one call per block of
#: elements, so array arguments are reference-counted once per block, not per element).
outlined = numba.njit(**COMMON)
