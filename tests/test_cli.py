import csv

import shapes
from studies.cli import main


def test_demo_writes_libraries_crushing_weibull_and_figures(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "-n", "3", "--mesh-size", "4e-3"]) == 0
    rows = list(csv.DictReader((out / "particles.csv").open()))
    assert len(rows) == 9
    for name in ("Rd_0.5", "Rd_0.7", "Rd_0.9"):
        assert (out / f"{name}.png").stat().st_size > 1000
        assert len(shapes.load_library(out / f"{name}.npz")) == 3
    crushed = list(csv.DictReader((out / "crushing.csv").open()))
    assert len(crushed) == 9
    assert all(float(row["energy_balance_error"]) < 0.05 for row in crushed)
    for figure in ("survival.png", "force_displacement.png"):
        assert (out / figure).stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "Rd=0.9" in printed and "sigma0" in printed


def test_rerun_reuses_finished_groups_and_results(tmp_path):
    out = tmp_path / "demo"
    arguments = ["demo", "--out", str(out), "-n", "2", "--mesh-size", "4e-3"]
    assert main(arguments) == 0
    stamps = [(out / name).stat().st_mtime_ns for name in
              ("Rd_0.7.npz", "results/Rd_0.7_1.npz")]
    assert main(arguments) == 0
    assert [(out / name).stat().st_mtime_ns for name in
            ("Rd_0.7.npz", "results/Rd_0.7_1.npz")] == stamps


def test_bad_targets_give_a_clear_error_and_exit_code(tmp_path, capsys):
    code = main(["library", "--EI", "0.05", "--Rd", "0.7", "--Rg", "0.002",
                 "--out", str(tmp_path / "x.npz")])
    assert code == 2
    assert "EI" in capsys.readouterr().err
