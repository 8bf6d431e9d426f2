"""One case of a sweep in a worker, and the backends that run cases: in this process, on
local worker processes, on a Dask cluster."""

from __future__ import annotations

import logging
import tempfile
from pathlib import Path

import numba
import numpy as np

import fdem

from .options import completed, crush_settings

__all__ = ["MEASURE_UNITS", "RECORDED_ERRORS", "measures"]

log = logging.getLogger(__name__)

#: Exceptions of a case that are recorded in its row (the sweep goes on); any other
#: exception is a bug and stops the sweep (the rows written so far are kept).
RECORDED_ERRORS = (fdem.FdemError, ValueError, ArithmeticError)

#: Unit of each of :func:`measures` (per unit thickness in 2D; "" for counts and flags).
MEASURE_UNITS = {
    "peak_force": "N/m", "crushing_strength": "Pa", "brazilian_strength": "Pa",
    "displacement_at_peak": "m", "strain_at_peak": "", "peak_is_fracture": "",
    "n_fragments": "", "elastic_energy_at_peak": "J/m", "fractal_dimension_intact": "",
    "fractal_dimension_broken": "", "energy_balance_error": "relative", "dt": "s",
    "steps": "", "n_triangles": "", "wall_time": "s", "compile_time": "s",
    "stop_reason": "",
}


def measures(result) -> dict:
    """The measures of a run that a sweep records (the columns of the same names).

    ``peak_force`` (N/m), ``crushing_strength`` and ``brazilian_strength`` (Pa),
    ``displacement_at_peak`` (m), ``strain_at_peak``, ``peak_is_fracture``,
    ``n_fragments``, ``elastic_energy_at_peak`` (J/m), the fractal dimensions of the
    particle intact and broken, ``energy_balance_error``, ``dt`` (s), ``steps``,
    ``n_triangles``, ``wall_time`` (s, the run only), ``compile_time`` (s, numba
    compiling kernels) and ``stop_reason``.
    """
    if not isinstance(result, fdem.Result):
        raise fdem.InvalidInputError(f"result must be an fdem.Result, got "
                                     f"{type(result).__name__}")
    return {
        "peak_force": result.peak_force,
        "crushing_strength": result.crushing_strength,
        "brazilian_strength": result.brazilian_strength,
        "displacement_at_peak": result.displacement_at_peak,
        "strain_at_peak": result.strain_at_peak,
        "peak_is_fracture": result.peak_is_fracture,
        "n_fragments": result.n_fragments,
        "elastic_energy_at_peak": result.elastic_energy_at_peak,
        "fractal_dimension_intact": result.fractal_dimension_intact,
        "fractal_dimension_broken": result.fractal_dimension_broken,
        "energy_balance_error": result.energy_balance_error,
        "dt": result.dt,
        "steps": result.steps,
        "n_triangles": result.scene.n_triangles,
        "wall_time": result.wall_time,
        "compile_time": result.compile_time,
        "stop_reason": result.stop_reason,
    }


def _error_text(error: BaseException) -> str:
    return f"{type(error).__name__}: {error}"


def _run_case(task: dict) -> dict:
    """Crush one particle; return its measures and result file bytes, or its error.

    Runs in a worker: numba on one thread (restored afterwards, for a caller in-process).
    The result file travels back as bytes because only the parent writes to the output
    folder (a Dask worker may not even see it).
    """
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        if "contour" in task:
            particle = task["contour"]
        else:
            particle = fdem.TriMesh(task["points"], task["triangles"], size=task["size"])
        result = fdem.crush(particle, **crush_settings(task["settings"]))
        values = measures(result)
        with tempfile.TemporaryDirectory() as folder:
            blob = result.save(Path(folder) / "result.npz").read_bytes()
        return {"measures": values, "error": "", "result": blob}
    except RECORDED_ERRORS as error:
        log.info("case %s failed: %s", task["case_id"], _error_text(error))
        return {"measures": {}, "error": _error_text(error), "result": None}
    finally:
        numba.set_num_threads(threads)


def _premeshed(task: dict) -> dict:
    """The task with the particle meshed here, as :func:`fdem.compression_scene` would."""
    settings = completed(task["settings"])
    mesh = fdem.mesh_contour(task["contour"], settings["mesh_size"],
                             **(settings["mesh_options"] or {}))
    meshed = {k: v for k, v in task.items() if k != "contour"}
    meshed.update(points=np.asarray(mesh.points), triangles=np.asarray(mesh.triangles),
                  size=mesh.size)
    return meshed
