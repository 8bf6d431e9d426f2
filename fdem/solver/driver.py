"""A run: chunks of steps, the history sampled between them, the guards, the stop rule,
the adaptive speed; :func:`run` and :func:`crush` (see :mod:`fdem.solver`)."""

from __future__ import annotations

import dataclasses
import inspect
import logging
import math
import time

import numpy as np
from numba.core import event as numba_event

from shapes.progress import reporter

from ..errors import InstabilityError, InvalidInputError
from ..kernels.columns import (
    DAMAGE,
    FAILED,
    FORCE_BOTTOM,
    FORCE_TOP,
    IMPULSE_BOTTOM,
    IMPULSE_TOP,
    TIME,
    WORK,
)
from ..kernels.step import FAILURE_EVENT, NOT_FINITE, REBUILD
from ..loading import APPROACH, PEAK, POST_PEAK, peak_search_start
from ..post.measures import PEAK_WINDOW, first_major_peak
from ..result import HISTORY_COLUMNS, INTERNAL_COLUMNS, LIMITING_TERMS, Result
from ..scene import Scene, compression_scene, renamed_hint
from .state import State

__all__ = ["PEAK_IMBALANCE", "crush", "run"]

logger = logging.getLogger("fdem.solver")

# Energy terms on the right-hand side of the balance W_ext = (K' - K_0) + sum of these.
_BALANCE_TERMS = ("strain", "cohesive_elastic", "fracture_I", "fracture_II", "damping",
                  "contact", "friction", "fragment_contact", "fragment_friction", "ejected")


class _Snapshots:
    """States taken every ``scene.snapshot_strain`` of platen strain."""

    def __init__(self, scene: Scene, state: State) -> None:
        self.scene, self.state = scene, state
        self.interval = scene.recording.snapshot_strain * scene.height
        self.next = 0.0
        self.taken: dict[str, list] = {"time": [], "positions": [], "velocities": [],
                                       "damage": [], "failed": []}

    def take(self, force: bool = False) -> None:
        time = float(self.state.clock[TIME])
        displacement = self.state.displacement
        if not force and displacement < self.next:
            return
        self.next = displacement + self.interval
        self.taken["time"].append(time)
        self.taken["positions"].append(self.state.x.copy())
        self.taken["velocities"].append(self.state.v.copy())
        self.taken["damage"].append(self.state.state[:, DAMAGE].copy())
        self.taken["failed"].append(self.state.state[:, FAILED] != 0.0)

    def arrays(self) -> dict[str, np.ndarray]:
        return {f"snapshot_{name}": np.asarray(values) for name, values in self.taken.items()}


def _energy_floor(scene: Scene) -> float:
    """Energies below the strain energy at a uniform strain of 1e-6 are not resolved."""
    return 0.5 * scene.solid.plane_strain_modulus * 1e-12 * scene.area


def _balance_error(work: float, terms: dict[str, float], initial_kinetic: float,
                   floor: float) -> float:
    """``(|W_ext + C - (K' - K_0) - sum(terms)| + |C|) / max(W_ext, |K' - K_0| + sum |terms|,
    floor)``.

    ``C`` (``fragment_created``) is the energy of fragment-contact pairs that a rebuilt
    candidate list took in (or dropped) while they overlapped: the scheme's own balance
    includes it, and it counts as error of the contact model.
    """
    created = terms.get("fragment_created", 0.0)
    kinetic = terms["kinetic"] + terms["kinetic_shadow"] - initial_kinetic
    accounted = kinetic + sum(terms[name] for name in _BALANCE_TERMS)
    scale = max(abs(work), abs(kinetic) + sum(abs(terms[name]) for name in _BALANCE_TERMS),
                floor)
    return (abs(work + created - accounted) + abs(created)) / scale


def _limiting(step) -> str:
    """The term that limits ``step`` (:data:`fdem.result.LIMITING_TERMS`)."""
    return "platen resolution" if step.resolved else step.limiting


