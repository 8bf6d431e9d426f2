"""studies.strength_fractal (the F_D-strength line), studies.report (group statistics, the
paper's findings by bootstrap, the written report) and the weibull / report commands."""

from pathlib import Path

import numpy as np
import pytest

from studies.cli import main
from studies.report import bootstrap_interval, findings, group_summaries, write_report
from studies.strength_fractal import fractal_strength_relation
from studies.sweep import Sweep, run_sweep


def test_fractal_line_recovers_an_exact_line():
    sigma = np.linspace(1e6, 4e6, 20)
    rel = fractal_strength_relation(sigma, 1.952 - 0.049e-6 * sigma)
    assert rel.slope == pytest.approx(-0.049e-6, rel=1e-10)
    assert rel.intercept == pytest.approx(1.952, rel=1e-12)
    assert rel.r2 == pytest.approx(1.0, abs=1e-12)
    assert rel.slope_interval[0] == pytest.approx(rel.slope_interval[1], rel=1e-8)


def test_fractal_line_interval_covers_the_slope_at_its_level():
    """Noisy lines: the 90 % bootstrap interval of the slope covers the true one in about
    90 % of samples (percentile bootstrap undercovers a little at 40 points)."""
    rng = np.random.default_rng(3)
    covered = 0
    for trial in range(200):
        sigma = rng.uniform(1, 4, 40)
        fd = 1.95 - 0.05 * sigma + rng.normal(0, 0.01, 40)
        low, high = fractal_strength_relation(sigma, fd, resamples=500, seed=trial).slope_interval
        covered += low < -0.05 < high
    assert 0.8 <= covered / 200 <= 0.96


@pytest.mark.parametrize("strengths, dimensions, message", [
    ([1, 2], [1, 2], "at least 3"),
    ([1, 2, 3], [1, 2], "differ in length"),
    ([2, 2, 2], [1, 2, 3], "all strengths are equal"),
])
def test_fractal_line_refuses_bad_input(strengths, dimensions, message):
    with pytest.raises(ValueError, match=message):
        fractal_strength_relation(strengths, dimensions)


def _rows(rng, name, mean, n=20, fragments=2.0):
    return [{"group": name, "error": "", "peak_is_fracture": True,
             "crushing_strength": float(v), "n_fragments": fragments + (i % 3),
             "elastic_energy_at_peak": 1.0, "fractal_dimension_intact": 1.8 - 0.01 * v / 1e6,
             "fractal_dimension_broken": 1.8}
            for i, v in enumerate(rng.normal(mean, 0.05 * mean, n))]


def test_findings_are_held_only_beyond_their_bootstrap_interval():
    rng = np.random.default_rng(11)
    rows = (_rows(rng, "EI=0.6", 2e6) + _rows(rng, "EI=0.75", 2e6) + _rows(rng, "EI=0.9", 2e6)
            + _rows(rng, "Rd=0.5", 2e6) + _rows(rng, "Rd=0.7", 2.5e6) + _rows(rng, "Rd=0.9", 3e6)
            + _rows(rng, "Rg=0.001", 2e6) + _rows(rng, "Rg=0.002", 2e6)
            + _rows(rng, "Rg=0.003", 2e6))
    rows.append({**rows[0], "error": "InstabilityError: ...", "crushing_strength": np.nan})
    summaries = group_summaries(rows)
    assert summaries[0].errors == 1 and len(summaries[0].strengths) == 20
    held = {f["finding"]: f["held"] for f in findings(summaries)}
    assert held["EI has a negligible effect on strength"]
    assert held["Rd raises strength"]
    assert not held["Rg lowers strength"]
    assert held["F_D (intact) falls as strength rises"]
    assert not held["F_D (broken) falls as strength rises"]


def test_bootstrap_interval_covers_the_mean_at_its_level():
    rng = np.random.default_rng(5)
    covered = 0
    for trial in range(200):
        sample = rng.normal(1.0, 0.2, 20)
        low, high = bootstrap_interval(sample, resamples=1000, seed=trial)
        covered += low < 1.0 < high
    assert 0.82 <= covered / 200 <= 0.96


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep")
    sweep = Sweep(groups=["Rd=0.5", "Rd=0.9"], n=3,
                  solver={"mesh_size": 4e-3, "stop": {"strain": 0.02, "post_peak": 0.5}})
    run_sweep(sweep, out, workers=0, progress=False)
    return out


def test_report_is_written_with_its_tables_and_figures(small_sweep, tmp_path):
    path = write_report(small_sweep, tmp_path, title="tiny")
    text = path.read_text()
    for heading in ("# tiny: our results beside seed 003", "## F_D against crushing strength",
                    "## The paper's findings", "| Rd=0.5 | 3 |", "| Rd=0.9 | 3 |"):
        assert heading in text
    for name in ("survival", "weibull", "strength_fragments", "fractal_strength",
                 "crack_gallery"):
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
        assert (tmp_path / f"{name}.pdf").exists()


def test_weibull_and_report_commands(small_sweep, tmp_path, capsys):
    assert main(["weibull", str(small_sweep)]) == 0
    assert "Rd=0.5" in capsys.readouterr().out
    assert main(["weibull", str(small_sweep), "--column", "nothing"]) == 2
    assert "no column 'nothing'" in capsys.readouterr().err
    assert main(["report", str(small_sweep), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "report.md").exists()
