"""The crushing phase: past the peak to large strain, the particle that blew up, the family
of the stability suite at its reduced size.

``tests/data/crushing_reproduction.npz`` holds the contour of
``shapes.generate_library(EI=0.75, Rd=0.9, Rg=1e-4, n=4, tolerance=0.05, seed=12)``
particle 0 and its 1 mm mesh (gmsh 4.15.2; other gmsh versions mesh it differently). With
platen friction 0.5 and ``AdaptiveLoading(fast=0.3, onset=0.5, post_peak=0.3, settle=1)``
it stopped with ``InstabilityError`` at step 161,630 on its way to 10 % strain: a chip
folded over a neighbour it shared one corner with, out of contact because the corner's
copies stayed together, until they parted with the whole overlap inside
(``docs/validation/stability``). The full run is in the crushing-phase family (``python -m
studies crushing-phase``); here it runs at 1 m/s after the peak to 3 % strain, where the
faces that failures free already met the platens (they passed through them before they
had platen contact).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import fdem

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def reproduction():
    data = np.load(DATA / "crushing_reproduction.npz")
    mesh = fdem.TriMesh(data["points"], data["triangles"])
    loading = fdem.AdaptiveLoading(fast=0.3, onset=0.5, post_peak=1.0, settle=1)
    return fdem.crush(mesh, mesh_size=1e-3, stop=fdem.Stop(strain=0.03),
                      platens=fdem.Platens(friction=0.5), loading=fdem.Loading(adaptive=loading))


def test_the_particle_that_blew_up_crushes_with_no_node_through_a_platen(reproduction):
    result = reproduction
    assert result.stop_reason == "displacement"
    assert result.energy_balance_error < 0.01
    x = result.state["final_positions"]
    bottom, top = result.scene.platen_surfaces
    top -= result.history["displacement"][-1]
    beyond = (x[:, 1] < bottom - 0.1 * 1e-3) | (x[:, 1] > top + 0.1 * 1e-3)
    assert beyond.sum() == 0, f"{beyond.sum()} nodes lie beyond the platens"
    assert result.n_fragments >= 3


def test_the_crushing_phase_records_fragments_and_the_step_at_every_sample(reproduction):
    """N_f and the pieces at every sample (from 1 before the peak to several at 3 %), and
    the stable step and its limiting term at every sample: the step follows the limit,
    which only falls (freed faces add platen rows)."""
    h = reproduction.history
    assert h["n_fragments"][0] == 1 and h["n_fragments"][-1] == reproduction.n_fragments
    assert np.all(np.diff(h["n_pieces"]) >= 0)
    limit = reproduction.dt_limit
    assert np.all(h["dt"] <= 0.8 * h["dt_limit"] * (1 + 1e-12))
    assert h["dt_limit"][0] == pytest.approx(limit) and np.all(np.diff(h["dt_limit"]) <= 0)
    names = [fdem.result.LIMITING_TERMS[int(code)] for code in h["dt_limiting"]]
    assert names[0] == reproduction.dt_limiting


def test_the_crushing_phase_family_runs_a_reduced_case_and_writes_its_table(tmp_path):
    """One case of the family at the reduced size (the 10 mm disc at 1 m/s after the peak,
    to 15 % strain): it completes within the pass rule, its fragments are read at every
    reported strain and against strain, and its row makes the table."""
    from studies.verification import crushing_phase

    assert crushing_phase.REPRODUCTION in crushing_phase.particle_names()
    rows = crushing_phase.run_family(tmp_path, reduced=True, workers=0, names=["disc"],
                                     speeds=(1.0,))
    (row,) = rows
    assert row["passed"] and row["energy_error"] < crushing_phase.ENERGY_LIMIT
    assert row["n_fragments_15"] >= row["n_fragments_2"] >= 1 and row["n_fragments_15"] >= 3
    assert row["steps_10"] < row["steps"] and 0 < row["wall_10"] <= row["wall_time"]
    assert len(row["curve"]["strain"]) <= crushing_phase.CURVE_POINTS
    # what decides the run's round-off beside the commit: the same commit elsewhere gives
    # another sample
    import numba

    assert f"numba {numba.__version__}" in row["environment"] and "gmsh" in row["environment"]
    # every piece's area at each reported strain: they make up the particle, and the
    # fragment threshold (0.1 % of the area) over them gives N_f
    for key in ("2", "5", "10", "15"):
        areas = np.array(row[f"piece_areas_{key}"])
        assert areas.sum() == pytest.approx(math.pi * 0.01**2 / 4, rel=2e-3)
        assert np.sum(areas >= 1e-3 * areas.sum()) == row[f"n_fragments_{key}"]
    # the curve ends at the stop (checked between chunks of steps, so just past it)
    assert crushing_phase.STRAIN <= row["curve"]["strain"][-1] < 1.001 * crushing_phase.STRAIN
    table = (tmp_path / "table.md").read_text()
    assert "disc@1" in table and "N_f 15 %" in table
    assert (tmp_path / "cases" / "disc@1.json").exists()
    # a second call finds the case done, and the table keeps the rows of the family's
    # other cases (here a copy of this one filed as another speed's)
    other = tmp_path / "cases" / "disc@0.3.json"
    other.write_text(json.dumps({**row, "case": "disc@0.3"}))
    again = crushing_phase.run_family(tmp_path, reduced=True, workers=0, names=["disc"],
                                      speeds=(1.0,))
    assert again[0]["wall_time"] == row["wall_time"] and len(again) == 1
    table = (tmp_path / "table.md").read_text()
    assert "disc@1" in table and "disc@0.3" in table


def test_the_band_runs_the_particle_on_perturbed_meshes(tmp_path):
    """The band a lever is held to: the same particle on meshes whose interior nodes are
    moved by 1 % of h, one seed each; each run is its own case, and the summary gives the
    mean and spread of N_f over them."""
    from studies.verification import crushing_phase

    rows = crushing_phase.run_family(tmp_path, reduced=True, workers=0, names=["disc"],
                                     speeds=(1.0,), band=2)
    assert [r["case"] for r in rows] == ["disc@1~p1", "disc@1~p2"]
    assert all(r["passed"] for r in rows)
    # a moved node changes the run (the mesh differs, not only its seed label)
    assert rows[0]["energy_error"] != rows[1]["energy_error"]
    summary = crushing_phase.band_summary(rows)
    values = [r["n_fragments_15"] for r in rows]
    assert f"{np.mean(values):.2f} +- {np.std(values, ddof=1):.2f}" in summary
    assert not (tmp_path / "table.md").exists()  # the family's table is not the band's
    # band.md summarises every band case of the folder, not only those of the last call
    crushing_phase.run_family(tmp_path, reduced=True, workers=0, names=["disc"],
                              speeds=(1.0,), band=1)
    assert (tmp_path / "band.md").read_text() == summary
    assert [r["case"] for r in crushing_phase.band_rows(tmp_path)] == ["disc@1~p1",
                                                                     "disc@1~p2"]


def test_the_family_particles_are_data_that_rebuild_the_reproduction_bit_for_bit():
    """The family's Table 2 particles come from studies/verification/crushing_family.json,
    not from a library generated anew (a change of the shape measures would change them): every
    family particle has a record, and the record of the reproduction rebuilds its stored
    contour exactly."""
    from studies.verification import crushing_phase as cp

    records = cp.family_records()
    assert set(records) == set(cp.particle_names()) - {"disc"}
    stored = np.load(DATA / "crushing_reproduction.npz")["contour"]
    assert np.array_equal(cp.particle_contour(cp.REPRODUCTION, 0.05), stored)
    # a smaller particle is the same outline scaled
    small = cp.particle_contour(cp.REPRODUCTION, 0.01)
    assert np.allclose(small * 5.0, stored, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="not a particle of the crushing family"):
        cp.particle_contour("Rd=0.9/smooth/7")


def test_a_shared_particle_runs_once_and_a_case_of_another_particle_is_left_out(tmp_path):
    """The middle of each Table 2 group is the baseline particle: the family runs it once
    (25 distinct particles a speed) and reports it under each of its names; a case file
    whose particle digest is not the family particle's (a run on another contour) is left
    out of the family's rows."""
    from studies.cases import write_json
    from studies.verification import crushing_phase as cp

    assert cp.shared_with("Rd=0.7/middle/0") == cp.shared_with("Rg=0.002/-/0") == (
        "EI=0.75/middle/0")
    assert cp.shared_with("Rd=0.7/smooth/1") == "EI=0.75/smooth/1"
    assert cp.shared_with("Rd=0.5/smooth/0") == "Rd=0.5/smooth/0"
    runs = cp.cases((1.0,))
    assert len(runs) == 25 and len({c.particle for c in runs}) == 25
    folder = tmp_path / "cases"
    folder.mkdir()
    base = {"speed": 1.0, "diameter": 0.05, "passed": True, "outcome": "completed"}
    write_json(folder / "EI=0.75_middle_0@1.json", {
        **base, "case": "EI=0.75_middle_0@1", "particle": "EI=0.75/middle/0",
        "particle_digest": cp.particle_digest(cp.particle_contour("EI=0.75/middle/0"))})
    write_json(folder / "EI=0.6_middle_0@1.json", {
        **base, "case": "EI=0.6_middle_0@1", "particle": "EI=0.6/middle/0",
        "particle_digest": cp.particle_digest(cp.particle_contour("EI=0.6/middle/1"))})
    rows = cp.family_rows(tmp_path)
    assert [r["case"] for r in rows] == ["EI=0.75_middle_0@1", "Rd=0.7_middle_0@1",
                                         "Rg=0.002_-_0@1"]
    assert [r.get("same_as") for r in rows] == [None, *2 * ["EI=0.75_middle_0@1"]]
    assert rows[1]["particle"] == "Rd=0.7/middle/0"


