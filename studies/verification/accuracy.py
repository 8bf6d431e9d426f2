"""Error against run time: ``python -m studies accuracy``.

Crushes the 50 mm disc and three Table 2 particles (one per index: ``EI=0.6`` particle 0,
``Rd=0.5`` particle 0, ``Rg=0.003`` particle 2, the first of its group whose peak is a
fracture) over the numerical settings of a run, and measures each run's error against
a reference run of the same particle, mesh and penalty:

- platen speed (10, 3, 1, 0.3, 0.1, 0.03 m/s); the reference is 0.01 m/s;
- adaptive loading (:class:`fdem.AdaptiveLoading`: 0.1-3 m/s on the approach, the
  slow speed from a QUADS measure ``onset`` through the first major peak, searched from
  5 or 1 periods after the switch), and the most any such controller can save, read
  from the constant-speed runs' histories (:func:`adaptive_ceiling`);
- damping (fraction of critical of the first mode) and time-step safety factor;
- mesh size (2, 1, 0.5 mm) and penalty (Table 1 kn, the mesh-objective kn = alpha E / h
  with alpha 50), for the disc (and the penalty for one particle);
- mass scaling: density times ``s`` at speed ``v`` against density at ``v sqrt(s)``,
  once (the two runs are the same run in displacement, :func:`mass_scaling`);
- small node perturbations (1 % of h, interior nodes): every setting of the reference,
  speed, adaptive, damping and safety families is also run on 5 perturbed meshes, for
  the mean and spread of the peak force and of the fragment count (which has no
  converged value);
- mesh-induced scatter: one shape on 10 meshes (interior nodes moved by up to 15 % of
  h) at the default settings, beside the Weibull spread of its Table 2 group.

Errors: ``|q - q_ref| / q_ref`` for the peak force, the crushing strength (0.9 F'/d: the
same relative error as the peak force, d being fixed) and the displacement at the peak.
The Pareto front of each particle is the set of runs that no other run beats in both
wall time and peak-force error; the shared front (:func:`shared_front`) is that of the
worst error over the particles against their summed wall time.

Every case is one JSON file in ``<out>/cases/`` written atomically when it finishes, so
an interrupted study resumes where it stopped; ``accuracy.csv`` (one row per case with
its errors), ``summary.md`` and the figures are written from them at the end (and by
``--report-only``). Runs use local worker processes with numba on one thread each;
wall times are those of ``fdem.run`` (not meshing or compiling), measured with the
workers side by side.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import fdem
import shapes

from ..cases import perturbed_mesh, read_cases, run_cases

log = logging.getLogger(__name__)

#: The particles of the study: the disc and one Table 2 particle per index.
PARTICLES = ("disc", "EI=0.6/0", "Rd=0.5/0", "Rg=0.003/2")
#: Constant platen speeds (m/s) and the reference speed.
SPEEDS = (10.0, 3.0, 1.0, 0.3, 0.1, 0.03)
REFERENCE_SPEED = 0.01
#: Platen friction of every run: the package default (that of the Table 2 study).
FRICTION = fdem.DEFAULTS["platens.friction"]
#: Adaptive loadings tried: (slow, fast, onset) of fdem.AdaptiveLoading, which settles
#: 5 periods before it searches the peak ...
ADAPTIVE = ((0.03, 0.1, 0.5), (0.03, 0.3, 0.5), (0.03, 1.0, 0.5), (0.03, 0.3, 0.8),
            (0.01, 0.1, 0.5), (0.1, 1.0, 0.5), (0.1, 3.0, 0.7), (0.3, 3.0, 0.7))
#: ... and (slow, fast, onset) with a settle of one period, so that a peak one to five
#: periods after the switch is searched too.
ADAPTIVE_SHORT_SETTLE = ((0.03, 0.3, 0.5), (0.1, 0.5, 0.5), (0.1, 0.5, 0.7), (0.1, 0.7, 0.5),
                         (0.1, 1.0, 0.5), (0.3, 1.0, 0.5), (0.3, 3.0, 0.5))
SHORT_SETTLE = 1.0
#: Platen speed of the mesh-scatter runs (the package's default).
MESH_SCATTER_SPEED = 0.03
#: Peak-force error the defaults must meet.
TARGET_ERROR = 0.02


@dataclass(frozen=True)
class Setting:
    """One run of the study.

    ``loading`` is ``(fast, onset)`` or ``(fast, onset, settle)`` of
    :class:`fdem.AdaptiveLoading` (its default settle if not given), or None;
    ``perturbation`` the amplitude of the interior-node perturbation over h (0: the mesh
    as gmsh makes it) with ``seed``; ``density_scale`` multiplies the density.
    """

    family: str
    particle: str
    platen_speed: float
    mesh_size: float = fdem.DEFAULTS["mesh_size"]
    penalty: str = "table"
    damping: float = fdem.DEFAULTS["damping.ratio"]
    safety: float = fdem.DEFAULTS["numerics.safety"]
    loading: tuple | None = None
    perturbation: float = 0.0
    seed: int = 0
    density_scale: float = 1.0
    diameter: float = 0.05

    @property
    def case_id(self) -> str:
        parts = [self.family, self.particle.replace("/", "-").replace("=", ""),
                 f"h{self.mesh_size * 1e3:g}mm", f"k{self.penalty}", f"v{self.platen_speed:g}",
                 f"c{self.damping:g}", f"s{self.safety:g}"]
        if self.loading is not None:
            parts.append(f"a{self.loading[0]:g}-{self.loading[1]:g}")
            settle = loading_settle(self.loading)
            if settle is not None:
                parts.append(f"t{settle:g}")
        if self.perturbation:
            parts.append(f"p{self.perturbation:g}-{self.seed}")
        if self.density_scale != 1.0:
            parts.append(f"m{self.density_scale:g}")
        if self.diameter != 0.05:
            parts.append(f"d{self.diameter * 1e3:g}mm")
        return "_".join(parts)


#: The defaults of a run's numerical settings.
DEFAULT = Setting("", "", 0.0)


def loading_settle(loading) -> float | None:
    """The settle (periods) a ``Setting.loading`` gives, or None where it leaves
    :class:`fdem.AdaptiveLoading`'s default."""
    return loading[2] if loading is not None and len(loading) > 2 else None


