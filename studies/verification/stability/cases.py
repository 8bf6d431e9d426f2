"""The cases of the stability suite (:mod:`studies.verification.stability`): the sizes,
what each case crushes (:class:`Call`) and what it expects (:class:`Case`), the pass
limits, and :data:`CASES`."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import NamedTuple

import numpy as np

import fdem
import shapes

__all__ = ["CASES", "CASE_NAMES", "COLUMNS", "ENERGY_LIMIT", "FRACTURE_ENERGY_LIMIT", "FULL",
           "MAX_EDGE_RATIO", "PAIR_ALPHA", "PAIR_DIAMETERS", "PAIR_STOP", "PEAK_IMBALANCE",
           "PLATEN_SPEED", "REDUCED", "REFERENCE_DIAMETER", "REFUSED_DT_FACTOR", "SHORT_STOP",
           "SIZES", "UNSTABLE_DT_FACTOR", "Call", "Case", "Size", "active_limit", "brittle_law",
           "case_mesh", "characteristic_length", "disc_call", "scaled_law", "stiffer_cohesive"]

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
#: kept, docs/validation/measurements.md): Table 1's kn at 1 mm keeps 1 % of it at the 20 um mesh.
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
def case_mesh(kind: str, diameter: float, mesh_size: float) -> fdem.TriMesh:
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
    mesh = case_mesh(kind, diameter, mesh_size)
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
def disc_call(size: Size, **options) -> Call:
    """The reference disc of ``size``; ``options`` are keywords of :func:`fdem.crush` (the
    builder's and whole items) over the suite's own (the mesh size, the loading)."""
    h = size.mesh_size
    return Call(case_mesh("disc", size.diameter, h),
                {"mesh_size": h, "loading": fdem.Loading(speed=PLATEN_SPEED), **options})


def _shape_call(kind: str) -> Callable[[Size], Call]:
    def build(size: Size) -> Call:
        h = size.mesh_size
        return Call(case_mesh(kind, size.diameter, h),
                    {"mesh_size": h, "loading": fdem.Loading(speed=PLATEN_SPEED)},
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
            mesh = case_mesh("disc", d, h)
        else:
            small = PAIR_DIAMETERS[0]
            mesh = case_mesh("disc", small, small / size.pair_ratio)
            mesh = fdem.TriMesh(mesh.points * (d / small), mesh.triangles,
                                size=None if mesh.size is None else mesh.size * d / small)
        options = {"mesh_size": h, "loading": fdem.Loading(speed=PLATEN_SPEED),
                   "stop": PAIR_STOP}
        rock = fdem.SANDSTONE
        if law == "scaled":
            rock = rock.with_cohesive(scaled_law(d))
        elif law == "alpha":
            options["cohesive_factor"] = PAIR_ALPHA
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
    contact = call.options.get("contact", fdem.FragmentContact()).replace(on=False)
    return fdem.compression_scene(call.particle,
                                  **{**call.options, "contact": contact}).time_step.limit


def _forced_dt_call(factor: float, force: bool) -> Callable[[Size], Call]:
    """``dt = factor x`` the computed limit, refused unless ``force``; forced, ``factor x``
    the limit of the terms active in its short run (:func:`active_limit`), so that the
    run does go unstable whichever term sets the computed limit."""
    def build(size: Size) -> Call:
        call = disc_call(size)
        limit = fdem.compression_scene(call.particle, **call.options).time_step.limit
        if not force:
            return Call(call.particle, {**call.options,
                                        "numerics": fdem.Numerics(dt=factor * limit)},
                        f"dt = {factor:g} x the computed limit {limit:.4g} s")
        active = active_limit(call)
        options = {**call.options, "numerics": fdem.Numerics(dt=factor * active, force_dt=True),
                   "stop": SHORT_STOP}
        return Call(call.particle, options,
                    f"dt = {factor:g} x the limit {active:.4g} s of the terms active before "
                    f"a face fails ({factor * active / limit:.3g} x the computed limit "
                    f"{limit:.4g} s)")
    return build


def _inadmissible(size: Size) -> Call:
    law = brittle_law(0.8)  # raises InadmissibleLawError
    return disc_call(size, material=fdem.SANDSTONE.with_cohesive(law))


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
    mesh (docs/validation/stability/README.md, finding 4); the similarity is shown on one mesh."""
    ratio = result.crushing_strength / reference.crushing_strength
    return True, f"own mesh: strength ratio 1 m / 1 mm = {ratio:.5f}"


def _size_effect(result: fdem.Result, reference: fdem.Result) -> tuple[bool, str]:
    """Reported: the strength ratio of the two sizes at one toughness (l_ch / d apart)."""
    if not math.isfinite(reference.crushing_strength):
        return True, "size effect not measured: the 1 mm particle has no strength"
    ratio = result.crushing_strength / reference.crushing_strength
    return True, f"size effect: strength 1 m / 1 mm = {ratio:.4f}"


def _default_call(size: Size) -> Call:
    return disc_call(size)


CASES: tuple[Case, ...] = (
    Case("reference", "none: Table 1 disc, 0.1 m/s", _default_call),
    Case("cohesive_kn_x10", "kn, ks 10 x Table 1",
         lambda s: disc_call(s, material=stiffer_cohesive(10.0))),
    Case("cohesive_kn_x100", "kn, ks 100 x Table 1",
         lambda s: disc_call(s, material=stiffer_cohesive(100.0))),
    Case("platen_kp_x1000", "platen penalty 1000 x E'/h",
         lambda s: disc_call(s, platens=fdem.Platens(
             stiffness=1000.0 * fdem.SANDSTONE.solid.plane_strain_modulus / s.mesh_size))),
    Case("nu_0.49", "nu = 0.49 (nearly incompressible)",
         lambda s: disc_call(s, material=replace(
             fdem.SANDSTONE, solid=replace(fdem.SANDSTONE.solid, nu=0.49)))),
    Case("brittle_law", "delta_f / delta_0 = 1.2 (GIc, GIIc lowered)",
         lambda s: disc_call(s, material=fdem.SANDSTONE.with_cohesive(brittle_law(1.2)))),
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
    Case("speed_30", "platen speed 30 m/s",
         lambda s: disc_call(s, loading=fdem.Loading(speed=30.0)),
         reference="reference", compare=_speed_error, quasi_static=False),
    Case("dt_above_limit", f"dt = {REFUSED_DT_FACTOR:g} x limit, not forced",
         _forced_dt_call(REFUSED_DT_FACTOR, force=False), expected="UnstableTimeStepError",
         message=("above the stable limit", "use dt <=", "force_dt")),
    Case("dt_forced_unstable", f"dt = {UNSTABLE_DT_FACTOR:g} x active limit, force_dt",
         _forced_dt_call(UNSTABLE_DT_FACTOR, force=True), expected="InstabilityError",
         message=("stable limit", "lower the time step")),
)
CASE_NAMES = tuple(case.name for case in CASES)