def test_the_cost_summary_counts_each_run_once_and_projects_table2():
    """The cost table over made-up rows: a shared particle's row is not a second run;
    the projection is 180 particles at the mean wall time to 10 % on two processes."""
    from studies.verification import crushing_phase as cp

    def row(case, wall, steps, overlap, **extra):
        return {"case": case, "speed": 1.0, "passed": True, "energy_error": 1e-3,
                "deepest_overlap_h": overlap, "steps_10": steps, "wall_10": wall, **extra}

    rows = [row("a@1", 100.0, 1000, 0.02), row("b@1", 300.0, 3000, 0.06),
            row("c@1", 300.0, 3000, 0.06, same_as="b@1"),
            {"case": "d@1", "speed": 1.0, "passed": False, "error": "InstabilityError: x"}]
    (line,) = cp.cost_summary(rows).splitlines()[2:]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[:6] == ["1", "3", "2", "0.100 %-0.100 %", "0.020-0.060", "1"]
    assert cells[6] == "2,000 (1,000-3,000)" and cells[7] == "200 s (100 s-300 s)"
    assert cells[8] == f"{180 * 200.0 / 2 / 3600:.1f} h"


def test_the_size_distribution_counts_every_piece_by_area():
    """Pieces of areas 1, 1 and 2 (m^2): diameters sqrt(4 a / pi) ascending, passing
    fractions 1/4, 1/2 and 1."""
    from studies.verification import crushing_phase as cp

    size, fraction = cp.passing([2.0, 1.0, 1.0])
    np.testing.assert_allclose(size, np.sqrt(4 * np.array([1.0, 1.0, 2.0]) / math.pi))
    np.testing.assert_allclose(fraction, [0.25, 0.5, 1.0])