def particle_contour(name: str, folder: Path | None = None, diameter: float = 0.05):
    """The contour (m) of a study particle: "disc" or "<Table 2 group>/<index>" (its
    library generated in ``folder``, or reused from it)."""
    if name == "disc":
        return shapes.disc(diameter)
    from shapes.table2 import PARTICLES_PER_GROUP, TABLE2_GROUPS

    from ..libraries import write_libraries

    group, index = name.split("/")
    chosen = [g for g in TABLE2_GROUPS if g.name == group]
    if not chosen:
        raise ValueError(f"unknown Table 2 group {group!r}")
    # the whole group, as the Table 2 study generated it
    libraries = write_libraries(folder or Path("."), chosen, n=PARTICLES_PER_GROUP,
                                figures=False)
    return np.array(libraries[group].contours[int(index)])


def run_setting(setting: Setting, contour: np.ndarray) -> dict:
    """Crush one setting; return its measures (a JSON-ready dict)."""
    material = fdem.SANDSTONE
    if setting.density_scale != 1.0:
        solid = dataclasses.replace(material.solid,
                                    density=material.solid.density * setting.density_scale)
        material = dataclasses.replace(material, solid=solid)
    mesh = fdem.mesh_contour(contour, setting.mesh_size)
    if setting.perturbation:
        mesh = perturbed_mesh(mesh, setting.perturbation, setting.seed, setting.mesh_size)
    settle = loading_settle(setting.loading)
    loading = None if setting.loading is None else fdem.AdaptiveLoading(
        *setting.loading[:2], **({} if settle is None else {"settle": settle}))
    penalty = setting.penalty if setting.penalty == "table" else float(setting.penalty)
    result = fdem.crush(mesh, material, setting.mesh_size, cohesive_penalty=penalty,
                        platens=fdem.Platens(friction=FRICTION),
                        loading=fdem.Loading(speed=setting.platen_speed, adaptive=loading),
                        damping=fdem.Damping(ratio=setting.damping),
                        numerics=fdem.Numerics(safety=setting.safety))
    crack = result.separating_crack
    return {
        **dataclasses.asdict(setting), "case_id": setting.case_id,
        "peak_force": result.peak_force,
        "peak_forces_top_bottom": list(result.peak_forces_top_bottom) if result.peak.found
        else None,
        "crushing_strength": result.crushing_strength,
        "displacement_at_peak": result.displacement_at_peak,
        "peak_is_fracture": bool(result.peak_is_fracture),
        "n_fragments": result.n_fragments, "n_pieces": result.fragments.n_pieces,
        "crack_angle": None if crack is None else crack.angle,
        "energy_balance_error": result.energy_balance_error, "dt": result.dt,
        "dt_limit": result.dt_limit, "steps": result.steps, "wall_time": result.wall_time,
        "n_triangles": result.scene.n_triangles, "stop_reason": result.stop_reason,
        "speed_change_work": float(result.history["speed_change_work"][-1]),
        "external_work": float(result.history["external_work"][-1]),
        "final_displacement": float(result.history["displacement"][-1]),
        **phase_times(result),
    }


def phase_times(result) -> dict:
    """The times (s) :func:`adaptive_ceiling` needs: the first history sample with a
    damaged cohesive element, the first major peak, the sample at which its drop
    identifies it, the end of the run, and the period ``2 H / c_p`` that
    :class:`fdem.AdaptiveLoading` settles for (NaN where there is none)."""
    t = result.history["time"]
    damaged = np.flatnonzero(result.history["max_damage"] > 0.0)
    peak = result.peak
    return {"time_first_damage": float(t[damaged[0]]) if damaged.size else math.nan,
            "time_peak": float(t[peak.index]) if peak.found else math.nan,
            "time_peak_found": float(t[min(peak.drop_index, len(t) - 1)]) if peak.found
            else math.nan,
            "final_time": float(t[-1]),
            "settle_period": result.scene.fundamental_period}


# --- the plan ---------------------------------------------------------------------------

