"""Numerical stability suite: stiff penalties, extreme materials, shapes, sizes and speeds.

``python -m studies stability [--reduced] [--out FOLDER] [--cases NAME ...]`` crushes one
particle per case (:data:`CASES`) and prints one row per case: the outcome, the energy
balance error, the time step and its limit, steps, wall time, the first major peak and
crushing strength, fragments, failed faces, the deepest platen and fragment penetrations
over the mesh size and a note; with ``--out`` it writes ``stability.csv`` and
``table.md``. ``--dt-scan FACTOR ...`` instead runs ``--cases`` (default: the reference
disc) at forced time steps of FACTOR x the computed limit and prints how each run ends.

Pass rule (:func:`judge`). A case expected to complete must finish with an energy balance
error below 1 % (2 % once a cohesive face has failed), a finite history, a first major
peak ``F' > 0`` with a finite strength, and measures that make physical sense: the peak
carried by both platens (``|F_top - F_bottom| / (F_top + F_bottom)`` at most
:data:`PEAK_IMBALANCE`, except for the fast platen), platen and fragment penetrations
below the mesh size h and no element edge longer than :data:`MAX_EDGE_RATIO` h. A case
expected to be refused must raise the expected :mod:`fdem.errors` type with a message
that names the problem and what to change (:attr:`Case.message`). A case that crashes or
runs past its time budget is recorded as failed and the suite goes on.

Sizes: the full suite crushes 50 mm particles at 1 mm, the size pair (1 mm and 1 m) at
d/h = 50; ``--reduced`` crushes 10 mm particles at 1 mm and the pair at d/h = 10. The top
platen moves at 0.1 m/s (:data:`PLATEN_SPEED`, passed explicitly) but in the fast case;
the other settings are the package defaults. Stops:
the default (:data:`fdem.scene.DEFAULT_STOP`: the smoothed force down to half the first
major peak, or 5 % platen strain), 25 % strain for the size pair (:data:`PAIR_STOP`) and
0.2 % for the run that must go unstable (:data:`SHORT_STOP`).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import fdem
from fdem import errors

from .cases import (
    CASE_NAMES,
    CASES,
    COLUMNS,
    ENERGY_LIMIT,
    FRACTURE_ENERGY_LIMIT,
    MAX_EDGE_RATIO,
    PEAK_IMBALANCE,
    SIZES,
    Case,
    Size,
)


# --- running and judging --------------------------------------------------------------------
class BudgetExceeded(Exception):
    """A run took longer than the suite allows a case (counted as a hang)."""


def _guard(budget: float) -> Callable[[float], None]:
    """A ``progress`` callback that stops a run past ``budget`` seconds, counted from the
    end of its first chunk of steps: on a cold cache that chunk includes numba's
    compilation (81 s on a slow day), which is not the run crawling."""
    start = None

    def progress(fraction: float) -> None:
        nonlocal start
        if start is None:
            start = time.perf_counter()
        elapsed = time.perf_counter() - start
        if elapsed > budget:
            raise BudgetExceeded(f"still running after {elapsed:.0f} s (budget {budget:.0f} s) "
                                 f"at {fraction:.0%} of the displacement limit")
    return progress


def _finite_history(result: fdem.Result) -> bool:
    return all(np.all(np.isfinite(values)) for values in result.history.values())


def judge(case: Case, result: fdem.Result | None, error: Exception | None) -> tuple[bool, str]:
    """``(passed, outcome)`` of a case under the module's pass rule."""
    if case.expected != "completes":
        wanted = getattr(errors, case.expected)
        if error is None:
            return False, f"FAILED: completed, expected {case.expected}"
        kind = type(error).__name__
        if not isinstance(error, wanted):
            return False, f"FAILED: {kind} instead of {case.expected}"
        text = str(error).lower()
        missing = [phrase for phrase in case.message if phrase.lower() not in text]
        if missing:
            return False, f"FAILED: refused ({kind}) without naming {missing}"
        return True, f"refused: {kind}"
    if error is not None:
        return False, f"FAILED: {type(error).__name__}"
    h = result.scene.info["mesh_size"]
    failed = bool(result.failed.any())
    limit = FRACTURE_ENERGY_LIMIT if failed else ENERGY_LIMIT
    problems = []
    if not _finite_history(result):
        problems.append("non-finite history")
    if not result.energy_balance_error < limit:
        problems.append(f"energy error {result.energy_balance_error:.3g} >= {limit:g}")
    if not (math.isfinite(result.peak_force) and result.peak_force > 0):
        largest = int(np.argmax(result.force))
        problems.append(
            f"no first major peak before the stop (largest force "
            f"{result.force[largest] * 1e-3:.4g} kN/m at platen strain "
            f"{result.history['displacement'][largest] / result.scene.height:.3g}, largest "
            f"damage {result.history['max_damage'].max():.3g})")
    elif not math.isfinite(result.crushing_strength):
        problems.append("strength not finite")
    elif case.quasi_static and not result.peak_imbalance <= PEAK_IMBALANCE:
        problems.append(f"peak not carried by both platens (imbalance "
                        f"{result.peak_imbalance:.3g})")
    longest = float(result.scene.edge_lengths.max()) / h
    if not longest <= MAX_EDGE_RATIO:
        problems.append(f"mesh edges up to {longest:.3g} h")
    penetration = max(result.max_penetration, float(result.history["fragment_penetration"].max()))
    if not penetration < h:
        problems.append(f"penetration {penetration / h:.3g} h")
    if problems:
        return False, "FAILED: " + "; ".join(problems)
    return True, "completed"


