"""Running a sweep: libraries, cases on a backend, the table appended case by case."""

from __future__ import annotations

import contextlib
import json
import logging
import math
import numbers
import os
import sys
import time
import zlib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np

import fdem

from ..backends import DaskCluster, LocalProcesses, Serial, drive
from ..libraries import write_libraries
from .definition import Case, Sweep
from .table import TABLE, _Table, _write_atomic, column_of
from .worker import RECORDED_ERRORS, _error_text, _premeshed, _run_case

try:  # a lock against two sweeps writing to one folder; POSIX only
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

__all__ = ["LIBRARIES", "RESULTS", "SweepSummary", "TextProgress", "run_sweep",
           "summary_by_group"]

log = logging.getLogger(__name__)

RESULTS = "results"
LIBRARIES = "libraries"
DESCRIPTION = "sweep.json"

class SweepSummary(NamedTuple):
    """What :func:`run_sweep` did."""

    table: Path  # the results table
    cases: int  # cases in the sweep
    run: int  # cases run by this call
    skipped: int  # cases found in the table already
    failed: int  # rows with an error, in the whole table
    wall_time: float  # seconds of this call


class TextProgress:
    """Progress of a sweep on a stream (stderr): cases done, failed, time left.

    On a terminal a bar (tqdm) with the time left from the cases run so far (cases found
    done say nothing of the speed); elsewhere, for a log, one line per finished case.
    """

    def __init__(self, stream=None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.start = time.perf_counter()
        self.first = None
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.bar = None
        self.failed = 0

    def __call__(self, done: int, total: int, row: Mapping | None) -> None:
        now = time.perf_counter()
        if self.first is None:
            self.first = (done, now)
        failed = f" ({row['case_id']} failed)" if row and row.get("error") else ""
        self.failed += bool(failed)
        if self.tty:
            if self.bar is None:
                from tqdm import tqdm

                self.bar = tqdm(total=total, initial=done, desc="sweep", unit="case",
                                file=self.stream, dynamic_ncols=True)
            self.bar.update(done - self.bar.n)
            if self.failed:
                self.bar.set_postfix(failed=self.failed)
            if done == total:
                self.bar.close()
            return
        finished, since = done - self.first[0], now - self.first[1]
        left = (f", {_clock(since / finished * (total - done))} left" if finished and
                done < total else "")
        if row is not None or done == total:
            self.stream.write(f"sweep: {done}/{total} cases, {_clock(now - self.start)}{left}"
                              f"{failed}\n")
            self.stream.flush()


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600:d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


@contextlib.contextmanager
def _locked(out: Path):
    with open(out / ".lock", "a") as handle:
        if fcntl is not None:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise RuntimeError(f"another sweep is writing to {out}; wait for it or use "
                                   "another output folder") from None
        yield


def _check_description(out: Path, sweep: Sweep) -> None:
    path = out / DESCRIPTION
    description = json.loads(json.dumps(sweep.describe()))
    if path.exists():
        try:
            stored = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, ValueError) as error:
            raise fdem.DamagedFileError(f"{path} cannot be read ({error}): move {out} away "
                                        "or use another output folder") from None
        if not isinstance(stored, dict):
            raise fdem.DamagedFileError(f"{path} is not a sweep description")
        if stored != description:
            changes = "; ".join(
                f"{key}: {_short(stored.get(key))} -> {_short(description.get(key))}"
                for key in sorted({*stored, *description})
                if stored.get(key) != description.get(key))
            raise fdem.InvalidInputError(
                f"{out} holds another sweep (recorded in {path}); what changed: {changes}. "
                f"To resume, give the sweep it was started with; to start afresh, delete "
                f"{out} (or move it away) or give another output folder (--out)")
        return
    _write_atomic(path, (json.dumps(description, indent=1) + "\n").encode())


def _short(value, width: int = 60) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= width else text[:width - 3] + "..."


def _libraries(folder: Path, sweep: Sweep) -> dict:
    libraries = write_libraries(folder, sweep.groups, n=sweep.n, tolerance=sweep.tolerance,
                                figures=False, reading=sweep.reading)
    for group in sweep.groups:
        library = libraries[group.name]
        if (library.parameters.get("seed") != group.seed
                or not np.array_equal(library.targets, group.targets)):
            raise fdem.InvalidInputError(f"{folder}: the library of {group.name} was generated for "
                             f"targets {tuple(library.targets)} with seed "
                             f"{library.parameters.get('seed')}, not {group.targets} with seed "
                             f"{group.seed}; delete it or use another output folder")
    return libraries


def _inputs(case: Case, library) -> dict:
    i = case.particle
    measured = library.measured[i]
    row = {
        "case_id": case.case_id, "group": case.group.name, "design": case.group.design,
        "EI_target": case.group.EI,
        "Rd_target": case.group.Rd, "Rg_target": case.group.Rg,
        "library_seed": library.parameters["seed"],
        "tolerance": library.parameters["tolerance"], "rg_reading": library.reading,
        "particle": i,
        "phase_seed": int(library.phase_seeds[i]), "EI": measured[0], "Rd": measured[1],
        "Rg": measured[2], "setting": case.setting,
    }
    row.update({column_of(key): value for key, value in case.solver.items()})
    return row