def plan(size: str = "full") -> list[Setting]:
    """The settings of the study, most needed first ("full", or "reduced": a 10 mm disc
    on a 1 mm mesh, for the tests)."""
    if size == "reduced":
        d = 0.01
        base = {"particle": "disc", "diameter": d}
        out = [Setting("reference", platen_speed=0.03, **base)]
        out += [Setting("speed", platen_speed=v, **base) for v in (1.0, 0.3, 0.1)]
        out += [Setting("adaptive", platen_speed=0.03, loading=(0.3, 0.5), **base)]
        out += [Setting("mass_scaling", platen_speed=0.1, density_scale=100.0, **base)]
        out += [Setting("perturbed", platen_speed=0.3, perturbation=0.01, seed=s, **base)
                for s in (1, 2)]
        out += [Setting("mesh_scatter", platen_speed=0.1, perturbation=0.15, seed=s, **base)
                for s in (1, 2, 3)]
        return out
    if size != "full":
        raise ValueError(f"size must be 'full' or 'reduced', got {size!r}")
    out = []
    for p in PARTICLES:
        out.append(Setting("reference", p, REFERENCE_SPEED))
        out += [Setting("speed", p, v) for v in SPEEDS]
    for p in PARTICLES:
        out += [Setting("adaptive", p, slow, loading=(fast, onset))
                for slow, fast, onset in ADAPTIVE]
        out += [Setting("adaptive", p, slow, loading=(fast, onset, SHORT_SETTLE))
                for slow, fast, onset in ADAPTIVE_SHORT_SETTLE]
    for p in PARTICLES:
        out += [Setting("damping", p, 0.1, damping=c) for c in (0.02, 0.3, 1.0)]
        out += [Setting("safety", p, 0.1, safety=s) for s in (0.5, 0.95)]
    out.append(Setting("mass_scaling", "disc", 0.1, density_scale=100.0))
    # mesh convergence (disc) and the mesh-objective penalty, whose time step is 5-7
    # times smaller: its references at 1 and 0.5 mm run slower only where it matters
    disc = {"particle": "disc"}
    out.append(Setting("reference", platen_speed=REFERENCE_SPEED, mesh_size=2e-3, **disc))
    out.append(Setting("reference", platen_speed=REFERENCE_SPEED, mesh_size=2e-3,
                       penalty="50", **disc))
    out.append(Setting("reference", platen_speed=0.03, penalty="50", **disc))
    for h, k in ((2e-3, "table"), (2e-3, "50"), (1e-3, "50")):
        out += [Setting("speed", platen_speed=v, mesh_size=h, penalty=k, **disc)
                for v in (1.0, 0.3, 0.1)]
        out.append(Setting("adaptive", platen_speed=0.03, mesh_size=h, penalty=k,
                           loading=(0.3, 0.5), **disc))
    out.append(Setting("reference", platen_speed=0.03, mesh_size=5e-4, **disc))
    out.append(Setting("speed", platen_speed=0.1, mesh_size=5e-4, **disc))
    # no reference: at 0.5 mm the mesh-objective time step is 7 times smaller again
    out.append(Setting("speed", platen_speed=0.1, mesh_size=5e-4, penalty="50", **disc))
    # the spread no setting removes: the speeds the front is made of first, then the
    # rest, cheapest first, so that an interrupted study has the most for its time
    bases = [s for s in out if s.family in PERTURBED_FAMILIES]
    out += perturbed_twins([s for s in bases if s.family == "speed" and s.mesh_size == 1e-3
                            and s.penalty == "table" and s.platen_speed <= 0.3])
    out += [Setting("mesh_scatter", "Rd=0.5/0", MESH_SCATTER_SPEED, perturbation=0.15, seed=s)
            for s in range(1, 11)]
    done = {s.case_id for s in out}
    rest = [t for t in perturbed_twins(bases) if t.case_id not in done]
    out += sorted(rest, key=_cost)
    return out


#: The families whose every setting is also run on perturbed meshes (mass scaling is the
#: same run as a speed, shown once).
PERTURBED_FAMILIES = ("reference", "speed", "adaptive", "damping", "safety")
#: Perturbed realisations per setting and their amplitude (of h, interior nodes).
PERTURBED_RUNS = 5
PERTURBATION = 0.01


def perturbed_twins(settings) -> list[Setting]:
    """The ``PERTURBED_RUNS`` runs of each setting on meshes whose interior nodes are
    moved by up to ``PERTURBATION`` h (seeds 1, 2, ...), in the order given."""
    return [dataclasses.replace(s, family="perturbed", perturbation=PERTURBATION, seed=k)
            for s in settings for k in range(1, PERTURBED_RUNS + 1)]


def _cost(setting: Setting) -> float:
    """A setting's rough cost for ordering: triangles (1/h^2) times steps (the time step
    goes with h, the duration with 1/speed, of the slow speed for adaptive runs; the
    mesh-objective penalty's step is about 6 times smaller)."""
    steps = 1.0 / (setting.mesh_size * setting.platen_speed)
    if setting.loading is not None:
        steps *= 0.5  # the approach is fast
    if setting.penalty != "table":
        steps *= 6.0
    return steps / setting.mesh_size**2


# --- running ----------------------------------------------------------------------------

def _task(item: tuple) -> dict:
    setting, contour = item
    try:
        return run_setting(setting, contour)
    except (fdem.errors.FdemError, ValueError) as error:
        return {**dataclasses.asdict(setting), "case_id": setting.case_id,
                "error": f"{type(error).__name__}: {error}"}


def run_study(out, size: str = "full", workers: int = 2, families=None) -> list[dict]:
    """Run (or resume) the study into ``out``; return every case's record."""
    out = Path(out)
    settings = [s for s in plan(size) if families is None or s.family in families]
    contours = {}
    for s in settings:
        key = (s.particle, s.diameter)
        if key not in contours and not (out / "cases" / f"{s.case_id}.json").exists():
            contours[key] = particle_contour(s.particle, out / "libraries", s.diameter)
    run_cases(out / "cases", [(s.case_id, (s, contours[s.particle, s.diameter]))
                              for s in settings if (s.particle, s.diameter) in contours],
              _task, workers, "accuracy")
    return read_study(out, settings)


