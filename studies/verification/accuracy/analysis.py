"""The accuracy study's records read: errors against the references, Pareto fronts,
speed-ups, the adaptive ceiling and the spreads over perturbed meshes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import fdem

from .runs import DEFAULT, PARTICLES, SHORT_SETTLE, TARGET_ERROR, loading_settle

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
    from ...sweep import read_table
    from ...weibull import fit_mle

    if table is None or not Path(table).exists():
        return None
    strengths = np.array([r["crushing_strength"] for r in read_table(table)
                          if r["group"] == group and r["peak_is_fracture"]])
    if len(strengths) < 3:
        return None
    fit = fit_mle(strengths)
    return {"group": group, "n": len(strengths),
            "cv": strengths.std(ddof=1) / strengths.mean(), "m": fit.m_unbiased}


def _setting_label(r) -> str:
    """A setting in words, from its fields: :func:`_label` and the mesh and penalty where
    they differ from the defaults."""
    parts = [_label(r)]
    if r["mesh_size"] != DEFAULT.mesh_size:
        parts.append(f"h {r['mesh_size'] * 1e3:g} mm")
    if r["penalty"] != DEFAULT.penalty:
        parts.append(f"kn {r['penalty']} E/h")
    return ", ".join(parts)


def _particle_order(name: str) -> int:
    return PARTICLES.index(name) if name in PARTICLES else len(PARTICLES)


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
