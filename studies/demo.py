"""The README's main job: a few particles of three roundness groups crushed, summarised.

For every particle of the given libraries: ``fdem.crush`` at the given mesh size (default
settings otherwise), its result saved as ``results/<group>_<i>.npz`` (a particle whose file
already loads is not crushed again, so an interrupted demo resumes), one row in
``crushing.csv``; then per group the rank-regression Weibull fit of eqs 27-29
(:mod:`studies.weibull`) and the maximum-likelihood modulus with its 90 % bounds,
printed, and the survival probabilities drawn in ``survival.png`` with the
force-displacement curves in ``force_displacement.png``.
"""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np

import fdem

from .weibull import fit_mle, fit_rank_regression, survival_probabilities

log = logging.getLogger(__name__)

COLUMNS = ["group", "particle", "peak_is_fracture", "peak_force", "crushing_strength",
           "brazilian_strength",
           "displacement_at_peak", "elastic_energy_at_peak", "n_fragments",
           "energy_balance_error", "dt", "steps", "wall_time", "stop_reason"]



def crush_libraries(out_dir, libraries: dict, mesh_size: float = 2e-3,
                    progress: bool = False) -> dict[str, list]:
    """Crush every particle (``fdem.crush``'s defaults but the mesh size); return the
    results by group.

    ``progress``: a bar per particle crushed (:func:`fdem.run`)."""
    out = Path(out_dir)
    (out / "results").mkdir(parents=True, exist_ok=True)
    results: dict[str, list] = {}
    rows = []
    for name, library in libraries.items():
        results[name] = []
        for i, contour in enumerate(library.contours):
            path = out / "results" / f"{name.replace('=', '_')}_{i}.npz"
            result = None
            if path.exists():
                try:
                    result = fdem.load_result(path)
                except ValueError as error:
                    log.warning("crushing %s again: %s", path, error)
            if result is None:
                result = fdem.crush(contour, mesh_size=mesh_size, progress=progress)
                result.save(path)
            results[name].append(result)
            rows.append([name, i, result.peak_is_fracture, result.peak_force,
                         result.crushing_strength,
                         result.brazilian_strength, result.displacement_at_peak,
                         result.elastic_energy_at_peak, result.n_fragments,
                         result.energy_balance_error, result.dt, result.steps,
                         result.wall_time, result.stop_reason])
    with open(out / "crushing.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(COLUMNS)
        writer.writerows(rows)
    return results


def summarise(out_dir, results: dict) -> None:
    """Print the Weibull fits and write the two figures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    fig, ax = plt.subplots(figsize=(5, 4))
    fig2, ax2 = plt.subplots(figsize=(6, 4))
    print(f"{'group':<8} {'n':>2} {'mean strength (MPa)':>20} {'m':>7} {'sigma0 (MPa)':>13} "
          f"{'R^2':>6}   {'MLE m unbiased [90 % bounds]':>30}")
    for k, (name, group) in enumerate(results.items()):
        # only peaks that come with a crack are strengths
        strengths = np.array([r.crushing_strength if r.peak_is_fracture else np.nan
                              for r in group])
        found = strengths[np.isfinite(strengths)]
        if len(found) >= 3:
            fit = fit_rank_regression(found)
            mle = fit_mle(found)
            fit_text = (f"{fit.m:>7.2f} {fit.sigma0 / 1e6:>13.3f} {fit.r2:>6.3f}   "
                        f"{mle.m_unbiased:>8.2f} [{mle.m_bounds[0]:.2f}, {mle.m_bounds[1]:.2f}]")
        else:
            fit_text = f"{'(fewer than 3 fracture peaks)':>28}"
        mean = f"{np.mean(found) / 1e6:>20.3f}" if len(found) else f"{'-':>20}"
        print(f"{name:<8} {len(found):>2} {mean} {fit_text}")
        if len(found):
            ax.plot(np.sort(found) / 1e6, survival_probabilities(len(found)), "o-",
                    label=name)
        for r in group:
            ax2.plot(r.displacement * 1e3, r.force * 1e-3, color=f"C{k}", lw=0.8)
    ax.set_xlabel("crushing strength 0.9 F'/d (MPa)")
    ax.set_ylabel("survival probability (eq 29)")
    ax.legend(frameon=False)
    fig.tight_layout()
    fig.savefig(out / "survival.png", dpi=120)
    ax2.set_xlabel("platen displacement (mm)")
    ax2.set_ylabel("mean platen force (kN/m)")
    fig2.tight_layout()
    fig2.savefig(out / "force_displacement.png", dpi=120)
    plt.close(fig)
    plt.close(fig2)
