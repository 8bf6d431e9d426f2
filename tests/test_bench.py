"""The solver benchmark runs at a small size and prints its table (figures, no timing asserts)."""

from studies.cli import main


def test_bench_quick_runs_and_reports(capsys):
    assert main(["bench", "--quick"]) == 0
    out = capsys.readouterr().out
    assert "ns per (triangle + cohesive element) per time step" in out
    assert "bitwise identical: yes" in out  # 1 thread and all threads agree
