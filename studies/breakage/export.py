"""Breakage data of a sweep for population-balance and DEM breakage models:
``breakage.csv``, ``fragments.csv``, ``breakage_model.json`` and the figures
(``python -m studies breakage FOLDER``; the fits are :mod:`studies.breakage.fits`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fdem.errors import InvalidInputError

from .fits import (
    DIAGONALS,
    breakage_column,
    hazen_positions,
    jk_fit,
    jk_t10,
    size_grid,
    tavares_cdf,
    tavares_fit,
    vogel_peukert_fit,
    vogel_peukert_probability,
)

__all__ = ["FORMAT", "PARTICLE_COLUMNS", "VERSION", "export"]

#: Format of ``breakage_model.json``.
FORMAT = "fdem-particles.breakage-model"
VERSION = 1
#: Columns of ``breakage.csv`` (units in the names) and the measure each comes from.
PARTICLE_COLUMNS = {
    "d0_m": "d0", "mesh_floor_m": "mesh_floor",
    "specific_fracture_energy_J_per_kg": "specific_fracture_energy",
    "platen_work_peak_J_per_kg": "platen_work_peak", "elastic_peak_J_per_kg": "elastic_peak",
    "fracture_peak_J_per_kg": "fracture_peak", "platen_work_end_J_per_kg": "platen_work_end",
    "elastic_end_J_per_kg": "elastic_end", "fracture_end_J_per_kg": "fracture_end",
    "damping_end_J_per_kg": "damping_end", "friction_end_J_per_kg": "friction_end",
    "t2": "t2", "t4": "t4", "t10": "t10", "t25": "t25", "t50": "t50", "t75": "t75",
    "new_surface_m": "new_surface", "specific_surface_m2_per_kg": "specific_surface",
    "surface_ratio": "surface_ratio", "energy_per_new_surface_J_per_m2":
    "energy_per_new_surface", "loading_stiffness_N_per_m2": "loading_stiffness"}


def _measure_sweep(folder: Path):
    """Per particle of a sweep folder: its row of ``breakage.csv``, its pieces (rows of
    ``fragments.csv``) and what the group fits need."""
    import fdem
    from fdem.post import breakage as fb

    from ..sweep import read_table

    particles, pieces = [], []
    for row in read_table(folder):
        if row.get("error") or not row.get("result_file"):
            continue
        result = fdem.load_result(folder / row["result_file"])
        measures = fb.measures_of(result)
        mesh = result.scene.mesh
        fragments = result.fragments
        feret = fb.piece_sizes(mesh.points, mesh.triangles, fragments.labels,
                               fragments.areas, "min_feret")
        total = fragments.areas.sum()
        for k, (area, d, w) in enumerate(zip(fragments.areas, fragments.diameters, feret,
                                             strict=True)):
            pieces.append({"case_id": row["case_id"], "sample": len(result.history["time"]) - 1,
                           "fragment": k, "area_m2": float(area), "d_eq_m": float(d),
                           "min_feret_m": float(w), "mass_fraction": float(area / total)})
        particles.append({"case_id": row["case_id"], "group": row["group"],
                          "particle": row["particle"], "n_fragments": fragments.n_fragments,
                          "n_pieces": fragments.n_pieces,
                          "strain_end": float(result.displacement[-1] / result.scene.height),
                          "peak_is_fracture": bool(result.peak_is_fracture),
                          **{name: measures[key] for name, key in PARTICLE_COLUMNS.items()},
                          "_areas": fragments.areas, "_sizes": fragments.diameters,
                          "_material": {"solid": result.scene.solid,
                                        "cohesive": result.scene.law}})
    return particles, pieces


def _write_csv(path: Path, rows: list[dict]) -> Path:
    import csv

    columns = [k for k in rows[0] if not k.startswith("_")] if rows else []
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: repr(v) if isinstance(v, float) else v
                             for k, v in row.items() if not k.startswith("_")})
    return path


def _fits(members: list[dict], grid, diagonal: str) -> dict:
    """The fits of one group (a fit that its data cannot support is left out, with why)."""
    energies = np.array([m["specific_fracture_energy_J_per_kg"] for m in members
                         if m["peak_is_fracture"]], dtype=float)
    energies = energies[np.isfinite(energies)]
    size = float(np.mean([m["d0_m"] for m in members]))
    fits: dict = {"n": len(members), "x_m": size}
    if len(energies) >= 3:
        for method in ("regression", "mle"):
            vp = vogel_peukert_fit(energies, size, method)
            fits[f"vogel_peukert_{method}"] = {"f_Mat": vp.f_mat, "W_m,min": vp.w_min,
                                               "xW_m,min": vp.x_w_min}
        tv = tavares_fit(energies)
        fits["tavares"] = {"E50": tv.e50, "sigma": tv.sigma,
                           "Emax": None if math.isinf(tv.emax) else tv.emax}
    else:
        fits["not_fitted"] = "fewer than three fracture peaks"
    ecs = np.array([m["platen_work_end_J_per_kg"] for m in members]) / 3600.0
    t10 = np.array([m["t10"] for m in members], dtype=float)
    if np.isfinite(t10).sum() >= 2 and np.nanmax(t10) > 0:
        jk = jk_fit(ecs, t10)
        fits["jk"] = {"A": jk.A, "b": jk.b, "n": jk.n}
    else:
        fits["jk"] = "t10 not resolved by the mesh (NaN) or zero in every particle"
    columns = [breakage_column(m["_sizes"], m["_areas"], m["d0_m"], grid, diagonal)
               for m in members]
    feeds = {j for j, _ in columns}
    fits["b_ij_columns"] = {str(j): np.nanmean([c for k, c in columns if k == j],
                                               axis=0).tolist() for j in sorted(feeds)}
    return fits


def export(folder, out, n_classes: int = 12, diagonal: str = "retained") -> dict:
    """``breakage.csv``, ``fragments.csv`` and ``breakage_model.json`` of a sweep folder
    (its ``results.csv`` and result files) into ``out``; the paths."""
    import json
    from dataclasses import asdict

    if diagonal not in DIAGONALS:
        raise InvalidInputError(f"diagonal must be one of {DIAGONALS}, got {diagonal!r}")
    size_grid(1.0, n_classes)  # refuses a bad number of classes before any work
    folder, out = Path(folder), Path(out)
    particles, pieces = _measure_sweep(folder)
    if not particles:
        raise InvalidInputError(f"{folder}: no completed case with a result file")
    out.mkdir(parents=True, exist_ok=True)
    grid = size_grid(1.05 * max(p["d0_m"] for p in particles), n_classes)
    groups = {}
    for group in dict.fromkeys(p["group"] for p in particles):
        groups[group] = _fits([p for p in particles if p["group"] == group], grid, diagonal)
    material = particles[0]["_material"]
    model = {"format": FORMAT, "version": VERSION,
             "units": {"energy": "J/kg (specific, 2D: per unit thickness over rho A)",
                       "size": "m", "f_Mat": "kg/(J m)", "xW_m,min": "J m/kg",
                       "E50": "J/kg", "Emax": "J/kg", "jk.b": "t/kWh", "t10": "fraction"},
             "material": {name: None if part is None else
                          json.loads(json.dumps(asdict(part), default=str))
                          for name, part in material.items()},
             "size_grid_m": grid.tolist(), "size_classes": "class i: grid[i+1] <= size < "
             "grid[i]; the last class is the pan", "diagonal": diagonal, "groups": groups}
    paths = {"breakage": _write_csv(out / "breakage.csv", particles),
             "fragments": _write_csv(out / "fragments.csv", pieces),
             "model": out / "breakage_model.json"}
    paths["model"].write_text(json.dumps(_finite(model), indent=1, allow_nan=False) + "\n")
    paths.update(_figures(particles, groups, out))
    return paths


def _finite(value):
    """``value`` with every non-finite float as None: standard JSON has no NaN."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float | np.floating) and not math.isfinite(value):
        return None
    return value


