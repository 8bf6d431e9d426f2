"""The bad-input rows of :mod:`shapes` and :mod:`studies` (tests/test_bad_input.py)."""

from __future__ import annotations

import numpy as np
from bad_input_support import INF, NAN, _write, damaged_file_rows, no_arguments

import fdem
import shapes
from studies import breakage as sbk
from studies import fidelity, report, sweep, weibull
from studies import strength_fractal as fractal


def other_rows(f, v) -> dict[str, list]:
    """Rows of shapes and studies: breakage fits, shapes, sweeps, Weibull, reports (``v``:
    :func:`inputs`)."""
    C = v['C']
    L = v['L']
    scene = v['scene']
    bowtie = v['bowtie']
    return {
        # studies.breakage
        "studies.breakage.vogel_peukert_fit": [
            ("two energies", lambda: sbk.vogel_peukert_fit([1.0, 2.0], 0.05)),
            ("negative energy", lambda: sbk.vogel_peukert_fit([1.0, -2.0, 3.0], 0.05)),
            ("size 0", lambda: sbk.vogel_peukert_fit([1.0, 2.0, 3.0], 0.0)),
            ("all equal, mle", lambda: sbk.vogel_peukert_fit([2.0] * 4, 0.05, "mle")),
            ("method", lambda: sbk.vogel_peukert_fit([1.0, 2.0, 3.0], 0.05, "x"))],
        "studies.breakage.vogel_peukert_probability": [
            ("f_mat 0", lambda: sbk.vogel_peukert_probability(1.0, 0.05, 0.0, 0.0)),
            ("k 0", lambda: sbk.vogel_peukert_probability(1.0, 0.05, 1.0, 0.0, k=0))],
        "studies.breakage.vogel_peukert_quantile": [
            ("size nan", lambda: sbk.vogel_peukert_quantile(0.5, NAN, 1.0, 0.0))],
        "studies.breakage.tavares_cdf": [
            ("sigma 0", lambda: sbk.tavares_cdf(1.0, 1.0, 0.0))],
        "studies.breakage.tavares_quantile": [
            ("e50 -1", lambda: sbk.tavares_quantile(0.5, -1.0, 0.5))],
        "studies.breakage.tavares_fit": [
            ("one energy", lambda: sbk.tavares_fit([1.0])),
            ("text", lambda: sbk.tavares_fit(["a", "b", "c"]))],
        "studies.breakage.tavares_size_law": [
            ("d0 0", lambda: sbk.tavares_size_law(0.05, 1.0, 0.0, 1.0))],
        "studies.breakage.tavares_size_fit": [
            ("two sizes", lambda: sbk.tavares_size_fit([0.01, 0.02], [1.0, 2.0])),
            ("lengths", lambda: sbk.tavares_size_fit([0.01, 0.02, 0.03], [1.0, 2.0]))],
        "studies.breakage.jk_t10": [
            ("A 0", lambda: sbk.jk_t10(1.0, 0.0, 1.0))],
        "studies.breakage.jk_fit": [
            ("lengths", lambda: sbk.jk_fit([0.1, 0.2], [0.1])),
            ("t10 above 1", lambda: sbk.jk_fit([0.1, 0.2], [0.5, 2.0])),
            ("all nan", lambda: sbk.jk_fit([0.1, 0.2], [NAN, NAN]))],
        "studies.breakage.size_effect_fit": [
            ("one size", lambda: sbk.size_effect_fit([0.05, 0.05], [1.0, 2.0])),
            ("strength 0", lambda: sbk.size_effect_fit([0.01, 0.05], [1.0, 0.0]))],
        "studies.breakage.hazen_positions": [
            ("n 0", lambda: sbk.hazen_positions(0)),
            ("n float", lambda: sbk.hazen_positions(2.5))],
        "studies.breakage.size_grid": [
            ("ratio 1", lambda: sbk.size_grid(0.05, 8, ratio=1.0)),
            ("classes 0", lambda: sbk.size_grid(0.05, 0)),
            ("classes float", lambda: sbk.size_grid(0.05, 8.0))],
        "studies.breakage.class_of": [
            ("above the top", lambda: sbk.class_of([0.1], sbk.size_grid(0.05, 4))),
            ("grid ascending", lambda: sbk.class_of([0.01], [0.01, 0.02]))],
        "studies.breakage.breakage_column": [
            ("diagonal", lambda: sbk.breakage_column([0.01], [1.0], 0.04,
                                                     sbk.size_grid(0.05, 4), "x")),
            ("no area", lambda: sbk.breakage_column([0.01], [0.0], 0.04,
                                                    sbk.size_grid(0.05, 4))),
            ("piece above feed", lambda: sbk.breakage_column([0.045], [1.0], 0.02,
                                                             sbk.size_grid(0.05, 4)))],
        "studies.breakage.breakage_matrix": [
            ("no columns", lambda: sbk.breakage_matrix({}, 4)),
            ("short column", lambda: sbk.breakage_matrix({0: [1.0]}, 4))],
        "studies.breakage.vogel_peukert_breakage": [
            ("q 0", lambda: sbk.vogel_peukert_breakage(0.01, 0.05, 0.0, 0.01))],
        "studies.breakage.vogel_peukert_breakage_fit": [
            ("y above x", lambda: sbk.vogel_peukert_breakage_fit([0.01, 0.06], 0.05,
                                                                 [0.1, 0.9])),
            ("fraction 2", lambda: sbk.vogel_peukert_breakage_fit([0.01, 0.02], 0.05,
                                                                  [0.1, 2.0]))],
        "studies.breakage.batch_grinding": [
            ("upper b", lambda: sbk.batch_grinding([1.0, 0.0], [1.0, 0.0],
                                                   [[0.0, 1.0], [1.0, 0.0]], [1.0])),
            ("column sum", lambda: sbk.batch_grinding([1.0, 0.0], [1.0, 0.0],
                                                      [[0.0, 0.0], [0.5, 1.0]], [1.0])),
            ("negative rate", lambda: sbk.batch_grinding([1.0], [-1.0], [[1.0]], [1.0])),
            ("time nan", lambda: sbk.batch_grinding([1.0], [1.0], [[1.0]], [NAN]))],
        "studies.breakage.export": [
            ("missing", lambda: sbk.export(f["folder"] / "none", f["folder"] / "b")),
            ("no cases", lambda: sbk.export(f["good"]["table"].parent, f["folder"] / "b")),
            ("classes 0", lambda: sbk.export(f["good"]["table"].parent, f["folder"] / "b",
                                             n_classes=0)),
            ("diagonal", lambda: sbk.export(f["good"]["table"].parent, f["folder"] / "b",
                                            diagonal="x"))],
        "fdem.post.fields.cauchy_stress": [
            ("positions of another mesh", lambda: fdem.post.fields.cauchy_stress(C, scene)),
            ("positions nan shape", lambda: fdem.post.fields.cauchy_stress(np.zeros((2, 3)),
                                                                      scene)),
        ],
        # shapes
        "shapes.disc": [
            ("diameter 0", lambda: shapes.disc(0.0)),
            ("diameter nan", lambda: shapes.disc(NAN)),
            ("2 vertices", lambda: shapes.disc(0.01, 2)),
            ("vertices float", lambda: shapes.disc(0.01, 6.5)),
            ("10**12 vertices", lambda: shapes.disc(0.01, 10**12)),
        ],
        "shapes.ellipse": [
            ("diameter 0", lambda: shapes.ellipse(0.0, 0.5)),
            ("elongation 2", lambda: shapes.ellipse(0.05, 2.0)),
            ("n float", lambda: shapes.ellipse(0.05, 0.5, 100.5)),
        ],
        "shapes.rounded_triangle": [
            ("diameter nan", lambda: shapes.rounded_triangle(NAN, 0.5)),
            ("corner 0", lambda: shapes.rounded_triangle(0.05, 0.0)),
            ("n 3", lambda: shapes.rounded_triangle(0.05, 0.5, 3)),
        ],
        "shapes.sharp_triangle": [
            ("diameter negative", lambda: shapes.sharp_triangle(-0.05)),
            ("apex 180", lambda: shapes.sharp_triangle(0.05, 180.0)),
        ],
        "shapes.rippled_disc": [
            ("roughness 0", lambda: shapes.rippled_disc(0.05, 0.0, 196)),
            ("harmonic 1", lambda: shapes.rippled_disc(0.05, 0.01, 1)),
            ("harmonic beyond n / 4", lambda: shapes.rippled_disc(0.05, 0.01, 5000)),
        ],
        "shapes.measure": [
            ("nan", lambda: shapes.measure(np.full((64, 2), NAN))),
            ("self-intersecting", lambda: shapes.measure(bowtie)),
            ("empty", lambda: shapes.measure(np.zeros((0, 2)))),
            ("reading unknown", lambda: shapes.measure(shapes.disc(0.01), reading="smooth")),
            ("reading None", lambda: shapes.measure(shapes.disc(0.01), reading=None)),
        ],
        "shapes.control_amplitudes": [
            ("EI 2", lambda: shapes.control_amplitudes(2.0, 0.7, 0.002)),
            ("Rd nan", lambda: shapes.control_amplitudes(0.75, NAN, 0.002)),
            ("Rg str", lambda: shapes.control_amplitudes(0.75, 0.7, "rough")),
        ],
        "shapes.amplitudes_from_controls": [
            ("negative", lambda: shapes.amplitudes_from_controls(-1.0, 0.0, 0.0)),
            ("tail", lambda: shapes.amplitudes_from_controls(0.1, 0.0, 0.0, tail="other")),
            ("harmonics 0", lambda: shapes.amplitudes_from_controls(0.1, 0.0, 0.0, 0)),
        ],
        "shapes.spectrum": [
            ("EI 0", lambda: shapes.spectrum(0.0, 0.7, 0.002)),
            ("tail", lambda: shapes.spectrum(0.75, 0.7, 0.002, tail="other")),
        ],
        "shapes.synthesize": [
            ("amplitudes nan", lambda: shapes.synthesize(np.full(65, NAN), 0)),
            ("n_points 3", lambda: shapes.synthesize(shapes.spectrum(0.75, 0.7, 0.002), 0,
                                                     n_points=3)),
            ("area negative", lambda: shapes.synthesize(shapes.spectrum(0.75, 0.7, 0.002), 0,
                                                        area=-1.0)),
            ("seed str", lambda: shapes.synthesize(shapes.spectrum(0.75, 0.7, 0.002), "x")),
        ],
        "shapes.generate_library": [
            ("n 0", lambda: shapes.generate_library(0.75, 0.7, 0.002, 0)),
            ("reading unknown", lambda: shapes.generate_library(0.75, 0.7, 0.002, 1,
                                                                reading="lowpass15")),
            ("n huge", lambda: shapes.generate_library(0.75, 0.7, 0.002, 10**9)),
            ("n float", lambda: shapes.generate_library(0.75, 0.7, 0.002, 2.5)),
            ("tolerance 0", lambda: shapes.generate_library(0.75, 0.7, 0.002, 1,
                                                            tolerance=0.0)),
            ("area nan", lambda: shapes.generate_library(0.75, 0.7, 0.002, 1, area=NAN)),
            ("seed negative", lambda: shapes.generate_library(0.75, 0.7, 0.002, 1, seed=-1)),
            ("EI out of range", lambda: shapes.generate_library(1.5, 0.7, 0.002, 1)),
            ("n_points huge", lambda: shapes.generate_library(0.75, 0.7, 0.002, 1,
                                                              n_points=10**9)),
            ("max_attempts str", lambda: shapes.generate_library(0.75, 0.7, 0.002, 1,
                                                                 max_attempts="many")),
            ("progress a number", lambda: shapes.generate_library(0.75, 0.7, 0.002, 1,
                                                                  progress=3)),
        ],
        "shapes.load_library": damaged_file_rows(f, "library", shapes.load_library),
        "shapes.ParticleLibrary": [
            ("contours 2D", lambda: shapes.ParticleLibrary(
                L.targets, L.contours[0], L.controls, L.phase_seeds, L.measured,
                L.fractal_dimension, L.attempts)),
            ("controls of another size", lambda: shapes.ParticleLibrary(
                L.targets, L.contours, np.zeros((5, 3)), L.phase_seeds, L.measured,
                L.fractal_dimension, L.attempts)),
        ],
        "shapes.ParticleLibrary.regenerate": [
            ("index beyond", lambda: L.regenerate(5)),
        ],
        "shapes.plot_library": [
            ("a contour", lambda: shapes.plot_library(C)),
            ("ncols 0", lambda: shapes.plot_library(L, ncols=0)),
        ],
        "shapes.fractal_dimension": [
            ("nan", lambda: shapes.fractal_dimension(np.full((64, 2), NAN))),
            ("resolution 2", lambda: shapes.fractal_dimension(C, resolution=2)),
            ("resolution huge", lambda: shapes.fractal_dimension(C, resolution=10**6)),
            ("offsets 0", lambda: shapes.fractal_dimension(C, offsets=0)),
        ],
        "shapes.box_counting_dimension": [
            ("empty mask", lambda: shapes.box_counting_dimension(np.zeros((8, 8), bool))),
            ("1D mask", lambda: shapes.box_counting_dimension(np.ones(8, bool))),
            ("float mask", lambda: shapes.box_counting_dimension(np.full((8, 8), 0.5))),
            ("one box size", lambda: shapes.box_counting_dimension(np.ones((8, 8), bool),
                                                                   box_sizes=[2])),
        ],
        "shapes.seed_from_name": [
            ("a number", lambda: shapes.seed_from_name(3)),
        ],
        "shapes.table2_groups": [
            ("design unknown", lambda: shapes.table2_groups("rough")),
            ("design a number", lambda: shapes.table2_groups(1)),
            ("reading unknown", lambda: shapes.table2_groups("smooth", "median")),
        ],
        # studies.sweep
        "studies.sweep.Sweep": [
            ("mesh_size str", lambda: sweep.Sweep(solver={"mesh_size": "fine"})),
            ("unknown key", lambda: sweep.Sweep(solver={"mesh": 1e-3})),
            ("group unknown", lambda: sweep.Sweep(groups=["Rd=0.55"])),
            ("group nan", lambda: sweep.Sweep(groups=[shapes.TargetGroup("x", NAN, 0.7,
                                                                         0.002, 1)])),
            ("n 0", lambda: sweep.Sweep(n=0)),
            ("reading unknown", lambda: sweep.Sweep(reading="smooth")),
            ("design unknown", lambda: sweep.Sweep(design="lowpass")),
            ("empty grid", lambda: sweep.Sweep(solver={"platens.friction": []})),
            ("friction negative (validate)", lambda: sweep.Sweep(
                groups=["Rd=0.5"], n=1, solver={"platens.friction": -0.2}).validate()),
            ("mesh_size negative (validate)", lambda: sweep.Sweep(
                groups=["Rd=0.5"], n=1, solver={"mesh_size": -5e-3}).validate()),
        ],
        "studies.sweep.load_sweep": [
            ("missing", lambda: sweep.load_sweep(f["folder"] / "none.toml")),
            ("binary", lambda: sweep.load_sweep(f["good"]["result"])),
            ("not TOML", lambda: sweep.load_sweep(_write(f["folder"] / "bad.toml",
                                                         b"n = = 3\n"))),
            ("a folder", lambda: sweep.load_sweep(f["folder"])),
        ],
        "studies.sweep.read_table": damaged_file_rows(f, "table", sweep.read_table),
        "studies.sweep.run_sweep": [
            ("not a sweep", lambda: sweep.run_sweep({"n": 1}, f["folder"] / "s")),
            ("workers negative", lambda: sweep.run_sweep(sweep.Sweep(n=1), f["folder"] / "s",
                                                         workers=-1)),
            ("bad range", lambda: sweep.run_sweep(sweep.Sweep(
                groups=["Rd=0.5"], n=1, solver={"platens.friction": -1.0}), f["folder"] / "s")),
        ],
        "studies.sweep.crush_options": [
            ("unknown material", lambda: sweep.crush_options({"solver.material": "CHALK"})),
        ],
        "studies.sweep.measures": [
            ("not a result", lambda: sweep.measures(L)),
        ],
        "studies.sweep.summary_by_group": [
            ("rows without columns", lambda: sweep.summary_by_group([{"x": 1}])),
        ],
        "studies.sweep.table2_sweep": [
            ("n 0", lambda: sweep.table2_sweep(n=0)),
            ("tolerance 2", lambda: sweep.table2_sweep(tolerance=2.0)),
            ("mesh_size str", lambda: sweep.table2_sweep(mesh_size="fine")),
            ("design unknown", lambda: sweep.table2_sweep(design="rough")),
        ],
        "studies.sweep.table_columns": [
            ("an argument", lambda: no_arguments(sweep.table_columns)),
        ],
        # studies.weibull
        "studies.weibull.fit_rank_regression": [
            ("two values", lambda: weibull.fit_rank_regression([1.0, 2.0])),
            ("negative", lambda: weibull.fit_rank_regression([1.0, -2.0, 3.0])),
            ("nan", lambda: weibull.fit_rank_regression([1.0, NAN, 3.0])),
            ("equal", lambda: weibull.fit_rank_regression([2.0, 2.0, 2.0])),
        ],
        "studies.weibull.fit_mle": [
            ("confidence 1", lambda: weibull.fit_mle([1.0, 2.0, 3.0], confidence=1.0)),
            ("strings", lambda: weibull.fit_mle(["a", "b", "c"])),
            ("inf", lambda: weibull.fit_mle([1.0, INF, 3.0])),
        ],
        "studies.weibull.mle_parameters": [
            ("equal samples", lambda: weibull.mle_parameters(np.ones(5))),
            ("negative", lambda: weibull.mle_parameters([[1.0, -2.0, 3.0]])),
            ("3D", lambda: weibull.mle_parameters(np.ones((2, 2, 2)))),
            ("iterations 0", lambda: weibull.mle_parameters([[1.0, 2.0, 3.0]],
                                                            iterations=0)),
        ],
        # studies.report, studies.strength_fractal
        "studies.report.bootstrap_interval": [
            ("confidence 0", lambda: report.bootstrap_interval([1.0, 2.0], confidence=0.0)),
            ("resamples 0", lambda: report.bootstrap_interval([1.0, 2.0], resamples=0)),
            ("strings", lambda: report.bootstrap_interval(["a", "b"])),
        ],
        "studies.fidelity.statements": [
            ("disc 0", lambda: fidelity.statements([], 0.0)),
            ("disc in MPa as a string", lambda: fidelity.statements([], "2.5")),
            ("rows, not summaries", lambda: fidelity.statements([{"group": "x"}], 2.5e6)),
        ],
        "studies.fidelity.held_count": [
            ("numbers", lambda: fidelity.held_count([1, 2])),
        ],
        "studies.fidelity.spectrum_deviation": [
            ("empty", lambda: fidelity.spectrum_deviation([])),
            ("harmonics reversed", lambda: fidelity.spectrum_deviation([C], (20, 2))),
            ("self-intersecting", lambda: fidelity.spectrum_deviation([bowtie])),
        ],
        "studies.fidelity.choose": [
            ("empty", lambda: fidelity.choose({})),
            ("a list", lambda: fidelity.choose([1])),
        ],
        "studies.report.difference_interval": [
            ("confidence 1", lambda: report.difference_interval([1, 2], [3, 4], confidence=1)),
            ("resamples 10", lambda: report.difference_interval([1, 2], [3, 4], resamples=10)),
            ("strings", lambda: report.difference_interval(["a", "b"], [1, 2])),
        ],
        "studies.report.group_summaries": [
            ("rows without columns", lambda: report.group_summaries([{"group": "x"}])),
            ("confidence 2", lambda: report.group_summaries([], confidence=2.0)),
        ],
        "studies.report.findings": [
            ("not summaries", lambda: report.findings([1, 2])),
        ],
        "studies.report.write_report": [
            ("missing table", lambda: report.write_report(f["folder"] / "none.csv",
                                                          f["folder"] / "report")),
            ("a library", lambda: report.write_report(f["good"]["library"],
                                                      f["folder"] / "report")),
        ],
        "studies.strength_fractal.fractal_strength_relation": [
            ("lengths differ", lambda: fractal.fractal_strength_relation([1, 2, 3], [1, 2])),
            ("two pairs", lambda: fractal.fractal_strength_relation([1, 2], [1.1, 1.2])),
            ("equal strengths", lambda: fractal.fractal_strength_relation([2, 2, 2],
                                                                          [1.1, 1.2, 1.3])),
            ("confidence 1", lambda: fractal.fractal_strength_relation(
                [1, 2, 3], [1.1, 1.2, 1.3], confidence=1.0)),
            ("resamples 0", lambda: fractal.fractal_strength_relation(
                [1, 2, 3], [1.1, 1.2, 1.3], resamples=0)),
            ("strings", lambda: fractal.fractal_strength_relation(["a"] * 3, [1.0] * 3)),
        ],
        "studies.weibull.survival_probabilities": [
            ("n 0", lambda: weibull.survival_probabilities(0)),
            ("n float", lambda: weibull.survival_probabilities(2.5)),
        ],
    }
