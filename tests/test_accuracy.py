"""The error-against-run-time study, reduced: a 10 mm disc on a 1 mm mesh."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from studies.cases import perturbed_mesh
from studies.verification import accuracy
from studies.weibull import fit_mle


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("accuracy")
    records = accuracy.run_study(out, "reduced", workers=0)
    return out, records


def test_reduced_study_writes_its_report(reduced):
    out, records = reduced
    assert len(records) == len(accuracy.plan("reduced"))
    assert not [r for r in records if "error" in r]
    paths = accuracy.write_report(records, out / "report")
    with open(paths["csv"]) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(records)
    assert tuple(rows[0]) == accuracy.CSV_COLUMNS
    reference = [r for r in rows if r["family"] == "reference"]
    assert len(reference) == 1 and float(reference[0]["error_peak_force"]) == 0.0
    for r in rows:
        # every run has a reference: an error, and the strength shares the peak's error
        # (0.9 F' / d with d fixed)
        assert math.isfinite(float(r["error_peak_force"]))
        assert float(r["error_crushing_strength"]) == pytest.approx(
            float(r["error_peak_force"]), rel=1e-9, abs=1e-15)
        assert float(r["energy_balance_error"]) < 0.01
    assert paths["figure"].stat().st_size > 10_000
    text = paths["summary"].read_text()
    assert "## Mass scaling" in text and "## Spread over perturbed meshes" in text


def test_perturbed_twins_are_grouped_with_their_setting(reduced):
    """The fragment count of a setting is reported over its perturbed twins: they share
    the setting's key, and the summary prints their mean and spread beside its count."""
    out, records = reduced
    constant = next(r for r in records if r["family"] == "speed" and r["platen_speed"] == 0.3)
    twins = [r for r in records if r["family"] == "perturbed"]
    spread = [s for s in accuracy.spreads(records) if s["family"] == "perturbed"]
    assert len(spread) == 1 and spread[0]["runs"] == len(twins) == 2
    assert spread[0]["key"] == accuracy.setting_key(constant)
    counts = np.array([r["n_fragments"] for r in twins])
    assert spread[0]["fragments_mean"] == counts.mean()
    assert spread[0]["fragments_sd"] == pytest.approx(counts.std(ddof=1))
    text = accuracy.summary_markdown(accuracy.with_errors(records))
    assert (f"| {constant['n_fragments']} ({counts.mean():.1f} ± {counts.std(ddof=1):.1f}, 2)"
            in text)


def test_every_setting_of_the_full_plan_has_five_perturbed_twins():
    settings = accuracy.plan("full")
    assert len({s.case_id for s in settings}) == len(settings)
    twins: dict = {}
    for s in settings:
        if s.family == "perturbed":
            twins.setdefault(accuracy.setting_key(vars(s)), []).append(s)
    bases = [s for s in settings if s.family in accuracy.PERTURBED_FAMILIES]
    assert {accuracy.setting_key(vars(s)) for s in bases} == set(twins)
    for group in twins.values():
        assert sorted(t.seed for t in group) == list(range(1, accuracy.PERTURBED_RUNS + 1))
        assert {t.perturbation for t in group} == {accuracy.PERTURBATION}
    # mass scaling is the run at a faster speed, which has its twins
    scaled = next(s for s in settings if s.family == "mass_scaling")
    assert accuracy.setting_key(vars(scaled)) not in twins


def test_mass_scaling_is_a_faster_platen(reduced):
    """Density times s at speed v is the run at the density and speed v sqrt(s): the
    equations of motion in displacement are the same, with time scaled by sqrt(s), so
    the runs agree step for step (the time step, the damping rate and the sampling all
    scale with it)."""
    _, records = reduced
    scaled = next(r for r in records if r["family"] == "mass_scaling")
    twin = next(r for r in records if r["family"] == "speed" and math.isclose(
        r["platen_speed"], scaled["platen_speed"] * math.sqrt(scaled["density_scale"])))
    assert scaled["steps"] == twin["steps"]
    assert scaled["dt"] == pytest.approx(twin["dt"] * math.sqrt(scaled["density_scale"]),
                                         rel=1e-12)
    assert scaled["peak_force"] == pytest.approx(twin["peak_force"], rel=1e-9)
    assert scaled["displacement_at_peak"] == pytest.approx(twin["displacement_at_peak"],
                                                           rel=1e-9)