def _past_peak(history: dict, fraction: float, start: int) -> bool:
    """True once the smoothed mean force is down to ``fraction`` of the first major peak
    (searched from sample ``start``)."""
    force = 0.5 * (np.asarray(history["force_top"]) + np.asarray(history["force_bottom"]))
    peak = first_major_peak(force, start=start)
    if not peak.found:
        return False
    tail = force[-PEAK_WINDOW:].mean()
    return bool(tail <= fraction * peak.force)


def run(scene: Scene, progress=None) -> Result:
    """Run ``scene`` until its stop rule; return the :class:`Result`.

    Parameters
    ----------
    progress : bool or callable, optional
        True: a bar with the time left on stderr (when it is a terminal, see
        :mod:`shapes.progress`); a callable is called as ``progress(fraction)`` after every
        chunk, ``fraction`` in [0, 1] of the displacement (or step) limit.

    Raises
    ------
    InstabilityError
        If the state becomes non-finite, a triangle inverts, or the relative energy
        balance error exceeds ``scene.numerics.energy_tolerance``.
    """
    if not isinstance(scene, Scene):
        raise InvalidInputError(f"scene must be an fdem.Scene (fdem.compression_scene builds "
                                f"one), got {type(scene).__name__}")
    compiling = _CompileClock()
    update, close = reporter(progress, 100.0, "crush", "% of travel")
    if progress is True:  # the bar counts per cent of the platen travel
        bar, update = update, lambda fraction: bar(round(100.0 * fraction, 1))
    try:
        with numba_event.install_listener("numba:compile", compiling):
            result = _run(scene, update, compiling)
    finally:
        close()
    return dataclasses.replace(result, compile_time=compiling.seconds)


class _CompileClock(numba_event.Listener):
    """Seconds numba has spent compiling (outermost ``numba:compile`` events), so far."""

    def __init__(self) -> None:
        self.seconds, self._depth, self._start = 0.0, 0, 0.0

    def on_start(self, event) -> None:
        if self._depth == 0:
            self._start = time.perf_counter()
        self._depth += 1

    def on_end(self, event) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._start