def _row(case: Case, result: fdem.Result | None, error: Exception | None,
         case_time: float, facts: str) -> dict:
    row = dict.fromkeys(COLUMNS, "")
    row.update(case=case.name, varies=case.varies, expected=case.expected,
               case_time=case_time, note=facts)
    if error is not None:
        row["note"] = "; ".join(filter(None, [facts, f"{type(error).__name__}: {error}"]))
        if isinstance(error, errors.InstabilityError):
            row.update(dt=error.dt, dt_limit=error.dt_limit, steps=error.step,
                       energy_error=error.energy_balance_error)
    if result is not None:
        h = result.scene.info["mesh_size"]
        row.update(
            energy_error=result.energy_balance_error, dt=result.dt, dt_limit=result.dt_limit,
            dt_limiting=result.dt_limiting, steps=result.steps, wall_time=result.wall_time,
            peak_force=result.peak_force, crushing_strength=result.crushing_strength,
            peak_imbalance=result.peak_imbalance,
            n_fragments=result.n_fragments, failed_faces=int(result.failed.sum()),
            max_edge_h=float(result.scene.edge_lengths.max()) / h,
            platen_penetration_h=result.max_penetration / h,
            fragment_penetration_h=float(result.history["fragment_penetration"].max()) / h,
            stop_reason=result.stop_reason)
    row["passed"], row["outcome"] = judge(case, result, error)
    return row


def run_case(case: Case, size: Size) -> tuple[dict, fdem.Result | None]:
    """Build and run one case; never raises (an error is the case's outcome)."""
    start = time.perf_counter()
    result, error, facts = None, None, ""
    try:
        call = case.build(size)
        facts = call.facts
        result = fdem.crush(call.particle, progress=_guard(size.budget),
                            **call.options)
    except Exception as caught:  # a case must not stop the suite: the error is its outcome
        error = caught
    return _row(case, result, error, time.perf_counter() - start, facts), result


def run_suite(size: str | Size = "full", out=None, cases=None) -> list[dict]:
    """Run the suite (``"full"``, ``"reduced"`` or a :class:`Size`); return its rows.

    ``cases`` selects case names (their references run too); with ``out`` the table is
    written there as ``stability.csv`` and ``table.md``.
    """
    size = SIZES[size] if isinstance(size, str) else size
    by_name = {case.name: case for case in CASES}
    names = list(CASE_NAMES if cases is None else cases)
    unknown = sorted(set(names) - set(by_name))
    if unknown:
        raise ValueError(f"unknown cases {unknown}; known: {list(CASE_NAMES)}")
    wanted = {by_name[n].reference for n in names if by_name[n].reference} | set(names)
    rows, results = [], {}
    for case in CASES:
        if case.name not in wanted:
            continue
        row, results[case.name] = run_case(case, size)
        reference = results.get(case.reference)
        if case.compare is not None and row["passed"]:
            if reference is None:
                row["passed"] = False
                row["outcome"] = f"FAILED: no result of {case.reference} to compare with"
            else:
                passed, note = case.compare(results[case.name], reference)
                row["note"] = "; ".join(filter(None, [row["note"], note]))
                if not passed:
                    row["passed"], row["outcome"] = False, f"FAILED: {note}"
        rows.append(row)
    if out is not None:
        write_table(rows, out)
    return rows


# --- tables -----------------------------------------------------------------------------
def _format(column: str, value) -> str:
    if value == "" or value is None:
        return ""
    if column in ("energy_error",):
        return f"{value:.2e}"
    if column in ("dt", "dt_limit"):
        return f"{value:.3e}"
    if column in ("wall_time", "case_time"):
        return f"{value:.1f}"
    if column == "peak_force":
        return f"{value * 1e-3:.1f}"
    if column == "crushing_strength":
        return f"{value * 1e-6:.3f}"
    if column in ("platen_penetration_h", "fragment_penetration_h", "max_edge_h",
                  "peak_imbalance"):
        return f"{value:.3f}"
    return str(value)