def test_adaptive_run_is_on_the_front_of_the_reduced_study(reduced):
    """The adaptive 0.03 m/s run (0.3 m/s to a QUADS measure of 0.5) is within 1 % of
    the 0.03 m/s reference in under half its steps (2.1 x fewer when measured)."""
    _, records = reduced
    rows = accuracy.with_errors(records)
    adaptive = next(r for r in rows if r["family"] == "adaptive")
    reference = next(r for r in rows if r["family"] == "reference")
    assert adaptive["error_peak_force"] < 0.01
    assert adaptive["steps"] < reference["steps"] / 2
    assert adaptive["speed_change_work"] != 0.0


def test_adaptive_run_stays_under_the_ceiling_of_its_constant_twin(reduced):
    """A controller slow from the first damage through the peak cannot save more than
    the share of the constant run outside that window: the reduced adaptive run, slow
    from a QUADS measure of 0.5 (before any damage), saves less than the loose ceiling
    read from the 0.03 m/s reference's history."""
    _, records = reduced
    adaptive = next(r for r in records if r["family"] == "adaptive")
    reference = next(r for r in records if r["family"] == "reference")
    ceiling = accuracy.adaptive_ceiling(reference)
    assert 0.0 < reference["time_first_damage"] < reference["time_peak"]
    assert reference["time_peak"] <= reference["time_peak_found"] <= reference["final_time"]
    assert 1.0 < ceiling["finite"] < ceiling["strict"] < ceiling["loose"]
    assert reference["steps"] / adaptive["steps"] < ceiling["loose"]


def test_adaptive_ceiling_of_a_known_history():
    record = {"time_first_damage": 0.4, "time_peak": 0.6, "time_peak_found": 0.7,
              "final_time": 1.0, "settle_period": 0.02}
    ceiling = accuracy.adaptive_ceiling(record, settle=5.0)
    assert ceiling["loose"] == pytest.approx(1.0 / 0.2)
    assert ceiling["strict"] == pytest.approx(1.0 / (0.3 + 0.1))
    # 10 times faster outside the window: the approach (0.4) and what follows (0.3)
    assert ceiling["finite"] == pytest.approx(1.0 / (0.3 + 0.1 + 0.07))
    assert ceiling["damage_fraction"] == pytest.approx(0.4 / 0.6)
    # an elastic peak (no damage before it) bounds nothing; no damage at all, no ceiling
    assert accuracy.adaptive_ceiling({**record, "time_first_damage": 0.65})["loose"] == math.inf
    assert math.isnan(accuracy.adaptive_ceiling({**record, "time_first_damage": math.nan})[
        "loose"])


def test_resumed_study_runs_nothing_again(reduced, monkeypatch):
    out, records = reduced
    monkeypatch.setattr(accuracy.runs, "run_setting", lambda *a: pytest.fail("ran again"))
    again = accuracy.run_study(out, "reduced", workers=0)
    assert [r["case_id"] for r in again] == [r["case_id"] for r in records]


def test_a_finished_study_keeps_its_records_in_one_pack(reduced):
    """Case files are written to a temporary name and renamed while the study runs; once
    it has finished they are one pack, a line per case, and no file or temporary is
    left."""
    out, records = reduced
    assert not (out / "cases").exists()
    lines = (out / "cases.jsonl").read_text().splitlines()
    assert [json.loads(line)["name"] for line in lines] == [r["case_id"] for r in records]
    assert not list(out.glob("*.tmp"))