def _run(scene: Scene, progress, compiling: _CompileClock) -> Result:
    """:func:`run`; the time ``compiling`` counts is kept out of the wall time."""
    step = scene.time_step
    dt = step.dt
    state = State(scene)
    limit = scene.stop.displacement_limit(scene.height)
    max_steps = scene.stop.max_steps
    history = {name: [] for name in (*HISTORY_COLUMNS, *INTERNAL_COLUMNS)}
    adaptive = scene.loading.adaptive
    speeds = None if adaptive is None else adaptive.speeds(scene.loading.speed)
    phase = PEAK if speeds is None else APPROACH
    # the first sample of the peak search (None while an adaptive run is not yet settled
    # at its slow speed, fdem.loading)
    start = 0 if speeds is None else None

    def schedule(steps: int) -> tuple[int | None, int]:
        """The step count at which the displacement limit is reached at the current speed
        and step, and the chunk: about ``history_points`` samples up to the limit, and,
        until the first major peak is found, at least one per ``history_strain`` of platen
        strain so that the peak is resolved even when the limit is far beyond it."""
        nonlocal scheduled_dt
        scheduled_dt = dt
        speed = state.speed
        target = None
        if math.isfinite(limit):
            target = steps + math.ceil((limit - state.displacement) / (speed * dt))
        if max_steps is not None:
            target = min(target or max_steps, max_steps)
        total = math.ceil(limit / (speed * dt)) if math.isfinite(limit) else target
        if max_steps is not None:
            total = min(total, max_steps)
        coarse = math.ceil(total / scene.recording.history_points)
        if peak_found:
            return target, max(1, coarse)
        fine = scene.recording.history_strain * scene.height / (speed * dt)
        return target, max(1, min(coarse, math.ceil(fine)))

    scheduled_dt = dt
    # once the first major peak is found the samples need not resolve it: history_points
    # alone sets them (a crushing phase to 15 % strain is 15000 samples at 1e-5)
    peak_found = False
    since = [0.0, 0.0, 0.0]  # time and platen impulses of the sample before

    def record() -> dict[str, float]:
        terms = state.energies(scene)
        work = float(state.clock[WORK])
        terms["energy_error"] = _balance_error(work, terms, state.initial_kinetic, floor)
        t = float(state.clock[TIME])
        impulses = [float(state.clock[IMPULSE_TOP]), float(state.clock[IMPULSE_BOTTOM])]
        if t > since[0]:
            # the mean force over the interval since the sample before (impulse / time)
            top, bottom = ((j - j0) / (t - since[0]) for j, j0 in zip(impulses, since[1:],
                                                                         strict=True))
        else:
            top, bottom = float(state.clock[FORCE_TOP]), float(state.clock[FORCE_BOTTOM])
        since[:] = [t, *impulses]
        sample = {"time": t, "displacement": state.displacement,
                  "platen_speed": state.speed, "speed_change_work": state.speed_change_work,
                  "force_top": top, "force_bottom": bottom,
                  "external_work": work, **terms, "steps": steps, "dt": dt,
                  "dt_limit": state.step.limit,
                  "dt_limiting": LIMITING_TERMS.index(_limiting(state.step)),
                  **state.fragment_measures(scene)}
        for name, value in sample.items():
            history[name].append(value)
        return sample

    snapshots = _Snapshots(scene, state) if "snapshots" in scene.recording.outputs else None
    floor = _energy_floor(scene)
    # leapfrog kinetic energy of the start, m v_{-1/2} . v_{1/2} / 2
    state.dt = dt
    state.initial_kinetic = 0.5 * float(scene.masses @ (state.v**2).sum(axis=1)) - (
        0.125 * dt * dt * float(scene.masses @ (state.a**2).sum(axis=1)))
    steps = 0
    record()
    if snapshots is not None:
        snapshots.take(force=True)
    target, chunk = schedule(steps)
    reason = None
    wall, compiled_before = time.perf_counter(), compiling.seconds
    # the run's time by part, numba's compilation left out (Result.timings)
    spent = {"steps": 0.0, "contact_search": 0.0}

    def timed(part, call, *args):
        start, compiled = time.perf_counter(), compiling.seconds
        try:
            return call(*args)
        finally:
            spent[part] += (time.perf_counter() - start) - (compiling.seconds - compiled)

    if state.fragments:
        timed("contact_search", state.rebuild_contact, scene)
    while reason is None:
        n = min(chunk, target - steps)
        status, done = timed("steps", state.advance, scene, n, dt, scene.stop.first_failure)
        steps += done
        # a failure (or motion beyond the skin) changes the fragment contact's candidates:
        # rebuild them and finish the chunk before the next sample
        while status in (FAILURE_EVENT, REBUILD) and state.fragments and not (
                status == FAILURE_EVENT and scene.stop.first_failure):
            timed("contact_search", state.rebuild_contact, scene)
            if state.step.dt < dt:
                # freed faces met the platens' rows: the stable step fell (a user's step
                # stays as given, state.step.dt is that step then)
                state.set_dt(scene, state.step.dt)
                dt = state.step.dt
                status = 0
                break
            if done >= n:
                status = 0
                break
            n -= done
            status, done = timed("steps", state.advance, scene, n, dt,
                                 scene.stop.first_failure)
            steps += done
        sample = record()
        if status == NOT_FINITE:
            raise InstabilityError("the state became non-finite", step=steps, dt=dt,
                                   dt_limit=state.step.limit)
        if sample["min_jacobian"] <= 0.0:
            raise InstabilityError("a triangle inverted", step=steps, dt=dt,
                                   dt_limit=state.step.limit,
                                   energy_balance_error=sample["energy_error"])
        tolerance = scene.numerics.energy_tolerance
        if sample["energy_error"] > tolerance:
            raise InstabilityError(
                f"the energy balance error exceeded {tolerance:g}", step=steps,
                dt=dt, dt_limit=state.step.limit, energy_balance_error=sample["energy_error"])
        if start is None:
            start = peak_search_start(history["time"], history["platen_speed"], scene)
        if not peak_found and start is not None and first_major_peak(
                0.5 * (np.asarray(history["force_top"]) + np.asarray(history["force_bottom"])),
                start=start).found:
            peak_found = True
            target, chunk = schedule(steps)
        if status == FAILURE_EVENT:
            reason = "first_failure"
        elif (start is not None and scene.stop.post_peak is not None
              and _past_peak(history, scene.stop.post_peak, start)):
            reason = "post_peak"
        elif steps >= target:
            reason = ("max_steps" if max_steps is not None and steps >= max_steps
                      and state.displacement < limit * (1.0 - 1e-12) else "displacement")
        elif phase == APPROACH and state.onset_measure() >= adaptive.onset:
            phase = PEAK
        elif phase == PEAK and speeds is not None and peak_found:
            phase = POST_PEAK
        if speeds is not None and reason is None and state.speed != speeds[phase]:
            state.set_speed(scene, speeds[phase])
            target, chunk = schedule(steps)
        elif reason is None and dt != scheduled_dt:
            target, chunk = schedule(steps)
        if snapshots is not None:
            snapshots.take(force=reason is not None)
        if progress is not None:
            progress(min(1.0, max(state.displacement / limit if math.isfinite(limit) else 0.0,
                                  steps / max_steps if max_steps else 0.0)))
    wall = time.perf_counter() - wall - (compiling.seconds - compiled_before)
    spent["other"] = max(0.0, wall - spent["steps"] - spent["contact_search"])
    arrays = {name: np.asarray(values, dtype=np.float64) for name, values in history.items()}
    for name in INTERNAL_COLUMNS:
        arrays.pop(name)
    extra = {"final_positions": state.x.copy(), "failure_time": state.failure_time}
    if "final_state" in scene.recording.outputs:
        extra.update(positions=state.x.copy(), velocities=state.v.copy())
    if snapshots is not None:
        extra.update(snapshots.arrays())
    logger.info("run: %d steps of %.3g s in %.3g s, energy error %.2g, stop %s", steps, dt,
                wall, float(arrays["energy_error"].max()), reason)
    result = Result(
        history=arrays, energy_balance_error=float(arrays["energy_error"].max()), dt=step.dt,
        dt_limit=step.limit, dt_limiting=_limiting(step), steps=steps,
        wall_time=wall,
        stop_reason=reason, damage=state.state[:, DAMAGE].copy(),
        failed=state.state[:, FAILED] != 0.0, stiffness_ratio=scene.stiffness_ratio,
        max_penetration=float(arrays["max_penetration"].max()), scene=scene, state=extra,
        timings=spent)
    if result.peak_imbalance > PEAK_IMBALANCE:
        logger.warning(
            "the platens carry %.3g and %.3g N/m at the first major peak (imbalance %.2f): "
            "the peak is dynamic or a contact spike, not a quasi-static strength; lower the "
            "platen speed or the platen penalty", result.history["force_top"][result.peak.index],
            result.history["force_bottom"][result.peak.index], result.peak_imbalance)
    return result


#: Top-bottom imbalance of the platen forces at the peak above which a run warns.
PEAK_IMBALANCE = 0.05

_SCENE_OPTIONS = frozenset(inspect.signature(compression_scene).parameters) - {"particle"}


def crush(particle, *args, progress=None, **options) -> Result:
    """Build :func:`compression_scene` from ``particle``, ``args`` (material, mesh size) and
    ``options`` and :func:`run` it."""
    unknown = sorted(set(options) - _SCENE_OPTIONS)
    if unknown:
        raise InvalidInputError(f"unknown option {unknown[0]!r}{renamed_hint(unknown[0])}; "
                                f"allowed: {sorted(_SCENE_OPTIONS)}")
    return run(compression_scene(particle, *args, **options), progress=progress)

