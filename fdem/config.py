"""Compile policy of every numba kernel, in one place.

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

#: Options of the small element kernels (inlined into the drivers).
KERNEL = {"cache": True, "fastmath": False, "error_model": "numpy", "nogil": True}

#: Options of the drivers that loop over elements and time steps.
DRIVER = {**KERNEL, "parallel": PARALLEL}

kernel = numba.njit(**KERNEL)
driver = numba.njit(**DRIVER)
