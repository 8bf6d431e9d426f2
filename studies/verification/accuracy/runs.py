"""The plan of the accuracy study: its settings, one run, and the running (see
:mod:`studies.verification.accuracy`)."""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import fdem
import shapes

from ...cases import done_cases, pack_cases, perturbed_mesh, read_cases, run_cases

log = logging.getLogger("studies.verification.accuracy")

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

    from ...libraries import write_libraries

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
    factor = None if setting.penalty == "table" else float(setting.penalty)
    result = fdem.crush(mesh, material, setting.mesh_size, cohesive_factor=factor,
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
    done = done_cases(out / "cases")
    for s in settings:
        key = (s.particle, s.diameter)
        if key not in contours and s.case_id not in done:
            contours[key] = particle_contour(s.particle, out / "libraries", s.diameter)
    run_cases(out / "cases", [(s.case_id, (s, contours[s.particle, s.diameter]))
                              for s in settings if (s.particle, s.diameter) in contours],
              _task, workers, "accuracy")
    # the records kept under docs/validation are one file, not one per case
    pack_cases(out / "cases")
    return read_study(out, settings)


def read_study(out, settings=None) -> list[dict]:
    """The records of ``<out>/cases`` and its pack ``<out>/cases.jsonl`` (of ``settings``
    only, if given)."""
    return read_cases(Path(out) / "cases",
                      None if settings is None else [s.case_id for s in settings])