def _figures(particles: list[dict], groups: dict, out: Path) -> dict:
    """``sizes.png`` (mass fraction passing per particle, coloured by group),
    ``t10_energy.png`` and ``survival_energy.png`` (with the fits of each group)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fdem.post import breakage as fb

    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    colour = {g: colours[i % len(colours)] for i, g in enumerate(groups)}
    paths = {}
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for group in groups:
        members = [p for p in particles if p["group"] == group]
        for i, p in enumerate(members):
            size = np.sort(p["_sizes"])
            fraction = fb.passing(p["_sizes"], p["_areas"], size * (1 + 1e-12))
            ax.step(1e3 * size, fraction, where="post", color=colour[group], lw=0.8,
                    label=group if i == 0 else None)
        ax.axvline(1e3 * members[0]["mesh_floor_m"], color="0.5", ls=":", lw=0.8)
    ax.set_xscale("log")
    paths["sizes_figure"] = _finish(fig, ax, "area-equivalent diameter (mm); dotted: three "
                                    "elements across", "mass fraction passing",
                                    out / "sizes.png")

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for group, fits in groups.items():
        members = [p for p in particles if p["group"] == group]
        ecs = np.array([p["platen_work_end_J_per_kg"] for p in members]) / 3600.0
        t10 = np.array([p["t10"] for p in members], dtype=float)
        ax.plot(ecs, 100 * t10, "o", color=colour[group], label=group)
        if isinstance(fits.get("jk"), dict):
            e = np.linspace(0, ecs.max() * 1.2, 100)
            ax.plot(e, 100 * jk_t10(e, fits["jk"]["A"], fits["jk"]["b"]), color=colour[group])
    paths["t10_figure"] = _finish(fig, ax, "specific energy at the end of the test (kWh/t)",
                                  "t10 (%; missing where the mesh does not resolve d0/10)",
                                  out / "t10_energy.png")

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for group, fits in groups.items():
        e = np.sort([p["specific_fracture_energy_J_per_kg"] for p in particles
                     if p["group"] == group and p["peak_is_fracture"]])
        if not len(e):
            continue
        ax.step(e, 1 - hazen_positions(len(e)), where="post", color=colour[group], label=group)
        grid = np.linspace(0, e.max() * 1.3, 200)
        if "tavares" in fits:
            t = fits["tavares"]
            emax = math.inf if t["Emax"] is None else t["Emax"]
            ax.plot(grid, 1 - tavares_cdf(grid, t["E50"], t["sigma"], emax),
                    color=colour[group], ls="--", lw=0.8)
        if "vogel_peukert_mle" in fits:
            v = fits["vogel_peukert_mle"]
            ax.plot(grid, 1 - vogel_peukert_probability(grid, fits["x_m"], v["f_Mat"],
                                                        v["W_m,min"]),
                    color=colour[group], ls=":", lw=0.8)
    paths["survival_figure"] = _finish(
        fig, ax, "specific fracture energy (J/kg)",
        "fraction unbroken (dashed Tavares, dotted Vogel & Peukert)",
        out / "survival_energy.png")
    return paths


def _finish(fig, ax, xlabel: str, ylabel: str, path: Path) -> Path:
    """Label ``ax``, write ``fig`` to ``path`` and close it; the path."""
    import matplotlib.pyplot as plt

    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