def read_study(out, settings=None) -> list[dict]:
    """The records in ``<out>/cases`` (of ``settings`` only, if given)."""
    return read_cases(Path(out) / "cases",
                      None if settings is None else [s.case_id for s in settings])


# --- analysis ---------------------------------------------------------------------------

_ERROR_OF = ("peak_force", "crushing_strength", "displacement_at_peak")


def with_errors(records: list[dict]) -> list[dict]:
    """The records with the relative errors against their reference (``ref_<q>`` and
    ``error_<q>``), NaN where the reference (or the run) is missing or failed."""
    def key(r):  # runs compared with one reference share it
        return (r["particle"], r["mesh_size"], r["penalty"], r["diameter"])

    references = {key(r): r for r in records if r["family"] == "reference" and "error" not in r}
    rows = []
    for r in records:
        row = dict(r)
        ref = references.get(key(r))
        for q in _ERROR_OF:
            value = r.get(q)
            good = ref is not None and value is not None and ref.get(q)
            row[f"ref_{q}"] = ref[q] if ref is not None else math.nan
            row[f"error_{q}"] = (abs(value - ref[q]) / abs(ref[q]) if good else math.nan)
        rows.append(row)
    return rows


def pareto_front(times, errors) -> np.ndarray:
    """Indices of the points that no other point beats in both time and error (ties in
    time keep the lower error), ordered by time."""
    times = np.asarray(times, dtype=float)
    errors = np.asarray(errors, dtype=float)
    order = np.lexsort((errors, times))
    front, best = [], math.inf
    for i in order:
        if np.isfinite(errors[i]) and errors[i] < best:
            front.append(i)
            best = errors[i]
    return np.array(front, dtype=int)


def _front_families(row) -> bool:
    return row["family"] in ("speed", "adaptive", "damping", "safety")


def shared_front(rows: list[dict]) -> list[dict]:
    """The settings run on every particle (1 mm, Table 1 kn, one mesh), each with its
    worst peak-force error over the particles and its summed wall time and steps,
    ordered by wall time; ``on_front`` marks the Pareto front of worst error against
    summed wall time, on which a default for all particles has to lie."""
    runs = [r for r in rows if _front_families(r) and "error" not in r
            and r["mesh_size"] == 1e-3 and r["penalty"] == "table"
            and r["perturbation"] == 0.0 and r["diameter"] == 0.05]
    particles = {r["particle"] for r in runs}
    groups: dict = {}
    for r in runs:
        groups.setdefault(setting_key(r, _ACROSS_PARTICLES), []).append(r)
    out = []
    for group in groups.values():
        if {r["particle"] for r in group} != particles:
            continue
        worst = max(group, key=lambda r: r["error_peak_force"])
        out.append({"label": _setting_label(group[0]), "family": group[0]["family"],
                    "platen_speed": group[0]["platen_speed"], "loading": group[0]["loading"],
                    "damping": group[0]["damping"], "safety": group[0]["safety"],
                    "worst_error": worst["error_peak_force"], "worst": worst["particle"],
                    "wall_time": sum(r["wall_time"] for r in group),
                    "steps": sum(r["steps"] for r in group), "on_front": False})
    out.sort(key=lambda r: r["wall_time"])
    for i in pareto_front([r["wall_time"] for r in out], [r["worst_error"] for r in out]):
        out[i]["on_front"] = True
    return out


def speedups(rows: list[dict], target: float = TARGET_ERROR) -> list[dict]:
    """Per particle (1 mm, Table 1 kn): the constant-speed run and the adaptive run
    within ``target`` peak-force error that take the fewest steps (on one mesh the cost
    goes with the steps, which the load of the machine does not blur), and the ratios of
    their steps and wall times."""
    out = []
    for p in sorted({r["particle"] for r in rows}):
        group = [r for r in rows if r["particle"] == p and r["mesh_size"] == 1e-3
                 and r["penalty"] == "table" and "error" not in r
                 and r["perturbation"] == 0.0 and r["density_scale"] == 1.0]

        def fastest(family, group=group):
            ok = [r for r in group if r["family"] == family
                  and r["error_peak_force"] <= target]
            return min(ok, key=lambda r: r["steps"]) if ok else None

        constant, adaptive = fastest("speed"), fastest("adaptive")
        both = constant is not None and adaptive is not None
        out.append({"particle": p, "constant": constant, "adaptive": adaptive,
                    "ratio": constant["wall_time"] / adaptive["wall_time"] if both else math.nan,
                    "steps_ratio": constant["steps"] / adaptive["steps"] if both else math.nan})
    return out


def adaptive_ceiling(record: dict, settle: float = fdem.AdaptiveLoading.settle,
                     ratio: float = 10.0) -> dict:
    """The largest speed-up over a constant-speed run that a controller of the kind
    :class:`fdem.AdaptiveLoading` is can reach, read from that run's history.

    A controller that drives the platen at the run's speed from the first damage
    (``t_d``) through the first major peak (``t_p``), and infinitely fast elsewhere,
    takes ``t_p - t_d`` of the run's ``T``; one that must also find the peak (its drop,
    at ``t_x``) and settle ``settle`` periods ``P = 2 H / c_p`` after slowing takes
    ``t_x - t_d + settle P``, and ``(t_d + T - t_x) / ratio`` more if it is only
    ``ratio`` times faster elsewhere. At a constant step the steps go as the time, so

        loose = T / (t_p - t_d),    strict = T / (t_x - t_d + settle P),
        finite = T / (t_x - t_d + settle P + (t_d + T - t_x) / ratio).

    ``inf`` where the damage starts only after the peak (an elastic peak), NaN where
    the run has no damage or no peak.
    """
    t_d, t_p, t_x = (record.get(k, math.nan) for k in
                     ("time_first_damage", "time_peak", "time_peak_found"))
    total = record["final_time"]
    if not (math.isfinite(t_d) and math.isfinite(t_p)):
        return {"loose": math.nan, "strict": math.nan, "finite": math.nan,
                "damage_fraction": math.nan}
    slow = t_p - t_d
    window = max(t_x - t_d, 0.0) + settle * record["settle_period"]
    return {"loose": total / slow if slow > 0 else math.inf, "strict": total / window,
            "finite": total / (window + (t_d + total - t_x) / ratio),
            "damage_fraction": t_d / t_p}


