"""Report of a crushing sweep against seed 003: per-group statistics, findings, figures.

``write_report(table, out)`` reads a sweep's ``results.csv`` (:func:`studies.sweep.read_table`)
and writes ``report.md`` and figures (PNG and PDF) into ``out``:

- per group: cases, fracture peaks used, mean crushing strength with its percentile
  bootstrap 90 % interval, Weibull m and sigma0 of eqs 27-29 and the unbiased
  maximum-likelihood m with its 90 % bounds (:mod:`studies.weibull`), fragment number and
  elastic energy at peak (mean and standard deviation), F_D intact and broken;
- the F_D-strength lines (:mod:`studies.strength_fractal`) for the intact and the broken F_D;
- the paper's qualitative findings, each marked held only where the bootstrap 90 %
  interval of the difference (extreme groups of an index) or of the slope excludes zero
  with the paper's sign ("EI negligible": held where the interval includes zero);
- beside the paper's numbers where it gives them.

Only rows without an error whose peak came with a crack (``peak_is_fracture``) give
strengths; the others are counted. Energies are per metre of thickness (J/m).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from fdem.errors import InvalidInputError

from .bootstrap import as_numbers, check_bootstrap, percentile_interval
from .strength_fractal import fractal_strength_relation
from .weibull import fit_mle, fit_rank_regression, survival_probabilities

__all__ = ["GroupSummary", "PAPER", "bootstrap_interval", "difference_interval", "findings",
           "group_summaries", "write_report"]

#: What seed 003 reports in numbers (MPa, J; None where it gives none).
PAPER = {
    "mean_strength": {"Rd=0.5": 2.81, "Rd=0.7": 3.36, "Rd=0.9": 3.69},
    "weibull_m": {"EI=0.6": 4.40, "EI=0.75": 5.06, "EI=0.9": 4.61, "Rg=0.001": 4.20,
                  "Rg=0.002": 6.00, "Rg=0.003": 7.41},
    "fragments": {"Rg=0.001": 37.0, "Rg=0.003": 20.0},
    "elastic_energy": {"Rg=0.001": 0.92, "Rg=0.003": 0.30},
    "fd_line": (-0.049, 1.952, 0.99),  # F_D = a sigma_f (MPa) + b, R^2
}

INDICES = ("EI", "Rd", "Rg")


def bootstrap_interval(values, statistic=np.mean, confidence: float = 0.90,
                       resamples: int = 4000, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic`` (one sample)."""
    check_bootstrap(confidence, resamples)
    (values,) = as_numbers("values", values)
    if len(values) < 2:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    draws = values[rng.integers(0, len(values), (resamples, len(values)))]
    return percentile_interval(statistic(draws, axis=1), confidence)


