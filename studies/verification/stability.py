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
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import numpy as np

import fdem
import shapes
from fdem import errors
from fdem.scene import from_flat_options

#: Platen speed of every case but the fast one (m/s), passed explicitly so that the suite
#: holds whatever the package default: the issue's reference speed.
PLATEN_SPEED = 0.1
#: Diameter (m) at which Table 1 is read: the size-pair laws are scaled from it.
REFERENCE_DIAMETER = 50e-3
#: Energy balance error allowed before any cohesive face has failed, and after.
ENERGY_LIMIT = 0.01
FRACTURE_ENERGY_LIMIT = 0.02
#: Forced time step over the computed limit: refused without ``force_dt`` ...
REFUSED_DT_FACTOR = 1.1
#: ... and, forced, far enough above the limit that the run really goes unstable
#: (``--dt-scan``: the 10 mm disc runs to the stop, unharmed, at up to 1.37 x the limit
#: and blows up within 72 steps from 1.38 x; the 50 mm disc between 1.3 and 1.4 x).
UNSTABLE_DT_FACTOR = 1.5
#: Longest element edge over the mesh size that still counts as a mesh of that size (the
#: boundary is resampled at most h apart; gmsh's interior edges reach about 1.3 h).
MAX_EDGE_RATIO = 2.0
#: Largest ``|F_top - F_bottom| / (F_top + F_bottom)`` at the first major peak of a
#: quasi-static case: a peak the two platens do not both carry is a transient (a contact
#: spike in one history sample), not a strength.
PEAK_IMBALANCE = 0.05
#: Mesh-objective penalty ``kn h / E`` of the size-effect pair (86 % of the stiffness
#: kept, docs/measurements.md): Table 1's kn at 1 mm keeps 1 % of it at the 20 um mesh.
PAIR_ALPHA = 10.0
#: Stop of the size pair: the ductile 1 mm particle (l_ch/d = 40 with Table 1, whose kn
#: keeps 1 % of the stiffness at the 20 um mesh) peaks at 17 % platen strain.
PAIR_STOP = fdem.Stop(strain=0.25, post_peak=0.5)
#: Stop of the runs that must go unstable: they need only a few hundred steps.
SHORT_STOP = fdem.Stop(strain=0.002)

COLUMNS = ["case", "varies", "expected", "outcome", "passed", "energy_error", "dt",
           "dt_limit", "dt_limiting", "steps", "wall_time", "case_time", "peak_force",
           "crushing_strength", "peak_imbalance", "n_fragments", "failed_faces", "max_edge_h",
           "platen_penetration_h", "fragment_penetration_h", "stop_reason", "note"]


@dataclass(frozen=True)
class Size:
    """Particle and mesh sizes of one version of the suite (SI).

    ``pair_ratio`` is the diameter over the mesh size of the size pair (the 1 mm and 1 m
    particles); ``budget`` the seconds a run may take before it counts as hung. Every run
    ends by its stop rule, so the budget only catches a run that crawls (a collapsed time
    step); it is set about 10 times above the slowest case on this machine (165 s full on
    a normal day; 8.6 s reduced on a day 3.5 times slower than that), because the
    machine's speed varies by 4-6 times from day to day.
    """

    name: str
    diameter: float
    mesh_size: float
    pair_ratio: float
    budget: float


FULL = Size("full", 50e-3, 1e-3, 50.0, budget=1800.0)
REDUCED = Size("reduced", 10e-3, 1e-3, 10.0, budget=60.0)
SIZES = {"full": FULL, "reduced": REDUCED}
#: Diameters of the size pair (m).
PAIR_DIAMETERS = (1e-3, 1.0)


class Call(NamedTuple):
    """What a case crushes: ``fdem.crush(particle, **options)``, and facts for its note."""

    particle: object
    options: dict
    facts: str = ""


@dataclass(frozen=True)
class Case:
    """One case of the suite.

    Parameters
    ----------
    name, varies : str
        Identifier, and what the case changes from the reference disc.
    build : callable
        ``build(size) -> Call``; it may raise (a refused material is refused here).
    expected : str
        "completes", or the name of the :mod:`fdem.errors` class it must raise.
    message : tuple of str
        Phrases (case-insensitive) a refusal's message must contain: the problem and
        what to change.
    reference : str, optional
        Case whose result :attr:`compare` needs (run first, even if not selected).
    compare : callable, optional
        ``compare(result, reference_result) -> (passed, note)``.
    quasi_static : bool
        Whether the peak must be carried by both platens (:data:`PEAK_IMBALANCE`);
        False for the fast platen, whose dynamic peak is reported, not judged.
    """

    name: str
    varies: str
    build: Callable[[Size], Call]
    expected: str = "completes"
    message: tuple[str, ...] = ()
    reference: str | None = None
    compare: Callable | None = None
    quasi_static: bool = True