def ceiling_rows(rows: list[dict], target: float = TARGET_ERROR) -> list[dict]:
    """The constant-speed runs and references of ``rows`` (from :func:`with_errors`) at
    1 mm, Table 1 kn and the default damping and safety, with their peak error, whether
    it is within ``target``, and the ceilings of :func:`adaptive_ceiling`."""
    out = []
    for r in rows:
        if (r["family"] not in ("speed", "reference") or "error" in r
                or r["mesh_size"] != 1e-3 or r["penalty"] != "table"
                or r["damping"] != DEFAULT.damping or r["safety"] != DEFAULT.safety
                or r["diameter"] != 0.05 or "time_first_damage" not in r):
            continue
        out.append({"particle": r["particle"], "platen_speed": r["platen_speed"],
                    "peak_force": r["peak_force"], "error_peak_force": r["error_peak_force"],
                    "within": bool(r["error_peak_force"] <= target), "steps": r["steps"],
                    **{k: r[k] for k in ("time_first_damage", "time_peak", "time_peak_found",
                                         "final_time")},
                    **adaptive_ceiling(r),
                    **{f"{k}_short": v for k, v in adaptive_ceiling(
                        r, settle=SHORT_SETTLE).items() if k in ("strict", "finite")}})
    return sorted(out, key=lambda r: (_particle_order(r["particle"]), -r["platen_speed"]))


_SETTING_FIELDS = ("particle", "platen_speed", "mesh_size", "penalty", "damping", "safety",
                   "loading", "density_scale", "diameter")


#: A setting's fields without the particle: the same setting on every particle.
_ACROSS_PARTICLES = tuple(k for k in _SETTING_FIELDS if k != "particle")


def setting_key(r: dict, fields: tuple = _SETTING_FIELDS) -> tuple:
    """What a run's setting is (its ``fields``), its mesh realisation left out: a run and
    its perturbed twins share it."""
    return tuple(tuple(r[k]) if isinstance(r[k], list) else r[k] for k in fields)


def spreads(rows: list[dict]) -> list[dict]:
    """Mean and spread of the peak force and the fragment count over the perturbed
    realisations of each setting (and over the mesh-scatter meshes)."""
    groups: dict = {}
    for r in rows:
        if r["family"] in ("perturbed", "mesh_scatter") and "error" not in r:
            groups.setdefault((r["family"], setting_key(r)), []).append(r)
    out = []
    for (family, key), group in sorted(groups.items(), key=lambda item: (
            item[0][0], _particle_order(item[0][1][0]), str(item[0][1]))):
        peaks = np.array([r["peak_force"] for r in group])
        fragments = np.array([r["n_fragments"] for r in group])
        strengths = np.array([r["crushing_strength"] for r in group])
        out.append({"family": family, "key": key, "particle": group[0]["particle"],
                    "speed": group[0]["platen_speed"], "label": _setting_label(group[0]),
                    "adaptive": group[0]["loading"] is not None, "runs": len(group),
                    "peak_mean": peaks.mean(), "peak_cv": peaks.std(ddof=1) / peaks.mean()
                    if len(group) > 1 else math.nan,
                    "strength_mean": strengths.mean(),
                    "fragments_mean": fragments.mean(),
                    "fragments_sd": fragments.std(ddof=1) if len(group) > 1 else math.nan})
    return out


def weibull_cv(m: float) -> float:
    """Coefficient of variation of a Weibull distribution of modulus ``m``:
    ``sqrt(Gamma(1 + 2/m) / Gamma(1 + 1/m)^2 - 1)``."""
    return math.sqrt(math.gamma(1.0 + 2.0 / m) / math.gamma(1.0 + 1.0 / m) ** 2 - 1.0)


def group_spread(table, group: str) -> dict | None:
    """The strength CV of a Table 2 group and its unbiased ML Weibull modulus, from a
    sweep table (fracture peaks only)."""
    from ..sweep import read_table
    from ..weibull import fit_mle

    if table is None or not Path(table).exists():
        return None
    strengths = np.array([r["crushing_strength"] for r in read_table(table)
                          if r["group"] == group and r["peak_is_fracture"]])
    if len(strengths) < 3:
        return None
    fit = fit_mle(strengths)
    return {"group": group, "n": len(strengths),
            "cv": strengths.std(ddof=1) / strengths.mean(), "m": fit.m_unbiased}


# --- reporting --------------------------------------------------------------------------

CSV_COLUMNS = ("case_id", "family", "particle", "mesh_size", "penalty", "platen_speed",
               "loading", "damping", "safety", "perturbation", "seed", "density_scale",
               "diameter", "peak_force", "ref_peak_force", "error_peak_force",
               "crushing_strength", "error_crushing_strength", "displacement_at_peak",
               "error_displacement_at_peak", "peak_is_fracture", "n_fragments", "n_pieces",
               "energy_balance_error", "dt", "dt_limit", "steps", "wall_time", "n_triangles",
               "stop_reason", "speed_change_work", "external_work", "time_first_damage",
               "time_peak", "time_peak_found", "final_time", "settle_period", "error")


