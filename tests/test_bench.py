"""The solver benchmark runs at a small size and prints its table (figures, no timing asserts)."""

from studies.cli import main


def test_bench_quick_runs_and_reports(capsys):
    assert main(["bench", "--quick"]) == 0
    out = capsys.readouterr().out
    assert "ns per (triangle + cohesive element) per time step" in out
    assert "bitwise identical: yes" in out  # 1 thread and all threads agree


def test_penalty_report_runs(capsys):
    from studies.penalty_report import main as report

    assert report(["--sizes", "2e-3", "--radius", "5e-3", "--alpha", "50"]) == 0
    out = capsys.readouterr().out
    assert "Table 1" in out and "alpha 50" in out


def test_crushing_benchmark_runs(capsys):
    from studies.bench_crush import main as bench_crush

    assert bench_crush(["--sizes", "1e-3", "--radius", "2.5e-3", "--penalties", "table"]) == 0
    assert "F peak" in capsys.readouterr().out