# --- particles --------------------------------------------------------------------------
@lru_cache(maxsize=32)
def _mesh(kind: str, diameter: float, mesh_size: float) -> fdem.TriMesh:
    """The particle's mesh, built once per suite (several cases crush the same disc)."""
    return fdem.mesh_contour(_contour(kind, diameter), mesh_size)


@lru_cache(maxsize=32)
def _contour(kind: str, diameter: float) -> np.ndarray:
    """The particle's contour, read-only (the cache hands the same array to every case)."""
    contour = _built_contour(kind, diameter)
    contour.flags.writeable = False
    return contour


def _built_contour(kind: str, diameter: float) -> np.ndarray:
    if kind == "disc":
        return shapes.disc(diameter, 1024)
    if kind == "ellipse":
        return shapes.ellipse(diameter, 0.3)
    if kind == "rounded":
        # true (Wadell) roundness 0.3: corners below what the low-pass of shapes.measure
        # resolves, read from the cut area on the raw outline (0.300 here)
        return shapes.rounded_triangle(diameter, 0.3)
    if kind == "corner":
        return shapes.sharp_triangle(diameter)
    if kind == "rough":
        # a ripple of wavelength 0.8 mm on the 50 mm disc: below the 1 mm mesh; the same
        # harmonic on the reduced disc is finer still
        return shapes.rippled_disc(diameter, 0.01, harmonic=196)
    raise ValueError(f"unknown particle kind {kind!r}")


def _indices_note(kind: str, diameter: float, mesh_size: float) -> str:
    contour = _contour(kind, diameter)
    mesh = _mesh(kind, diameter, mesh_size)
    boundary = mesh.points[mesh.boundary_loops[0]]
    a, b = shapes.measure(contour), shapes.measure(boundary)
    return (f"contour EI {a.EI:.3f} Rd {a.Rd:.3f} Rg {a.Rg:.4f}; mesh boundary EI {b.EI:.3f} "
            f"Rd {b.Rd:.3f} Rg {b.Rg:.4f}; min angle {mesh.quality.min_angle:.0f} deg")


# --- materials --------------------------------------------------------------------------
def stiffer_cohesive(factor: float) -> fdem.Rock:
    """Table 1 with kn and ks ``factor`` times larger (the law stays admissible)."""
    law = fdem.SANDSTONE.cohesive
    return fdem.SANDSTONE.with_cohesive(law.with_penalty(factor * law.kn))


def brittle_law(ratio: float) -> fdem.CohesiveLaw:
    """Table 1 with GIc and GIIc set so that ``delta_f / delta_0 = ratio`` in both modes
    (``delta_f / delta_0 = 2 G k / t0^2``); refused at construction if ratio <= 1."""
    law = fdem.SANDSTONE.cohesive
    return replace(law, GIc=0.5 * ratio * law.tn0**2 / law.kn,
                   GIIc=0.5 * ratio * law.ts0**2 / law.ks)


def scaled_law(diameter: float) -> fdem.CohesiveLaw:
    """Table 1 for a particle of ``diameter``: GIc, GIIc times ``s = d / d_ref`` and kn,
    ks over it, so that ``l_ch / d`` and ``kn h / E`` (at one d / h) are those of the
    50 mm particle (``delta_f / delta_0 = 2 G k / t0^2`` is kept too)."""
    law = fdem.SANDSTONE.cohesive
    s = diameter / REFERENCE_DIAMETER
    return replace(law, kn=law.kn / s, ks=law.ks / s, GIc=law.GIc * s, GIIc=law.GIIc * s)


def characteristic_length(rock: fdem.Rock) -> float:
    """``l_ch = E' GIc / tn0^2`` (m), E' the plane-strain modulus."""
    return rock.solid.plane_strain_modulus * rock.cohesive.GIc / rock.cohesive.tn0**2


# --- case builders -----------------------------------------------------------------------
def _disc_call(size: Size, **options) -> Call:
    h = size.mesh_size
    return Call(_mesh("disc", size.diameter, h),
                {"mesh_size": h, "platen_speed": PLATEN_SPEED, **options})


def _shape_call(kind: str) -> Callable[[Size], Call]:
    def build(size: Size) -> Call:
        h = size.mesh_size
        return Call(_mesh(kind, size.diameter, h), {"mesh_size": h, "platen_speed": PLATEN_SPEED},
                    _indices_note(kind, size.diameter, h))
    return build