MARKDOWN_COLUMNS = {"case": "case", "expected": "expected", "outcome": "outcome",
                    "energy_error": "energy error", "dt": "dt (s)",
                    "dt_limit": "dt limit (s)", "dt_limiting": "limited by", "steps": "steps",
                    "wall_time": "run (s)", "case_time": "case (s)",
                    "peak_force": "F' (kN/m)", "crushing_strength": "strength (MPa)",
                    "peak_imbalance": "top/bottom imbalance",
                    "n_fragments": "fragments", "failed_faces": "failed faces",
                    "max_edge_h": "max edge/h",
                    "platen_penetration_h": "platen pen./h",
                    "fragment_penetration_h": "fragment pen./h", "stop_reason": "stop",
                    "note": "note"}


def markdown(rows: list[dict]) -> str:
    """The rows as a markdown table (forces in kN/m, strengths in MPa)."""
    lines = ["| " + " | ".join(MARKDOWN_COLUMNS.values()) + " |",
             "|" + "---|" * len(MARKDOWN_COLUMNS)]
    for row in rows:
        cells = [_format(c, row[c]).replace("|", "/") for c in MARKDOWN_COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_table(rows: list[dict], out) -> Path:
    """Write ``stability.csv`` (full precision) and ``table.md`` into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "stability.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({c: repr(v) if isinstance(v, float) else v for c, v in row.items()})
    (out / "table.md").write_text(markdown(rows))
    return out


# --- time-step margin --------------------------------------------------------------------
def time_step_scan(size: str | Size = "full", factors=(1.0, 1.1, 1.2, 1.3, 1.5, 2.0),
                   case: str = "reference") -> list[dict]:
    """``case`` (one that completes) at forced ``dt = factor x limit`` beside its default
    ``0.8 x limit``: how each run ends, its peak, failed faces, total damage and energy
    error."""
    size = SIZES[size] if isinstance(size, str) else size
    call = {c.name: c for c in CASES}[case].build(size)
    limit = fdem.compression_scene(call.particle, **call.options).time_step.limit
    rows = []
    for factor in (0.8, *factors):
        options = dict(call.options)
        if factor != 0.8:
            options["numerics"] = fdem.Numerics(dt=factor * limit, force_dt=True)
        row = {"case": case, "factor": factor, "dt": factor * limit, "outcome": "completed",
               "steps": "", "peak_force": math.nan, "failed_faces": "", "damage": math.nan,
               "energy_error": math.nan}
        try:
            result = fdem.crush(call.particle, progress=_guard(size.budget),
                                **options)
            row.update(steps=result.steps, peak_force=result.peak_force,
                       failed_faces=int(result.failed.sum()), damage=float(result.damage.sum()),
                       energy_error=result.energy_balance_error)
        except errors.InstabilityError as error:
            row.update(outcome=f"InstabilityError: {error.reason}", steps=error.step,
                       energy_error=error.energy_balance_error)
        rows.append(row)
    return rows


def _print_scan(rows: list[dict]) -> None:
    print(f"{'case':<18} {'dt/limit':>8} {'steps':>7} {'F peak kN/m':>11} {'failed':>6} "
          f"{'sum D':>8} {'E err':>9}  outcome")
    for r in rows:
        print(f"{r['case']:<18} {r['factor']:>8.2f} {r['steps']!s:>7} "
              f"{r['peak_force'] * 1e-3:>11.2f} {r['failed_faces']!s:>6} {r['damage']:>8.2f} "
              f"{r['energy_error']:>9.2e}  {r['outcome']}")


def _parser(prog: str = "python -m studies stability") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--reduced", action="store_true",
                   help="10 mm particles and the size pair at d/h = 10 (the tests' size)")
    p.add_argument("--out", type=Path,
                   help="folder for stability.csv and table.md (default: none, print only)")
    p.add_argument("--cases", nargs="+", choices=CASE_NAMES, metavar="NAME",
                   help=f"cases to run (default all): {', '.join(CASE_NAMES)}")
    p.add_argument("--dt-scan", type=float, nargs="+", metavar="FACTOR",
                   help="instead of the suite: the --cases (default: reference) at these "
                        "forced dt / limit")
    return p


def main(argv: list[str] | None = None, prog: str = "python -m studies stability") -> int:
    args = _parser(prog).parse_args(argv)
    size = "reduced" if args.reduced else "full"
    if args.dt_scan:
        for case in args.cases or ["reference"]:
            _print_scan(time_step_scan(size, args.dt_scan, case))
        return 0
    start = time.perf_counter()
    rows = run_suite(size, out=args.out, cases=args.cases)
    print(markdown(rows))
    failed = [row["case"] for row in rows if not row["passed"]]
    print(f"{len(rows) - len(failed)} of {len(rows)} cases passed in "
          f"{time.perf_counter() - start:.0f} s" + (f"; failed: {failed}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