def write_csv(rows: list[dict], path) -> Path:
    path = Path(path)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for r in rows:
            writer.writerow([_csv_cell(r.get(c)) for c in CSV_COLUMNS])
    return path


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, list | tuple):
        return "/".join(f"{v:g}" for v in value)
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def _label(r) -> str:
    """The speed (or the adaptive loading) in words, and the damping and safety where they
    differ from the defaults."""
    if r["loading"] is not None:
        fast, onset = r["loading"][:2]
        settle = loading_settle(r["loading"])
        settle = "" if settle is None else f" (settle {settle:g} P)"
        return f"{fast:g} m/s to QUADS {onset:g}, then {r['platen_speed']:g} m/s{settle}"
    parts = [f"{r['platen_speed']:g} m/s"]
    if r["damping"] != DEFAULT.damping:
        parts.append(f"damping {r['damping']:g}")
    if r["safety"] != DEFAULT.safety:
        parts.append(f"safety {r['safety']:g}")
    return ", ".join(parts)


def _setting_label(r) -> str:
    """A setting in words, from its fields: :func:`_label` and the mesh and penalty where
    they differ from the defaults."""
    parts = [_label(r)]
    if r["mesh_size"] != DEFAULT.mesh_size:
        parts.append(f"h {r['mesh_size'] * 1e3:g} mm")
    if r["penalty"] != DEFAULT.penalty:
        parts.append(f"kn {r['penalty']} E/h")
    return ", ".join(parts)