def test_pareto_front_of_known_points():
    times = [1.0, 2.0, 3.0, 4.0, 2.0, 0.5]
    errors = [0.10, 0.05, 0.07, 0.01, 0.03, 0.20]
    # 0.5 s (0.20), 1 s (0.10), 2 s (0.03 beats 0.05), 4 s (0.01); 3 s is beaten by 2 s
    assert accuracy.pareto_front(times, errors).tolist() == [5, 0, 4, 3]


def test_shared_front_takes_the_worst_particle_and_the_summed_time():
    def row(particle, speed, error, wall, steps, **fields):
        setting = accuracy.Setting("speed", particle, speed, **fields)
        return {**vars(setting), "case_id": setting.case_id, "error_peak_force": error,
                "wall_time": wall, "steps": steps}

    rows = [row("a", 0.1, 0.30, 1.0, 10), row("b", 0.1, 0.01, 2.0, 20),    # worst 0.30, 3 s
            row("a", 0.03, 0.01, 3.0, 30), row("b", 0.03, 0.02, 3.0, 30),  # worst 0.02, 6 s
            row("a", 0.01, 0.00, 9.0, 90), row("b", 0.01, 0.05, 1.0, 10),  # worst 0.05, 10 s
            row("a", 1.0, 0.0, 0.1, 1),                                     # a only: dropped
            row("b", 0.03, 0.0, 0.1, 1, mesh_size=2e-3)]                    # another mesh
    shared = accuracy.shared_front(rows)
    assert [r["platen_speed"] for r in shared] == [0.1, 0.03, 0.01]
    assert [r["worst_error"] for r in shared] == [0.30, 0.02, 0.05]
    assert [r["worst"] for r in shared] == ["a", "b", "b"]
    assert [r["steps"] for r in shared] == [30, 60, 100]
    assert [r["on_front"] for r in shared] == [True, True, False]


def test_weibull_cv():
    # m = 1 is the exponential distribution (CV 1); CV about 1.2 / m for m of 3-10
    assert accuracy.weibull_cv(1.0) == pytest.approx(1.0)
    assert accuracy.weibull_cv(2.0) == pytest.approx(math.sqrt(4 / math.pi - 1))
    assert accuracy.weibull_cv(5.0) == pytest.approx(0.229, abs=1e-3)


def test_perturbed_mesh_keeps_the_boundary():
    import fdem

    theta = np.linspace(0.0, 2.0 * np.pi, 200, endpoint=False)
    mesh = fdem.mesh_contour(5e-3 * np.column_stack([np.cos(theta), np.sin(theta)]), 1e-3)
    moved = perturbed_mesh(mesh, 0.25, 1, 1e-3)
    boundary = np.unique(np.asarray(mesh.boundary_edges).ravel())
    shift = np.abs(np.asarray(moved.points) - np.asarray(mesh.points))
    np.testing.assert_array_equal(shift[boundary], 0.0)
    interior = np.setdiff1d(np.arange(len(shift)), boundary)
    assert 0.0 < shift[interior].max() <= 0.25e-3
    assert moved.quality.min_angle > 5.0


def test_group_spread_reports_the_unbiased_modulus():
    """The Weibull spread beside the mesh scatter uses the unbiased ML modulus (ASTM C1239
    practice), as the Table 2 report does: computed here from the committed Table 2 rows
    read with the csv module."""
    table = Path(__file__).parents[1] / "docs" / "validation" / "table2" / "results.csv"
    with open(table) as f:
        rows = [r for r in csv.DictReader(f)
                if r["group"] == "Rd=0.5" and r["peak_is_fracture"] == "True"]
    strengths = np.array([float(r["crushing_strength"]) for r in rows])
    spread = accuracy.group_spread(table, "Rd=0.5")
    fit = fit_mle(strengths)
    assert spread["n"] == len(strengths) >= 3
    assert spread["m"] == pytest.approx(fit.m_unbiased, rel=1e-12)
    assert fit.m_unbiased < fit.m  # the ML modulus is biased high for small samples
    assert spread["cv"] == pytest.approx(strengths.std(ddof=1) / strengths.mean(), rel=1e-12)
