import csv

import shapes
from studies.cli import main


def test_demo_writes_libraries_figures_and_table(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "-n", "2"]) == 0
    rows = list(csv.DictReader((out / "particles.csv").open()))
    assert len(rows) == 6
    for name in ("Rd_0.5", "Rd_0.7", "Rd_0.9"):
        assert (out / f"{name}.png").stat().st_size > 1000
        assert len(shapes.load_library(out / f"{name}.npz")) == 2
    assert "Rd=0.9" in capsys.readouterr().out


def test_rerun_reuses_finished_groups(tmp_path):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "-n", "2"]) == 0
    stamp = (out / "Rd_0.7.npz").stat().st_mtime_ns
    assert main(["demo", "--out", str(out), "-n", "2"]) == 0
    assert (out / "Rd_0.7.npz").stat().st_mtime_ns == stamp


def test_bad_targets_give_a_clear_error_and_exit_code(tmp_path, capsys):
    code = main(["library", "--EI", "0.05", "--Rd", "0.7", "--Rg", "0.002",
                 "--out", str(tmp_path / "x.npz")])
    assert code == 2
    assert "EI" in capsys.readouterr().err
