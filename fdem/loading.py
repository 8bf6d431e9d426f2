"""Adaptive platen speed: fast on the elastic approach, slow through the peak.

The cohesive law is rate-independent, so the speed only sets how far the explicit
solution lies from the quasi-static one. That distance matters where the particle
softens, from the onset of damage through the first major peak, and hardly on the
elastic approach, where the response is linear and a fast platen only adds a small
kinetic energy. :class:`AdaptiveLoading` drives the platen at ``fast`` until the largest
QUADS measure of the intact cohesive elements (eq 3, 1 at onset) reaches ``onset``, at
the scene's ``platen_speed`` from there until the first major peak is found (its 20 %
drop, :func:`fdem.measures.first_major_peak`), and at ``post_peak`` after it (the stop
rule then only needs the post-peak drop). The criterion is checked between chunks of
steps (every history sample).

A change of speed from ``s`` to ``s'`` adds the affine increment of the velocity field
``dv = (0, -(s' - s) (y - y_b) / H)`` to every free node (and to the running mean
velocity the damping refers to), as the start does with ``initial_velocity="affine"``:
a platen that changed speed alone would send a stress wave ``rho c_p (s - s')`` (7 MPa
for 1 m/s in sandstone) into the particle. The kinetic energy the increment adds or
removes is work of the platens (an impulse): it is counted in the external work, and
kept apart in the history column ``speed_change_work``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InvalidInputError

__all__ = ["APPROACH", "PEAK", "POST_PEAK", "AdaptiveLoading"]

#: Phases of an adaptive run, in order.
APPROACH, PEAK, POST_PEAK = 0, 1, 2


@dataclass(frozen=True)
class AdaptiveLoading:
    """Platen-speed controller (see the module docstring).

    Parameters
    ----------
    fast : float
        Platen speed (m/s) of the elastic approach, until the onset criterion.
    onset : float
        QUADS measure (eq 3) of the most loaded intact cohesive element at which the
        platen slows to the scene's ``platen_speed``, in (0, 1]: 1 waits for the first
        onset of damage; 0.5 slows when the most loaded element carries ``sqrt(0.5)``
        (71 %) of its onset traction (the measure grows as the load squared).
    post_peak : float, optional
        Platen speed (m/s) once the first major peak is found; default ``fast``.
    """

    fast: float = 1.0
    onset: float = 0.8
    post_peak: float | None = None

    def __post_init__(self) -> None:
        for name in ("fast", "post_peak"):
            value = getattr(self, name)
            if value is None:
                continue
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidInputError(f"AdaptiveLoading.{name} must be a positive speed in "
                                        f"m/s, got {value!r}")
        if not (isinstance(self.onset, int | float) and 0.0 < self.onset <= 1.0):
            raise InvalidInputError(f"AdaptiveLoading.onset is a QUADS measure in (0, 1] "
                                    f"(1: the first onset of damage), got {self.onset!r}")

    def speeds(self, slow: float) -> tuple[float, float, float]:
        """Platen speed of each phase (APPROACH, PEAK, POST_PEAK) with ``slow`` the
        scene's ``platen_speed``."""
        after = self.fast if self.post_peak is None else self.post_peak
        return float(self.fast), float(slow), float(after)

    def describe(self) -> dict:
        return {"fast": self.fast, "onset": self.onset, "post_peak": self.post_peak}
