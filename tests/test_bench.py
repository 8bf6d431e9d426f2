"""The solver benchmark runs at a small size and prints its table (figures, no timing asserts)."""

import pytest

from studies.cli import main


def test_bench_quick_runs_and_reports(capsys):
    assert main(["bench", "--quick"]) == 0
    out = capsys.readouterr().out
    assert "ns per (triangle + cohesive element) per time step" in out
    assert "bitwise identical: yes" in out  # 1 thread and all threads agree


def test_penalty_report_runs(capsys):
    from studies.verification.penalty_report import main as report

    assert report(["--sizes", "2e-3", "--radius", "5e-3", "--alpha", "50"]) == 0
    out = capsys.readouterr().out
    assert "Table 1" in out and "alpha 50" in out


def test_crushing_benchmark_runs(capsys):
    from studies.bench.crush import main as bench_crush

    assert bench_crush(["--sizes", "1e-3", "--radius", "2.5e-3", "--penalties", "table",
                        "--baseline-steps", "200"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "F peak" in lines[0] and lines[-1].startswith("peak resident set")
    # the last four columns: the run's driver cost, the same-process baselines (intact
    # numba, numpy twin) in ns per element-step, and run / intact
    run, intact, numpy_cost, ratio = (float(v) for v in lines[1].split()[-4:])
    assert run > 0 and 0 < intact < numpy_cost
    assert ratio == pytest.approx(run / intact, rel=0.05)


def test_crushing_benchmark_refuses_a_negative_baseline(capsys):
    from studies.bench.crush import main as bench_crush

    with pytest.raises(SystemExit):
        bench_crush(["--baseline-steps", "-1"])
    assert "--baseline-steps must be 0 (no baseline) or positive" in capsys.readouterr().err
