"""Files of today's formats, kept as fixtures: every later reader must still open them.

``tests/data/result_v2.npz``: a 10 mm disc on a 2 mm mesh to 3 % platen strain;
``tests/data/library_v1.npz``: ``shapes.generate_library(0.75, 0.7, 0.002, 2,
tolerance=0.05, seed=3)``; ``tests/data/results_v1.csv``: the header and first three
rows of ``docs/validation/table2/results.csv``, a sweep table written before the scene's items.
The values below are those they were written with.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import fdem
import shapes
from studies import sweep

DATA = Path(__file__).parent / "data"


def test_a_version_2_result_opens_with_its_scene_history_and_failure_times():
    result = fdem.load_result(DATA / "result_v2.npz")
    assert result.steps == 112412 and result.stop_reason == "displacement"
    assert result.peak_force == 120984.19414654889
    assert result.n_fragments == 11
    assert result.scene.stop.strain == 0.03 and result.scene.platens.friction == 0.5
    # version 2 had every option flat: each is now its item's field
    assert result.scene.loading.adaptive is None and result.scene.damping.ratio == 0.1
    assert result.scene.contact.face_factor == 2.0 and result.scene.platens.kind == "flat"
    assert sorted(result.state) == ["failure_time", "final_positions"]
    # the failure times rebuild the end state's fragments
    last = len(result.history["time"]) - 1
    assert result.fragments_at(last).n_fragments == result.n_fragments


def test_a_version_1_library_opens_and_its_contours_follow_from_its_controls():
    library = shapes.load_library(DATA / "library_v1.npz")
    assert len(library) == 2
    assert np.allclose(library.targets, [0.75, 0.7, 0.002])
    assert library.parameters["seed"] == 3 and library.reading == "moving_average"
    assert np.allclose(library.measured, [[0.76150523, 0.70974126, 0.00199186],
                                          [0.74276842, 0.71366052, 0.00200217]], atol=1e-8)


def test_a_results_table_of_before_the_items_reads_with_its_columns_moved(tmp_path):
    rows = sweep.read_table(DATA / "results_v1.csv")
    assert [row["case_id"] for row in rows] == ["EI=0.6/s0/000", "EI=0.6/s0/001",
                                                "EI=0.6/s0/002"]
    row = rows[0]
    # solver.friction, solver.platen_speed, solver.fragment_penalty: the items' fields
    assert (row["platens.friction"], row["loading.speed"], row["contact.face_factor"]) == (
        0.5, 0.03, 1.0)
    # options the table predates read as what its runs ran with, not today's defaults:
    # no corner term (2 today) and platens without an edge (twice the particle's width)
    assert (row["contact.corner_factor"], row["platens.width"]) == (0.0, math.inf)
    assert row["platens.tangential_factor"] == 1.0  # the default, then as now
    # solver.cohesive_penalty "table" (the material's kn) is a cohesive_factor of None
    assert row["solver.cohesive_factor"] is None
    # solver.stop, a table: the stop's fields
    assert (row["stop.strain"], row["stop.post_peak"], row["stop.max_steps"]) == (
        0.05, 0.5, None)
    assert row["peak_force"] == 31465.547510302706 and row["dt"] == 6.163476131015799e-08
    options = sweep.crush_options(row)
    assert options["stop"] == fdem.Stop(strain=0.05, post_peak=0.5)
    assert options["platens"] == fdem.Platens(friction=0.5, width=math.inf)
    assert options["material"] is fdem.SANDSTONE
    assert options["cohesive_factor"] is None
    # read, not resumed: a sweep does not append rows of another layout to it
    folder = tmp_path / "old"
    folder.mkdir()
    (folder / "results.csv").write_bytes((DATA / "results_v1.csv").read_bytes())
    with pytest.raises(fdem.DamagedFileError, match="can be read, not resumed"):
        sweep.run_sweep(sweep.Sweep(groups=["EI=0.6"], n=1), folder, workers=0)