def plot_error_time(rows: list[dict], path) -> Path:
    """Log-log peak-force error against wall time per particle (1 mm, Table 1 kn), the
    Pareto front drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    particles = sorted({r["particle"] for r in rows}, key=_particle_order)
    fig, axes = plt.subplots(1, len(particles), figsize=(4.2 * len(particles), 3.8),
                             squeeze=False)
    styles = {"speed": ("o", "C0", "constant speed"), "adaptive": ("s", "C3", "adaptive"),
              "damping": ("^", "C2", "damping"), "safety": ("v", "C4", "safety factor")}
    for ax, p in zip(axes[0], particles, strict=True):
        group = [r for r in rows if r["particle"] == p and r["mesh_size"] == 1e-3
                 and r["penalty"] == "table" and r["perturbation"] == 0.0
                 and r["density_scale"] == 1.0 and r["family"] in styles
                 and "error" not in r and np.isfinite(r["error_peak_force"])]
        if not group:
            continue
        floor = 1e-4
        for family, (marker, colour, label) in styles.items():
            sub = [r for r in group if r["family"] == family]
            if sub:
                ax.scatter([r["wall_time"] for r in sub],
                           [max(r["error_peak_force"], floor) for r in sub], marker=marker,
                           color=colour, label=label, zorder=3)
        for r in group:
            if r["family"] == "speed":
                ax.annotate(f"{r['platen_speed']:g}", (r["wall_time"],
                            max(r["error_peak_force"], floor)), fontsize=7,
                            xytext=(3, 3), textcoords="offset points")
        front = pareto_front([r["wall_time"] for r in group],
                             [max(r["error_peak_force"], floor) for r in group])
        ax.step([group[i]["wall_time"] for i in front],
                [max(group[i]["error_peak_force"], floor) for i in front], where="post",
                color="k", lw=1, label="Pareto front")
        ax.axhline(TARGET_ERROR, color="0.5", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time of the run (s)")
        ax.set_title(p, fontsize=10)
    axes[0, 0].set_ylabel("peak-force error vs 0.01 m/s")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)


def _particle_order(name: str) -> int:
    return PARTICLES.index(name) if name in PARTICLES else len(PARTICLES)


def _percent(x) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{100 * x:.2f} %"


def summary_markdown(rows: list[dict], table2=None) -> str:
    """The study's findings as markdown tables."""
    lines = ["# Error against run time", "",
             "Errors are relative to the reference run of the same particle, mesh and "
             f"penalty (constant {REFERENCE_SPEED:g} m/s unless noted). Wall time: "
             "`fdem.run` only, two runs side by side on the 2 cores, one numba thread each "
             "(at times beside a third process: the steps are the cost measure that does "
             "not depend on the load of the machine). Adaptive runs read "
             "'fast m/s to QUADS onset, then slow m/s'.", "",
             "These runs set damping, safety and friction explicitly and ran at the fragment "
             "contact of their time (factors 1 and 0); the defaults as shipped, with a "
             "converged reference and the spread over perturbed meshes, are in "
             "[defaults/defaults.md](defaults/defaults.md) (`python -m studies defaults`).", ""]
    main = [r for r in rows if r["mesh_size"] == 1e-3 and r["penalty"] == "table"
            and r["perturbation"] == 0.0 and r["density_scale"] == 1.0]
    spread = spreads(rows)
    twins = {s["key"]: s for s in spread if s["family"] == "perturbed"}

    def fragments(r):  # this mesh's count, and the mean and sd over its perturbed twins
        twin = twins.get(setting_key(r))
        spread = "" if twin is None else (f" ({twin['fragments_mean']:.1f} ± "
                                          f"{twin['fragments_sd']:.1f}, {twin['runs']})")
        return f"{r['n_fragments']}{spread}"

    lines += ["## 1 mm mesh, Table 1 kn", "",
              f"Fragments: this mesh's count (mean ± sd over the {PERTURBED_RUNS} perturbed "
              "meshes of the setting, and how many of them ran).", "",
              "| particle | setting | peak (kN/m) | error peak | error d_peak | fragments | "
              "energy error | steps | wall (s) | on front |", "|---" * 10 + "|"]
    for p in sorted({r["particle"] for r in main}, key=_particle_order):
        group = [r for r in main if r["particle"] == p and "error" not in r]
        if not group:
            continue
        fronted = [r for r in group if _front_families(r)]
        front = {fronted[i]["case_id"] for i in pareto_front(
            [r["wall_time"] for r in fronted], [r["error_peak_force"] for r in fronted])}
        for r in sorted(group, key=lambda r: (r["family"] != "reference", r["family"],
                                              -r["platen_speed"], r["damping"], r["safety"])):
            lines.append(
                f"| {p} | {r['family']}: {_label(r)} | {r['peak_force'] / 1e3:.1f} | "
                f"{_percent(r['error_peak_force'])} | {_percent(r['error_displacement_at_peak'])}"
                f" | {fragments(r)} | {r['energy_balance_error']:.2%} | {r['steps']} | "
                f"{r['wall_time']:.1f} | {'yes' if r['case_id'] in front else ''} |")
    shared = shared_front(rows)
    if shared:
        lines += ["", "## One default for every particle", "",
                  "The settings run on all the particles above: the worst peak-force error "
                  "over them against the wall time summed over them, with its front.", "",
                  "| setting | worst error | of | steps (sum) | wall (s, sum) | on front |",
                  "|---|---|---|---|---|---|"]
        for r in shared:
            lines.append(f"| {r['family']}: {r['label']} | {_percent(r['worst_error'])} | "
                         f"{r['worst']} | {r['steps']} | {r['wall_time']:.1f} | "
                         f"{'yes' if r['on_front'] else ''} |")
    lines += ["", f"## Adaptive loading against constant speed (peak error <= "
              f"{TARGET_ERROR:.0%})", "",
              "The runs within the error that take the fewest steps.", "",
              "| particle | constant speed | steps | wall (s) | adaptive | steps | wall (s) | "
              "saving (steps) | (wall) |", "|---" * 9 + "|"]
    for s in speedups(rows):
        c, a = s["constant"], s["adaptive"]
        lines.append(f"| {s['particle']} | {_label(c)} | {c['steps']} | {c['wall_time']:.1f} | "
                     if c else f"| {s['particle']} | none | - | - | ")
        lines[-1] += (f"{_label(a)} | {a['steps']} | {a['wall_time']:.1f} | "
                      f"{s['steps_ratio']:.2f} x | {s['ratio']:.2f} x |" if a
                      else "none | - | - | - | - |")
    lines += ["", "## What any such controller can save", "",
              "Read from each constant-speed run's history: the first damage t_d, the "
              "first major peak t_p and the sample whose drop identifies it t_x, over the "
              "run's time T. A controller slow from the first damage through the peak and "
              "infinitely fast elsewhere saves at most T / (t_p - t_d) of that run "
              "(loose); one that must also find the peak (its drop) and settle 5 periods "
              "2 H / c_p after slowing, as `fdem.AdaptiveLoading` does by default, "
              "T / (t_x - t_d + 5 P) (strict), and T / (t_x - t_d + 5 P + (t_d + T - t_x) "
              "/ 10) if it is 10 times faster elsewhere (finite).", "",
              f"The last two columns settle {SHORT_SETTLE:g} period instead of 5.", "",
              "| particle | speed (m/s) | error peak | steps | t_d / T | t_p / T | t_x / T | "
              "loose | strict | finite | strict, 1 P | finite, 1 P |", "|---" * 12 + "|"]
    for c in ceiling_rows(rows):
        total = c["final_time"]
        lines.append(f"| {c['particle']} | {c['platen_speed']:g} | "
                     f"{_percent(c['error_peak_force'])} | {c['steps']} | "
                     f"{c['time_first_damage'] / total:.3f} | {c['time_peak'] / total:.3f} | "
                     f"{c['time_peak_found'] / total:.3f} | {c['loose']:.2f} x | "
                     f"{c['strict']:.2f} x | {c['finite']:.2f} x | "
                     f"{c['strict_short']:.2f} x | {c['finite_short']:.2f} x |")
    lines += ["", "## Mesh and penalty (disc; reference speed)", "",
              "| mesh (mm) | penalty | reference peak (kN/m) | crushing strength (MPa) | "
              "d_peak (mm) | fragments | dt (ns) | reference wall (s) |",
              "|---|---|---|---|---|---|---|---|"]
    for r in sorted((r for r in rows if r["family"] == "reference" and r["particle"] == "disc"
                     and "error" not in r),
                    key=lambda r: (r["penalty"], -r["mesh_size"])):
        lines.append(f"| {r['mesh_size'] * 1e3:g} | {r['penalty']} ({_label(r)}) | "
                     f"{r['peak_force'] / 1e3:.1f} | {r['crushing_strength'] / 1e6:.3f} | "
                     f"{r['displacement_at_peak'] * 1e3:.4f} | {fragments(r)} | "
                     f"{r['dt'] * 1e9:.1f} | "
                     f"{r['wall_time']:.1f} |")
    other = [r for r in rows if (r["mesh_size"] != 1e-3 or r["penalty"] != "table")
             and r["family"] in ("speed", "adaptive") and "error" not in r]
    if other:
        lines += ["", "| particle | mesh (mm) | penalty | setting | peak (kN/m) | error | "
                  "fragments | wall (s) |", "|---|---|---|---|---|---|---|---|"]
        for r in sorted(other, key=lambda r: (r["particle"], r["penalty"], -r["mesh_size"],
                                              r["family"], -r["platen_speed"])):
            lines.append(f"| {r['particle']} | {r['mesh_size'] * 1e3:g} | {r['penalty']} | "
                         f"{r['family']}: {_label(r)} | {r['peak_force'] / 1e3:.1f} | "
                         f"{_percent(r['error_peak_force'])} | {fragments(r)} | "
                         f"{r['wall_time']:.1f} |")
    mass = [r for r in rows if r["family"] == "mass_scaling" and "error" not in r]
    for r in mass:
        twin = next((t for t in rows if t["family"] in ("speed", "reference")
                     and t["particle"] == r["particle"] and t["diameter"] == r["diameter"]
                     and t["mesh_size"] == r["mesh_size"] and t["penalty"] == r["penalty"]
                     and t["perturbation"] == 0.0 and t["density_scale"] == 1.0
                     and math.isclose(t["platen_speed"],
                                      r["platen_speed"] * math.sqrt(r["density_scale"]))), None)
        if twin is not None:
            lines += ["", "## Mass scaling", "",
                      f"Density x {r['density_scale']:g} at {r['platen_speed']:g} m/s against "
                      f"the density at {twin['platen_speed']:g} m/s: peak "
                      f"{r['peak_force']:.6g} and {twin['peak_force']:.6g} N/m (relative "
                      f"difference {abs(r['peak_force'] / twin['peak_force'] - 1):.1e}), "
                      f"steps {r['steps']} and {twin['steps']}, dt {r['dt']:.4g} and "
                      f"{twin['dt']:.4g} s: the same run, so mass scaling by s buys nothing "
                      f"a speed times sqrt(s) does not."]
    if spread:
        lines += ["", "## Spread over perturbed meshes", "",
                  f"Each setting is also run on {PERTURBED_RUNS} meshes whose interior nodes "
                  f"are moved by up to {100 * PERTURBATION:g} % of h (family 'perturbed'); the "
                  "mesh scatter moves them by up to 15 %.", "",
                  "| family | particle | setting | runs | peak mean (kN/m) | peak CV | "
                  "fragments mean | fragments sd |", "|---|---|---|---|---|---|---|---|"]
        for s in spread:
            lines.append(f"| {s['family']} | {s['particle']} | {s['label']} | {s['runs']} | "
                         f"{s['peak_mean'] / 1e3:.1f} | {_percent(s['peak_cv'])} | "
                         f"{s['fragments_mean']:.2f} | {s['fragments_sd']:.2f} |")
        scatter = [s for s in spread if s["family"] == "mesh_scatter"]
        for s in scatter:
            group = group_spread(table2, s["particle"].split("/")[0]) if "/" in s["particle"] \
                else None
            if group is not None:
                lines += ["", f"Mesh-induced scatter of {s['particle']}: strength CV "
                          f"{_percent(s['peak_cv'])} over {s['runs']} meshes, against CV "
                          f"{_percent(group['cv'])} of the {group['n']} fracture strengths of "
                          f"its Table 2 group (unbiased ML Weibull m {group['m']:.2f}, "
                          f"whose CV is {_percent(weibull_cv(group['m']))}). A group's "
                          f"variance holds the mesh variance: the shape-driven part is "
                          f"about {_percent(_shape_cv(group['cv'], s['peak_cv']))}."]
    return "\n".join(lines) + "\n"


