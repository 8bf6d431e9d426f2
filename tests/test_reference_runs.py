"""The digest the restructuring is held to: it sees every bit of a run, and only that."""

import numpy as np

import fdem
import shapes
from studies.verification import reference_runs as rr


def test_the_digest_repeats_and_moves_with_any_bit_of_the_run():
    mesh = fdem.mesh_contour(shapes.disc(0.01, 64), 2e-3)
    runs = [fdem.crush(mesh, mesh_size=2e-3, stop=fdem.Stop(strain=0.004)) for _ in range(2)]
    a, b = (rr.digest(r) for r in runs)
    assert a == b
    r = runs[1]
    r.history["force_top"] = np.nextafter(r.history["force_top"], np.inf)
    assert rr.digest(r) != a
    runs[0].state["final_positions"][0, 0] += 1e-18
    assert rr.digest(runs[0]) != a


def test_compare_names_the_runs_that_moved_or_are_missing():
    run = {"digest": "x", "steps": 1, "peak_force": 1.0, "n_fragments": 1}
    reference = {"runs": {name: run for name in rr.RUNS}}
    assert rr.compare(reference, reference) == []
    moved = {"runs": {**reference["runs"], "jaws": {**run, "digest": "y", "steps": 2}}}
    del moved["runs"]["disc50"]
    lines = rr.compare(moved, reference)
    assert lines[0].startswith("jaws: digest moved (1 -> 2 steps")
    assert lines[1] == "disc50: missing from this run"


def test_the_stored_meshes_are_those_of_the_runs():
    stored = rr.meshes()
    assert sorted(stored) == sorted(rr.RUNS)
    for name, mesh in stored.items():
        assert mesh.n_triangles > 50 and np.isfinite(np.asarray(mesh.points)).all(), name
    assert set(rr.options("jaws")) == {"platens"}