def run_sweep(sweep: Sweep, out, *, workers: int | None = None, scheduler: str | None = None,
              client=None, progress=True) -> SweepSummary:
    """Run (or resume) ``sweep`` into the folder ``out``.

    Parameters
    ----------
    sweep : Sweep
    out : path
        Output folder: ``libraries/``, ``results.csv``, ``results/``, ``sweep.json``.
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``); 0 runs the cases in this
        process, one after the other.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``): run there instead.
    client : distributed.Client, optional
        A Dask client to run on instead (not closed here).
    progress : bool or callable
        True: :class:`TextProgress` on stderr; a callable is called as
        ``progress(done, total, row)`` after each case (``row`` None at the start).

    Returns
    -------
    SweepSummary

    Raises
    ------
    fdem.InvalidInputError
        If a solver setting is refused by :meth:`Sweep.validate` (nothing is written
        then), or ``out`` holds another sweep.
    fdem.DamagedFileError
        If ``out`` holds a damaged table or sweep description.
    RuntimeError
        If another sweep is writing to ``out``.

    Notes
    -----
    Local workers are started with "spawn", which imports the caller's main module again:
    a script that calls this needs the ``if __name__ == "__main__":`` guard.
    """
    if not isinstance(sweep, Sweep):
        raise fdem.InvalidInputError(
            f"sweep must be a studies.sweep.Sweep, got {type(sweep).__name__}")
    if scheduler is not None and client is not None:
        raise fdem.InvalidInputError("give a scheduler address or a client, not both")
    if workers is not None and (scheduler is not None or client is not None):
        raise fdem.InvalidInputError(
            "workers sets local processes; on a Dask cluster its own workers "
            "run the cases: give workers or a scheduler/client, not both")
    if workers is not None and (not isinstance(workers, numbers.Integral) or workers < 0):
        raise fdem.InvalidInputError(f"workers must be an integer >= 0, got {workers!r}")
    start = time.perf_counter()
    sweep.validate()  # before anything is written or generated
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / RESULTS).mkdir(exist_ok=True)
    report = TextProgress() if progress is True else (progress or None)

    def reported(row) -> None:
        if report is not None:
            report(len(table.done), sweep.n_cases, row)

    with _locked(out):
        _check_description(out, sweep)
        libraries = _libraries(out / LIBRARIES, sweep)
        table = _Table(out / TABLE)
        try:
            skipped = len(table.done)
            pending = [case for case in sweep.cases() if case.case_id not in table.done]
            reported(None)
            if pending:
                if scheduler is not None or client is not None:
                    backend = DaskCluster(scheduler, client)
                elif workers == 0:
                    backend = Serial()
                else:
                    backend = LocalProcesses(min(workers or os.cpu_count() or 1, len(pending)))
                _drive(backend, pending, libraries, out, table, reported)
            failed = table.failed
        finally:
            table.close()
    return SweepSummary(out / TABLE, sweep.n_cases, sweep.n_cases - skipped, skipped,
                        failed, time.perf_counter() - start)


def _drive(backend, cases: Iterable[Case], libraries: dict, out: Path, table: _Table,
           report) -> None:
    """Run ``cases`` on ``backend`` (:func:`studies.backends.drive`); record each one as it
    finishes."""

    def record(case: Case, outcome: dict) -> None:
        row = _inputs(case, libraries[case.group.name])
        row.update(outcome["measures"])
        row["error"] = outcome["error"]
        if outcome["result"] is not None:
            # the result file first: a row in the table always has its file
            _write_atomic(out / RESULTS / case.file_name, outcome["result"])
            row["result_file"] = f"{RESULTS}/{case.file_name}"
            row["result_crc32"] = f"{zlib.crc32(outcome['result']):08x}"
        table.append(row)
        report(row)

    def tasks():
        for case in cases:
            library = libraries[case.group.name]
            task = {"case_id": case.case_id, "settings": dict(case.settings),
                    "contour": np.array(library.contours[case.particle])}
            if backend.premesh:
                try:
                    task = _premeshed(task)
                except RECORDED_ERRORS as error:
                    record(case, {"measures": {}, "error": _error_text(error), "result": None})
                    continue
            yield case, _run_case, task

    def finished(case: Case, future) -> None:
        try:
            outcome = future.result()
        except Exception as error:
            raise RuntimeError(f"case {case.case_id} raised {_error_text(error)} (not "
                               "a failure a row records: a bug, or a worker that "
                               "died); the rows written so far are kept") from error
        record(case, outcome)

    drive(backend, tasks(), finished)


def summary_by_group(rows: Iterable[Mapping]) -> list[dict]:
    """Per group (in order of appearance): cases, failed, fracture peaks, mean crushing
    strength of the fracture peaks (Pa), mean fragments, largest energy balance error."""
    groups: dict[str, list] = {}
    needed = ("group", "error", "crushing_strength", "peak_is_fracture", "n_fragments",
              "energy_balance_error")
    for row in rows:
        missing = [column for column in needed if column not in row]
        if missing:
            raise fdem.InvalidInputError(f"a row lacks the columns {missing}: give the rows "
                                         "of read_table")
        groups.setdefault(row["group"], []).append(row)
    summary = []
    for name, members in groups.items():
        ok = [r for r in members if not r["error"]]
        peaks = [r["crushing_strength"] for r in ok if r["peak_is_fracture"]]
        summary.append({
            "group": name, "cases": len(members), "failed": len(members) - len(ok),
            "fracture_peaks": len(peaks),
            "mean_strength": float(np.mean(peaks)) if peaks else math.nan,
            "mean_fragments": float(np.mean([r["n_fragments"] for r in ok])) if ok
            else math.nan,
            "max_energy_error": max((r["energy_balance_error"] for r in ok), default=math.nan),
        })
    return summary

