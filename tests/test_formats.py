"""Files of today's formats, kept as fixtures: every later reader must still open them.

``tests/data/result_v2.npz``: a 10 mm disc on a 2 mm mesh to 3 % platen strain;
``tests/data/library_v1.npz``: ``shapes.generate_library(0.75, 0.7, 0.002, 2,
tolerance=0.05, seed=3)``. The values below are those they were written with.
"""

from pathlib import Path

import numpy as np

import fdem
import shapes

DATA = Path(__file__).parent / "data"


def test_a_version_2_result_opens_with_its_scene_history_and_failure_times():
    result = fdem.load_result(DATA / "result_v2.npz")
    assert result.steps == 112412 and result.stop_reason == "displacement"
    assert result.peak_force == 120984.19414654889
    assert result.n_fragments == 11
    assert result.scene.stop.strain == 0.03 and result.scene.friction == 0.5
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
