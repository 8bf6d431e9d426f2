"""Adaptive platen speed: fast on the elastic approach, slow through the peak.

The cohesive law is rate-independent, so the speed only sets how far the explicit
solution lies from the quasi-static one. The premise of this controller is that the
distance matters where the particle softens, from the onset of damage through the first
major peak, and hardly on an elastic approach. It holds for the disc; it does not hold
for irregular particles, which seat, slide on frictional platens and chip corners on the
approach, all path-dependent (``python -m studies accuracy``, ``docs/validation/accuracy``: no
controller tried beat the best constant speed at 2 % error on the Table 2 particles, and
:func:`studies.verification.accuracy.adaptive_ceiling` bounds what any can save from the constant
runs' histories).
:class:`AdaptiveLoading` drives the platen at ``fast`` until the largest
QUADS measure of the intact cohesive elements (eq 3, 1 at onset) reaches ``onset``, at
the loading's ``speed`` from there until the first major peak is found (its 20 %
drop, :func:`fdem.post.measures.first_major_peak`), and at ``post_peak`` after it (the stop
rule then only needs the post-peak drop). The criterion is checked between chunks of
steps (every history sample).

A change of speed from ``s`` to ``s'`` adds the affine increment of the velocity field
``dv = (0, -(s' - s) (y - y_b) / H)`` to every free node (and to the running mean
velocity the damping refers to), as the start does with ``Loading.initial_velocity="affine"``:
a platen that changed speed alone would send a stress wave ``rho c_p (s - s')`` (7 MPa
for 1 m/s in sandstone) into the particle. The kinetic energy the increment adds or
removes is work of the platens (an impulse): it is counted in the external work, and
kept apart in the history column ``speed_change_work``.

The increment removes the affine part of the fast approach's motion, not its dynamic
part: an irregular particle at 1 m/s can carry a top force well above the bottom one
(``docs/validation/measurements.md``).
That excess relaxes once the platen is slow, and its fall must not be read as a peak:
the first major peak (and so the post-peak stop and the return to the fast speed) is
searched only from ``settle`` periods ``2 H / c_p`` of the first compressional mode
after the switch (:func:`peak_search_start`; damping 0.1 of critical takes the first
mode down by ``exp(-pi)`` in five). The approach must also end before any damage, so
``onset`` below 1 leaves a margin for the dynamic excess.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError

__all__ = ["APPROACH", "PEAK", "POST_PEAK", "AdaptiveLoading", "peak_search_start"]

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
        platen slows to the loading's ``speed``, in (0, 1]: 1 waits for the first
        onset of damage; 0.5 slows when the most loaded element carries ``sqrt(0.5)``
        (71 %) of its onset traction (the measure grows as the load squared).
    post_peak : float, optional
        Platen speed (m/s) once the first major peak is found; default ``fast``.
    settle : float
        Periods ``2 H / c_p`` after the switch to the slow speed before the peak search
        starts. A peak within them is not searched: in the accuracy study 1 lost fewer
        peaks than the default 5 (docs/validation/measurements.md, *Error against run time*).
    """

    fast: float = 1.0
    onset: float = 0.5
    post_peak: float | None = None
    settle: float = 5.0

    def __post_init__(self) -> None:
        for name in ("fast", "post_peak"):
            value = getattr(self, name)
            if value is None:
                continue
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidInputError(f"AdaptiveLoading.{name} must be a positive speed in "
                                        f"m/s, got {value!r}")
        if not (isinstance(self.settle, int | float) and math.isfinite(self.settle)
                and self.settle >= 0):
            raise InvalidInputError(f"AdaptiveLoading.settle is a number of periods >= 0, "
                                    f"got {self.settle!r}")
        if not (isinstance(self.onset, int | float) and 0.0 < self.onset <= 1.0):
            raise InvalidInputError(f"AdaptiveLoading.onset is a QUADS measure in (0, 1] "
                                    f"(1: the first onset of damage), got {self.onset!r}")

    def speeds(self, slow: float) -> tuple[float, float, float]:
        """Platen speed of each phase (APPROACH, PEAK, POST_PEAK) with ``slow`` the
        loading's ``speed``."""
        after = self.fast if self.post_peak is None else self.post_peak
        return float(self.fast), float(slow), float(after)

    def describe(self) -> dict:
        return {"fast": self.fast, "onset": self.onset, "post_peak": self.post_peak,
                "settle": self.settle}


def peak_search_start(time, speeds, scene) -> int | None:
    """First history sample from which the first major peak is searched: 0 at constant
    speed; for adaptive loading the first sample ``settle`` periods ``2 H / c_p`` after
    the switch to the slow speed, None before that (``time`` and ``speeds`` are the
    history's time and platen speed columns)."""
    adaptive = scene.loading.adaptive
    if adaptive is None:
        return 0
    speeds = np.asarray(speeds)
    slow = np.flatnonzero(speeds == scene.loading.speed)
    if not slow.size:
        return None
    time = np.asarray(time)
    switch = time[max(int(slow[0]) - 1, 0)]
    settled = np.flatnonzero(time >= switch + adaptive.settle * scene.fundamental_period)
    return int(settled[0]) if settled.size else None
