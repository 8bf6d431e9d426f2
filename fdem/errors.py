"""Exceptions raised by :mod:`fdem`.

Bad input is reported with subclasses of :class:`ValueError`, so callers that only know
the standard library can still catch it; failures inside a third-party engine (gmsh)
that are not the caller's fault are :class:`MeshingError`. :class:`InvalidContourError`
and :class:`DamagedFileError` are also the :mod:`shapes` exceptions of the same names,
so one ``except`` catches a bad contour or file whichever package found it.
"""

from __future__ import annotations

from shapes import errors as _shapes

__all__ = [
    "DamagedFileError",
    "FdemError",
    "InvalidInputError",
    "InvalidContourError",
    "InvalidMeshError",
    "InadmissibleLawError",
    "InstabilityError",
    "MeshingError",
    "UnstableTimeStepError",
]


class FdemError(Exception):
    """Base class of every exception raised on purpose by :mod:`fdem`."""


class InvalidInputError(FdemError, ValueError):
    """An argument is malformed or out of its domain."""


class InvalidContourError(InvalidInputError, _shapes.InvalidContourError):
    """A particle contour cannot be meshed (open, self-intersecting, non-finite, ...)."""


class DamagedFileError(FdemError, _shapes.DamagedFileError):
    """A file is missing, empty, truncated, corrupted, of another kind or of another version
    (the message names the path and what is wrong)."""


class InvalidMeshError(InvalidInputError):
    """Mesh arrays are inconsistent (bad shapes, indices, degenerate or folded triangles)."""


class MeshingError(FdemError, RuntimeError):
    """gmsh failed on an input that passed validation."""


class InadmissibleLawError(InvalidInputError):
    """A cohesive law whose softening branch does not exist (delta_f <= delta_0)."""


class UnstableTimeStepError(InvalidInputError):
    """A requested time step is above the stable limit and was not forced."""


class InstabilityError(FdemError, RuntimeError):
    """An explicit run went unstable: non-finite state, inverted triangle or energy drift.

    Attributes
    ----------
    step : int
        Time step at which the run was stopped.
    dt, dt_limit : float
        Time step used and the stable limit estimated for the scene (s).
    reason : str
        What tripped the guard.
    energy_balance_error : float
        Relative energy balance error when the run was stopped (nan if not computed).
    """

    def __init__(self, reason: str, *, step: int, dt: float, dt_limit: float,
                 energy_balance_error: float = float("nan")) -> None:
        self.reason = reason
        self.step = int(step)
        self.dt = float(dt)
        self.dt_limit = float(dt_limit)
        self.energy_balance_error = float(energy_balance_error)
        super().__init__(
            f"{reason} at step {self.step} (dt = {self.dt:.4g} s, stable limit "
            f"{self.dt_limit:.4g} s, dt / limit = {self.dt / self.dt_limit:.3g}, energy balance "
            f"error {self.energy_balance_error:.3g}); lower the time step (safety factor below 1) "
            "or the penalty stiffnesses"
        )