def _shape_cv(group_cv: float, mesh_cv: float) -> float:
    """The CV left to shape once the (independent) mesh variance is taken out."""
    return math.sqrt(max(group_cv**2 - mesh_cv**2, 0.0))


def write_report(rows: list[dict], out, table2=None) -> dict:
    """``accuracy.csv``, ``summary.md`` and ``error_time.png`` in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = with_errors(rows)
    paths = {"csv": write_csv(rows, out / "accuracy.csv"),
             "figure": plot_error_time(rows, out / "error_time.png")}
    (out / "summary.md").write_text(summary_markdown(rows, table2))
    paths["summary"] = out / "summary.md"
    return paths


def _parser(prog: str = "python -m studies accuracy") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description=__doc__.split(
        "\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("accuracy-output"),
                   help="folder of the cases, CSV, summary and figure (default "
                        "accuracy-output)")
    p.add_argument("--reduced", action="store_true",
                   help="a 10 mm disc on a 1 mm mesh: seconds, for the tests")
    p.add_argument("--workers", type=int, default=2,
                   help="worker processes (default 2; 0: in process)")
    p.add_argument("--families", nargs="+", help="only these families of cases (default all)")
    p.add_argument("--report-only", action="store_true", help="write the report from the "
                   "cases already run")
    p.add_argument("--table2", type=Path, default=Path("docs/table2/results.csv"),
                   help="Table 2 results for the group spread beside the mesh scatter "
                        "(default docs/table2/results.csv)")
    return p


def main(argv=None, prog: str = "python -m studies accuracy") -> int:
    args = _parser(prog).parse_args(argv)
    size = "reduced" if args.reduced else "full"
    if args.report_only:
        rows = read_study(args.out, plan(size))
    else:
        rows = run_study(args.out, size, workers=args.workers, families=args.families)
    paths = write_report(rows, args.out, args.table2)
    print(paths["summary"].read_text())
    print(f"wrote {', '.join(str(v) for v in paths.values())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