def _pair_call(which: int, law: str, remesh: bool = False) -> Callable[[Size], Call]:
    """A particle of the size pair, with the law ``"scaled"`` (:func:`scaled_law`),
    ``"table1"`` (Table 1 as it is) or ``"alpha"`` (Table 1 with the mesh-objective
    penalty ``kn = PAIR_ALPHA E / h``: only ``l_ch / d`` differs between the sizes).
    Both sizes crush the mesh of the 1 mm particle scaled to the diameter (``remesh``:
    each size meshed by ``fdem.mesh_contour``, whose meshes differ with round-off)."""
    def build(size: Size) -> Call:
        d = PAIR_DIAMETERS[which]
        h = d / size.pair_ratio
        if remesh:
            mesh = _mesh("disc", d, h)
        else:
            small = PAIR_DIAMETERS[0]
            mesh = _mesh("disc", small, small / size.pair_ratio)
            mesh = fdem.TriMesh(mesh.points * (d / small), mesh.triangles,
                                size=None if mesh.size is None else mesh.size * d / small)
        options = {"mesh_size": h, "platen_speed": PLATEN_SPEED, "stop": PAIR_STOP}
        rock = fdem.SANDSTONE
        if law == "scaled":
            rock = rock.with_cohesive(scaled_law(d))
        elif law == "alpha":
            options["cohesive_penalty"] = PAIR_ALPHA
            rock = rock.with_cohesive(rock.cohesive.mesh_objective(rock.solid.E, h, PAIR_ALPHA))
        ratio = characteristic_length(rock) / d
        penalty = rock.cohesive.kn * h / rock.solid.E
        return Call(mesh, {"material": fdem.SANDSTONE if law == "alpha" else rock, **options},
                    f"d = {d:g} m, h = {h:.3g} m, {mesh.n_triangles} triangles, "
                    f"l_ch/d = {ratio:.4g}, kn h/E = {penalty:.3g}")
    return build


def active_limit(call: Call) -> float:
    """Stable limit (s) of the terms that act before a face fails: the scene's without
    the fragment-contact term, which can set the computed limit but acts only later."""
    options = {**call.options, "fragment_contact": False}
    return fdem.compression_scene(call.particle, **from_flat_options(options)).time_step.limit


def _forced_dt_call(factor: float, force: bool) -> Callable[[Size], Call]:
    """``dt = factor x`` the computed limit, refused unless ``force``; forced, ``factor x``
    the limit of the terms active in its short run (:func:`active_limit`), so that the
    run does go unstable whichever term sets the computed limit."""
    def build(size: Size) -> Call:
        call = _disc_call(size)
        limit = fdem.compression_scene(call.particle,
                                       **from_flat_options(call.options)).time_step.limit
        if not force:
            return Call(call.particle, {**call.options, "dt": factor * limit},
                        f"dt = {factor:g} x the computed limit {limit:.4g} s")
        active = active_limit(call)
        options = {**call.options, "dt": factor * active, "force_dt": True, "stop": SHORT_STOP}
        return Call(call.particle, options,
                    f"dt = {factor:g} x the limit {active:.4g} s of the terms active before "
                    f"a face fails ({factor * active / limit:.3g} x the computed limit "
                    f"{limit:.4g} s)")
    return build


def _inadmissible(size: Size) -> Call:
    law = brittle_law(0.8)  # raises InadmissibleLawError
    return _disc_call(size, material=fdem.SANDSTONE.with_cohesive(law))


def _speed_error(result: fdem.Result, reference: fdem.Result) -> tuple[bool, str]:
    """Reported, not judged: the dynamic error of the peak against 0.1 m/s."""
    if not math.isfinite(reference.peak_force):
        return True, "no 0.1 m/s peak to compare with"
    error = result.peak_force / reference.peak_force - 1.0
    return True, (f"peak {error:+.1%} against the 0.1 m/s peak "
                  f"{reference.peak_force * 1e-3:.1f} kN/m of the same disc")


def _same_strength(result: fdem.Result, reference: fdem.Result) -> tuple[bool, str]:
    """The scaled pair must give one strength (a similar system): within 1 % (a missing
    strength, nan, fails)."""
    ratio = result.crushing_strength / reference.crushing_strength
    return abs(ratio - 1.0) <= 0.01, f"strength ratio 1 m / 1 mm = {ratio:.5f} (must be 1 +- 1 %)"


def _remeshed_strength(result: fdem.Result, reference: fdem.Result) -> tuple[bool, str]:
    """Reported: the strength ratio of the pair meshed each on its own. The meshes differ,
    so the ratio holds the mesh noise as well, by chance above or below 1 % on a coarse
    mesh (docs/stability/README.md, finding 4); the similarity is shown on one mesh."""
    ratio = result.crushing_strength / reference.crushing_strength
    return True, f"own mesh: strength ratio 1 m / 1 mm = {ratio:.5f}"