def difference_interval(a, b, confidence: float = 0.90, resamples: int = 4000,
                        seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of mean(b) - mean(a), resampling both samples
    independently; (nan, nan) if either has fewer than two values."""
    check_bootstrap(confidence, resamples)
    a, b = as_numbers("a and b", a, b)
    if len(a) < 2 or len(b) < 2:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    da = a[rng.integers(0, len(a), (resamples, len(a)))].mean(axis=1)
    db = b[rng.integers(0, len(b), (resamples, len(b)))].mean(axis=1)
    return percentile_interval(db - da, confidence)


class GroupSummary(NamedTuple):
    name: str
    cases: int
    errors: int
    strengths: np.ndarray   # Pa, fracture peaks only
    mean: float
    interval: tuple[float, float]
    rank: object            # WeibullFit or None
    mle: object             # MaximumLikelihoodFit or None
    fragments: np.ndarray
    energy: np.ndarray      # J/m
    fd_intact: np.ndarray
    fd_broken: np.ndarray


def _groups(rows):
    names = []
    for row in rows:
        if row["group"] not in names:
            names.append(row["group"])
    return names


def group_summaries(rows, confidence: float = 0.90, seed: int = 0) -> list[GroupSummary]:
    """One summary per group, in the order the groups first appear (``rows`` those of
    :func:`studies.sweep.read_table`)."""
    check_bootstrap(confidence, 4000)
    needed = ("group", "crushing_strength", "peak_is_fracture", "n_fragments",
              "elastic_energy_at_peak", "fractal_dimension_intact", "fractal_dimension_broken")
    for row in rows:
        if not isinstance(row, dict) or any(column not in row for column in needed):
            raise InvalidInputError(f"rows must be those of studies.sweep.read_table, with "
                                    f"the columns {list(needed)}")
    summaries = []
    for name in _groups(rows):
        group = [r for r in rows if r["group"] == name]
        valid = [r for r in group if not r.get("error")]
        used = [r for r in valid if r["peak_is_fracture"]]
        strengths = np.array([r["crushing_strength"] for r in used], dtype=float)
        rank = mle = None
        if len(strengths) >= 3:
            rank = fit_rank_regression(strengths)
            mle = fit_mle(strengths, confidence)
        summaries.append(GroupSummary(
            name=name, cases=len(group), errors=len(group) - len(valid), strengths=strengths,
            mean=float(strengths.mean()) if len(strengths) else math.nan,
            interval=bootstrap_interval(strengths, confidence=confidence, seed=seed),
            rank=rank, mle=mle,
            fragments=np.array([r["n_fragments"] for r in used], dtype=float),
            energy=np.array([r["elastic_energy_at_peak"] for r in used], dtype=float),
            fd_intact=np.array([r["fractal_dimension_intact"] for r in used], dtype=float),
            fd_broken=np.array([r["fractal_dimension_broken"] for r in used], dtype=float)))
    return summaries


def _by_index(summaries, index):
    return [s for s in summaries if s.name.startswith(f"{index}=")]


def findings(summaries, confidence: float = 0.90, seed: int = 0) -> list[dict]:
    """The paper's qualitative findings against these results (module notes)."""
    check_bootstrap(confidence, 4000)
    if not all(isinstance(s, GroupSummary) for s in summaries):
        raise InvalidInputError("summaries must be those of group_summaries")
    out = []

    def extreme(index, field):
        groups = _by_index(summaries, index)
        if len(groups) < 2:
            return None
        first, last = groups[0], groups[-1]
        a, b = getattr(first, field), getattr(last, field)
        if len(a) < 2 or len(b) < 2:
            return None
        return (first.name, last.name, float(np.mean(b) - np.mean(a)),
                difference_interval(a, b, confidence, seed=seed))

    def add(statement, result, sign, scale=1.0, unit=""):
        if result is None:
            return
        first, last, diff, (low, high) = result
        if sign == 0:
            held = low <= 0 <= high
        else:
            held = (low > 0) if sign > 0 else (high < 0)
        out.append({"finding": statement, "comparison": f"{last} - {first}",
                    "difference": f"{diff * scale:+.3g}{unit}",
                    "interval": f"[{low * scale:+.3g}, {high * scale:+.3g}]{unit}",
                    "held": held})

    add("EI has a negligible effect on strength", extreme("EI", "strengths"), 0, 1e-6, " MPa")
    add("Rd raises strength", extreme("Rd", "strengths"), +1, 1e-6, " MPa")
    add("Rd raises the fragment number", extreme("Rd", "fragments"), +1)
    add("Rg lowers strength", extreme("Rg", "strengths"), -1, 1e-6, " MPa")
    add("Rg lowers the fragment number", extreme("Rg", "fragments"), -1)
    add("Rg lowers the elastic energy at peak", extreme("Rg", "energy"), -1, 1.0, " J/m")
    strengths = np.concatenate([s.strengths for s in summaries])
    for label, field in (("intact", "fd_intact"), ("broken", "fd_broken")):
        fd = np.concatenate([getattr(s, field) for s in summaries])
        try:
            rel = fractal_strength_relation(strengths * 1e-6, fd, confidence, seed=seed)
        except ValueError:
            continue
        low, high = rel.slope_interval
        out.append({"finding": f"F_D ({label}) falls as strength rises",
                    "comparison": "slope of F_D on strength",
                    "difference": f"{rel.slope:+.3g} /MPa (R^2 {rel.r2:.2f})",
                    "interval": f"[{low:+.3g}, {high:+.3g}] /MPa", "held": high < 0})
    return out


def _figure(name, out, fig):
    for ext in ("png", "pdf"):
        fig.savefig(out / f"{name}.{ext}", dpi=120)


def _figures(summaries, rows, folder, out) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
    fig2, axes2 = plt.subplots(1, 3, figsize=(12, 3.6))
    for ax, ax2, index in zip(axes, axes2, INDICES, strict=True):
        if not _by_index(summaries, index):
            ax.set_axis_off()
            ax2.set_axis_off()
            continue
        for k, s in enumerate(_by_index(summaries, index)):
            if len(s.strengths) < 3:
                continue
            sigma = np.sort(s.strengths) * 1e-6
            ps = survival_probabilities(len(sigma))
            ax.plot(sigma, ps, "o-", ms=3, color=f"C{k}", label=s.name)
            x = np.log(sigma)
            ax2.plot(x, np.log(np.log(1 / ps)), "o", ms=3, color=f"C{k}", label=s.name)
            grid = np.linspace(x.min(), x.max(), 20)
            ax2.plot(grid, s.rank.m * (grid - math.log(s.rank.sigma0 * 1e-6)), "-",
                     color=f"C{k}", lw=1)
            ax2.plot(grid, s.mle.m * (grid - math.log(s.mle.sigma0 * 1e-6)), "--",
                     color=f"C{k}", lw=1)
        ax.set_xlabel("crushing strength (MPa)")
        ax.set_title(index)
        ax2.set_xlabel("ln strength (MPa)")
        ax2.set_title(f"{index}: eq 28 (solid), MLE (dashed)")
        for panel in (ax, ax2):
            if panel.get_legend_handles_labels()[0]:
                panel.legend(frameon=False, fontsize=8)
    axes[0].set_ylabel("survival probability (eq 29)")
    axes2[0].set_ylabel("ln ln (1 / P_s)")
    fig.tight_layout()
    fig2.tight_layout()
    _figure("survival", out, fig)
    _figure("weibull", out, fig2)
    written += ["survival", "weibull"]

    fig, axes = plt.subplots(2, 3, figsize=(12, 6))
    for j, index in enumerate(INDICES):
        groups = [g for g in _by_index(summaries, index) if len(g.strengths)]
        if not groups:
            axes[0, j].set_axis_off()
            axes[1, j].set_axis_off()
            continue
        values = [float(g.name.split("=")[1]) for g in groups]
        means = [g.mean * 1e-6 for g in groups]
        err = np.array([[g.mean - g.interval[0], g.interval[1] - g.mean] for g in groups]).T
        axes[0, j].errorbar(values, means, yerr=err * 1e-6, fmt="o-", capsize=3)
        axes[0, j].set_xlabel(index)
        axes[0, j].set_ylabel("mean strength (MPa), 90 % bootstrap")
        axes[1, j].errorbar(values, [g.fragments.mean() for g in groups],
                            yerr=[g.fragments.std() for g in groups], fmt="s-", capsize=3)
        axes[1, j].set_xlabel(index)
        axes[1, j].set_ylabel("fragments (mean, sd)")
    fig.tight_layout()
    _figure("strength_fragments", out, fig)
    written.append("strength_fragments")

    fig, ax = plt.subplots(figsize=(5, 4))
    sigma = np.concatenate([s.strengths for s in summaries]) * 1e-6
    for label, field, marker in (("intact", "fd_intact", "o"), ("broken", "fd_broken", "x")):
        fd = np.concatenate([getattr(s, field) for s in summaries])
        ax.plot(sigma, fd, marker, ms=4, label=f"F_D {label}")
        try:
            rel = fractal_strength_relation(sigma, fd)
            grid = np.linspace(sigma.min(), sigma.max(), 10)
            ax.plot(grid, rel.slope * grid + rel.intercept, "-", lw=1)
        except ValueError:
            pass
    ax.set_xlabel("crushing strength (MPa)")
    ax.set_ylabel("fractal dimension")
    ax.legend(frameon=False)
    fig.tight_layout()
    _figure("fractal_strength", out, fig)
    written.append("fractal_strength")

    # a gallery: the first fracture case of every group
    import fdem
    from fdem.post.plot import plot_crack_pattern

    names = _groups(rows)
    cols = 3
    fig, axes = plt.subplots(math.ceil(len(names) / cols), cols, figsize=(10, 10),
                             squeeze=False)
    for ax, name in zip(axes.ravel(), names, strict=False):
        row = next((r for r in rows if r["group"] == name and not r.get("error")
                    and r["peak_is_fracture"] and r.get("result_file")), None)
        ax.set_axis_off()
        if row is None:
            continue
        plot_crack_pattern(fdem.load_result(folder / row["result_file"]), ax=ax)
        ax.set_title(f"{row['case_id']}", fontsize=8)
    fig.tight_layout()
    _figure("crack_gallery", out, fig)
    written.append("crack_gallery")
    plt.close("all")
    return written


def write_report(table, out, disc_strength: float | None = None, title: str = "Table 2",
                 wall_time: float | None = None) -> Path:
    """Write ``report.md`` and the figures for the sweep table (``results.csv`` or its
    folder) into ``out``; return the report's path."""
    from .sweep import read_table

    table = Path(table)
    folder = table if table.is_dir() else table.parent
    rows = read_table(table)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summaries = group_summaries(rows)
    figures = _figures(summaries, rows, folder, out)
    lines = [f"# {title}: our results beside seed 003", ""]
    n_used = sum(len(s.strengths) for s in summaries)
    lines.append(f"{len(rows)} cases, {sum(s.errors for s in summaries)} stopped with an "
                 f"error, {n_used} fracture peaks used as strengths. Strengths in MPa "
                 "(0.9 F'/d), elastic energy at peak in J per metre of thickness (a slab of "
                 "thickness t stores t times it; the paper reports J without a thickness).")
    if wall_time is not None:
        lines.append(f"Wall time of the run: {wall_time / 60:.1f} min.")
    if disc_strength is not None:
        lines.append(f"Disc of the same area (reference): {disc_strength * 1e-6:.3f} MPa.")
    lines += ["", "| group | cases | errors | used | mean strength [90 % bootstrap] | "
              "paper mean | m (eq 28) | sigma0 | R^2 | m MLE unbiased [90 %] | paper m | "
              "fragments | paper fragments | E at peak (J/m) | paper E (J) | F_D intact | "
              "F_D broken |", "|" + "---|" * 17]
    for s in summaries:
        rank = (f"{s.rank.m:.2f} | {s.rank.sigma0 * 1e-6:.3f} | {s.rank.r2:.3f}"
                if s.rank else "- | - | -")
        mle = (f"{s.mle.m_unbiased:.2f} [{s.mle.m_bounds[0]:.2f}, {s.mle.m_bounds[1]:.2f}]"
               if s.mle else "-")
        paper = [PAPER[key].get(s.name) for key in ("mean_strength", "weibull_m",
                                                    "fragments", "elastic_energy")]
        cell = [("-" if v is None else f"{v:g}") for v in paper]
        if not len(s.strengths):
            lines.append(f"| {s.name} | {s.cases} | {s.errors} | 0 |" + " - |" * 13)
            continue
        lines.append(
            f"| {s.name} | {s.cases} | {s.errors} | {len(s.strengths)} | "
            f"{s.mean * 1e-6:.3f} [{s.interval[0] * 1e-6:.3f}, {s.interval[1] * 1e-6:.3f}] | "
            f"{cell[0]} | {rank} | {mle} | {cell[1]} | "
            f"{s.fragments.mean():.2f} +- {s.fragments.std():.2f} | {cell[2]} | "
            f"{s.energy.mean():.3f} +- {s.energy.std():.3f} | {cell[3]} | "
            f"{np.nanmean(s.fd_intact):.4f} | {np.nanmean(s.fd_broken):.4f} |")
    middle = [s for s in summaries if s.name in ("EI=0.75", "Rd=0.7", "Rg=0.002")]
    if len(middle) == 3:
        lines += ["", "The three middle groups share one target (EI 0.75, Rd 0.7, Rg 0.002) "
                  "but are independent samples: their means "
                  + ", ".join(f"{s.name} {s.mean * 1e-6:.3f}" for s in middle)
                  + " MPa show the sampling spread of a group of this size (the paper's "
                  "three middle groups also report different strengths)."]
    a, b, r2 = PAPER["fd_line"]
    lines += ["", "## F_D against crushing strength", "",
              f"Paper: F_D = {a} sigma_f + {b} (MPa), R^2 = {r2}.", "",
              "| F_D | slope (/MPa) [90 % bootstrap] | intercept | R^2 | particles |",
              "|---|---|---|---|---|"]
    strengths = np.concatenate([s.strengths for s in summaries]) * 1e-6
    for label, field in (("intact", "fd_intact"), ("broken", "fd_broken")):
        fd = np.concatenate([getattr(s, field) for s in summaries])
        try:
            rel = fractal_strength_relation(strengths, fd)
        except ValueError as error:
            lines.append(f"| {label} | {error} | | | |")
            continue
        lines.append(f"| {label} | {rel.slope:+.4f} [{rel.slope_interval[0]:+.4f}, "
                     f"{rel.slope_interval[1]:+.4f}] | {rel.intercept:.4f} | {rel.r2:.3f} | "
                     f"{rel.n} |")
    lines += ["", "## The paper's findings", "",
              "| finding | comparison | ours | 90 % bootstrap | held |", "|---|---|---|---|---|"]
    for f in findings(summaries):
        lines.append(f"| {f['finding']} | {f['comparison']} | {f['difference']} | "
                     f"{f['interval']} | {'yes' if f['held'] else 'no'} |")
    lines += ["", "Figures: " + ", ".join(f"`{name}.png`" for name in figures)
              + " (and PDF)."]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