def _size_effect(result: fdem.Result, reference: fdem.Result) -> tuple[bool, str]:
    """Reported: the strength ratio of the two sizes at one toughness (l_ch / d apart)."""
    if not math.isfinite(reference.crushing_strength):
        return True, "size effect not measured: the 1 mm particle has no strength"
    ratio = result.crushing_strength / reference.crushing_strength
    return True, f"size effect: strength 1 m / 1 mm = {ratio:.4f}"


def _default_call(size: Size) -> Call:
    return _disc_call(size)


CASES: tuple[Case, ...] = (
    Case("reference", "none: Table 1 disc, 0.1 m/s", _default_call),
    Case("cohesive_kn_x10", "kn, ks 10 x Table 1",
         lambda s: _disc_call(s, material=stiffer_cohesive(10.0))),
    Case("cohesive_kn_x100", "kn, ks 100 x Table 1",
         lambda s: _disc_call(s, material=stiffer_cohesive(100.0))),
    Case("platen_kp_x1000", "platen penalty 1000 x E'/h",
         lambda s: _disc_call(s, platen_penalty=1000.0
                              * fdem.SANDSTONE.solid.plane_strain_modulus / s.mesh_size)),
    Case("nu_0.49", "nu = 0.49 (nearly incompressible)",
         lambda s: _disc_call(s, material=replace(
             fdem.SANDSTONE, solid=replace(fdem.SANDSTONE.solid, nu=0.49)))),
    Case("brittle_law", "delta_f / delta_0 = 1.2 (GIc, GIIc lowered)",
         lambda s: _disc_call(s, material=fdem.SANDSTONE.with_cohesive(brittle_law(1.2)))),
    Case("inadmissible_law", "delta_f / delta_0 = 0.8", _inadmissible,
         expected="InadmissibleLawError",
         message=("softening branch does not exist", "allowed", "raise")),
    Case("shape_EI_0.3", "ellipse of EI 0.3", _shape_call("ellipse")),
    Case("shape_Rd_0.3", "rounded triangle of true Rd 0.3", _shape_call("rounded")),
    Case("shape_Rg_0.01", "disc with a sub-mesh ripple of Rg 0.01", _shape_call("rough")),
    Case("sharp_corner", "30 degree apex touching the top platen", _shape_call("corner")),
    Case("size_scaled_1mm", "1 mm disc, law scaled to l_ch/d of 50 mm",
         _pair_call(0, "scaled")),
    Case("size_scaled_1m", "1 m disc, law scaled to l_ch/d of 50 mm",
         _pair_call(1, "scaled"), reference="size_scaled_1mm", compare=_same_strength),
    Case("size_scaled_1m_remeshed", "as size_scaled_1m, meshed on its own",
         _pair_call(1, "scaled", remesh=True), reference="size_scaled_1mm",
         compare=_remeshed_strength),
    Case("size_table1_1mm", "1 mm disc, Table 1 law", _pair_call(0, "table1")),
    Case("size_table1_1m", "1 m disc, Table 1 law", _pair_call(1, "table1"),
         reference="size_table1_1mm", compare=_size_effect),
    Case("size_alpha_1mm", f"1 mm disc, Table 1 with kn = {PAIR_ALPHA:g} E/h",
         _pair_call(0, "alpha")),
    Case("size_alpha_1m", f"1 m disc, Table 1 with kn = {PAIR_ALPHA:g} E/h",
         _pair_call(1, "alpha"), reference="size_alpha_1mm", compare=_size_effect),
    Case("speed_30", "platen speed 30 m/s", lambda s: _disc_call(s, platen_speed=30.0),
         reference="reference", compare=_speed_error, quasi_static=False),
    Case("dt_above_limit", f"dt = {REFUSED_DT_FACTOR:g} x limit, not forced",
         _forced_dt_call(REFUSED_DT_FACTOR, force=False), expected="UnstableTimeStepError",
         message=("above the stable limit", "use dt <=", "force_dt")),
    Case("dt_forced_unstable", f"dt = {UNSTABLE_DT_FACTOR:g} x active limit, force_dt",
         _forced_dt_call(UNSTABLE_DT_FACTOR, force=True), expected="InstabilityError",
         message=("stable limit", "lower the time step")),
)
CASE_NAMES = tuple(case.name for case in CASES)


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
                            **from_flat_options(call.options))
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
    limit = fdem.compression_scene(call.particle,
                                   **from_flat_options(call.options)).time_step.limit
    rows = []
    for factor in (0.8, *factors):
        options = dict(call.options)
        if factor != 0.8:
            options.update(dt=factor * limit, force_dt=True)
        row = {"case": case, "factor": factor, "dt": factor * limit, "outcome": "completed",
               "steps": "", "peak_force": math.nan, "failed_faces": "", "damage": math.nan,
               "energy_error": math.nan}
        try:
            result = fdem.crush(call.particle, progress=_guard(size.budget),
                                **from_flat_options(options))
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
