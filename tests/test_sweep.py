"""studies.sweep: sweep files, kill and resume, Dask, failures, thread independence, CLI.

The sweeps are tiny (``studies/sweeps/tiny.toml``: 2 groups x 2 particles on a 5 mm mesh,
stopped at 1 % platen strain, about a second per case), so the whole file takes a minute
or so on 2 cores.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import fdem
import shapes
import studies
import studies.sweep as sweep_module
from studies.cli import main
from studies.sweep import (
    TIMING_COLUMNS,
    Sweep,
    crush_options,
    load_sweep,
    read_table,
    run_sweep,
    table2_sweep,
)

SWEEPS = Path(studies.__file__).parent / "sweeps"
TINY = SWEEPS / "tiny.toml"


def _comparable(rows: list[dict]) -> list[dict]:
    """Rows as written, less the columns that change from run to run."""
    return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in rows]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> list[dict]:
    """The tiny sweep run without interruption on two local workers."""
    out = tmp_path_factory.mktemp("reference")
    summary = run_sweep(load_sweep(TINY), out, workers=2, progress=False)
    assert (summary.cases, summary.run, summary.skipped) == (4, 4, 0)
    return read_table(out, typed=False)


# --- 1. sweep files ------------------------------------------------------------------------

def test_tiny_sweep_file_parses_into_its_cases():
    sweep = load_sweep(TINY)
    assert [g.name for g in sweep.groups] == ["Rd=0.5", "Rd=0.9"]
    cases = list(sweep.cases())
    assert [c.case_id for c in cases] == ["Rd=0.5/s0/000", "Rd=0.5/s0/001",
                                          "Rd=0.9/s0/000", "Rd=0.9/s0/001"]
    options = cases[0].options
    assert options == {"mesh_size": 5e-3, "platens": fdem.Platens(friction=0.0),
                       "stop": fdem.Stop(strain=0.01)}
    # the row records every solver key, defaults included: the builder's keywords and the
    # fields of every item
    assert cases[0].solver["loading.speed"] == fdem.Loading().speed
    assert cases[0].solver["material"] == "SANDSTONE"
    assert cases[0].solver["stop.post_peak"] is None  # a [stop] table is the whole stop
    assert set(cases[0].solver) == set(sweep_module.SOLVER_OPTIONS)


def test_lists_expand_as_a_grid_in_the_order_written(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text('n = 3\ngroups = ["Rd=0.7", {name = "mine", EI = 0.8, Rd = 0.6, '
                    'Rg = 0.002}]\n[platens]\nfriction = [0.0, 0.5]\n'
                    '[solver]\nmesh_size = [4e-3, 5e-3]\n'
                    '[[stop]]\nstrain = 0.01\n[[stop]]\nstrain = 0.02\npost_peak = 0.5\n'
                    '[recording]\noutputs = ["final_state"]\n')
    sweep = load_sweep(path)
    settings = sweep.settings()
    assert len(settings) == 8 and sweep.n_cases == 2 * 8 * 3
    assert [(s["platens.friction"], s["mesh_size"], s["stop.strain"])
            for s in settings[:3]] == [(0.0, 4e-3, 0.01), (0.0, 4e-3, 0.02), (0.0, 5e-3, 0.01)]
    # a list, not a grid
    assert all(s["recording.outputs"] == ["final_state"] for s in settings)
    ids = [c.case_id for c in sweep.cases()]
    assert ids[:4] == ["Rd=0.7/s0/000", "Rd=0.7/s0/001", "Rd=0.7/s0/002", "Rd=0.7/s1/000"]
    assert ids[-1] == "mine/s7/002"
    assert sweep.groups[1].seed == shapes.seed_from_name("mine")
    # the same sweep built in Python
    same = Sweep(groups=["Rd=0.7", sweep.groups[1]], n=3,
                 solver={"platens.friction": [0.0, 0.5], "mesh_size": [4e-3, 5e-3],
                         "stop": [fdem.Stop(strain=0.01), fdem.Stop(strain=0.02, post_peak=0.5)],
                         "recording": {"outputs": ("final_state",)}})
    assert same == sweep


def test_table2_file_is_the_table2_command():
    sweep = load_sweep(SWEEPS / "table2.toml")
    assert sweep == table2_sweep()
    assert sweep.n_cases == 9 * 20
    # the platen friction and the rest: the package defaults (fdem.DEFAULTS)
    assert dict(sweep.settings()[0]) == {"material": "SANDSTONE", "mesh_size": 1e-3}
    assert sweep.reading == "moving_average"


@pytest.mark.parametrize("text, match", [
    ("n = 2\nparticles = 3\n",
     r"unknown key 'particles'.*allowed: n, tolerance, reading, design, groups, solver"),
    ("n = '2'\n", r"n must be an integer >= 1.*'2'"),
    ("n = 0\n", r"n must be an integer >= 1"),
    ("tolerance = 2\n", r"tolerance must be a number in \(0, 1\)"),
    ("[platens]\nfrction = 0.5\n", r"unknown solver option 'platens.frction' \(did you mean "
                                   r"'platens.friction'\?\).*allowed.*mesh_size.*\[platens\]"),
    ("[solver]\nfriction = 0.5\n", r"solver.friction: 'friction' is now 'friction' of the "
                                   r"\[platens\] table \(platens.friction\)"),
    ("[solver]\nplaten_speed = 0.1\n", r"'platen_speed' is now 'speed' of the \[loading\]"),
    ("[solver]\ncohesive_penalty = 'table'\n", r"'cohesive_penalty' is now 'cohesive_factor' "
                                               r"of \[solver\].*left out for the material's kn"),
    ("[platens]\nfriction = 'high'\n", r"platens.friction must be a number, got 'high' "
                                       r"\(string\)"),
    ("[platens]\nfriction = [0.0, true]\n", r"platens.friction\[1\] must be a number, got True"),
    ("[solver]\nmesh_size = []\n", r"solver.mesh_size is an empty list"),
    ("[stop]\nstrian = 0.01\n", r"unknown solver option 'stop.strian' \(did you mean "
                                r"'stop.strain'"),
    ("[[stop]]\nstrian = 0.01\n", r"stop: Stop: unknown field 'strian'; allowed: "
                                  r"displacement, strain"),
    ("[stop]\nstrain = 2.0\n", r"solver setting 0 .*Stop.strain must be below 1"),
    ("[solver]\nstop = {strain = 2.0}\n", r"Stop.strain must be below 1"),
    ("[solver]\nmaterial = 'GRANITE'\n", r"unknown material; allowed: SANDSTONE"),
    ("[solver]\ncohesive = 1\n", r"solver.cohesive must be true or false"),
    ("groups = ['Rd=0.6']\n", r"'Rd=0.6' is not a Table 2 group; allowed names: EI=0.6"),
    ("[[groups]]\nname = 'a'\nEI = 0.7\nRd = 0.7\n", r"groups\[0\]: missing Rg"),
    ("[[groups]]\nname = 'a/b'\nEI = 0.7\nRd = 0.7\nRg = 0.002\n", r"may hold only letters"),
    ("[[groups]]\nname = 'a'\nEI = 0.05\nRd = 0.7\nRg = 0.002\n", r"groups\[0\] \(a\): .*EI"),
    ("solver = 3\n", r"solver must be a table"),
    ("n = \n", r"is not valid TOML"),
])
def test_bad_sweep_files_say_what_is_wrong_and_what_is_allowed(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match) as error:
        load_sweep(path)
    assert str(path) in str(error.value)


# --- 2. kill -9 and resume -----------------------------------------------------------------

def _rows_in(table: Path) -> int:
    try:
        return max(0, table.read_bytes().count(b"\n") - 1)
    except FileNotFoundError:
        return 0


def _group_alive(pgid: int) -> bool:
    """Any process of the group that is not a zombie (Linux /proc; elsewhere kill 0)."""
    proc = Path("/proc")
    if not proc.is_dir():
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return False
        return True
    for entry in proc.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            return True
    return False


def _sweep_command(out: Path) -> list[str]:
    return [sys.executable, "-m", "studies", "sweep", str(TINY), "--out", str(out),
            "--workers", "1"]


def test_killed_sweep_resumes_to_the_uninterrupted_table(tmp_path, reference):
    out = tmp_path / "killed"
    table = out / "results.csv"
    log = (tmp_path / "first.log").open("w")
    process = subprocess.Popen(_sweep_command(out), stdout=log, stderr=log,
                               start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while _rows_in(table) < 1 and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert process.poll() is None, "the sweep ended before it could be killed"
        assert _rows_in(table) >= 1, "no row within two minutes"
        os.kill(process.pid, signal.SIGKILL)  # the parent only: its worker is orphaned
        process.wait()
        # the orphaned worker notices and exits by itself
        deadline = time.monotonic() + 20
        while _group_alive(process.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not _group_alive(process.pid), "a worker outlived its killed sweep"
    finally:
        if _group_alive(process.pid):
            os.killpg(process.pid, signal.SIGKILL)
        log.close()
    first = read_table(out, typed=False)
    assert 1 <= len(first) < 4
    # a kill inside the write of a row leaves a cut line: it must not count
    with table.open("ab") as handle:
        handle.write(b"Rd=0.9/s0/001,Rd=0.9,0.75,0.9,0.002,123")
    assert len(read_table(out, typed=False)) == len(first)

    resumed = subprocess.run(_sweep_command(out), capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(first)} found done" in resumed.stdout
    rows = read_table(out, typed=False)
    assert _comparable(rows) == _comparable(reference)
    # the rows finished before the kill were not repeated, nor rewritten
    assert [r for r in rows if r["case_id"] in {f["case_id"] for f in first}] == first
    assert table.read_bytes().count(b"\n") == 1 + 4  # header + rows: the cut line is gone
    for row in rows:
        if not row["error"]:
            assert fdem.load_result(out / row["result_file"]).steps == int(row["steps"])


# --- 3. a Dask cluster ---------------------------------------------------------------------

def test_dask_local_cluster_gives_the_same_table(tmp_path, reference):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        summary = run_sweep(load_sweep(TINY), tmp_path / "address",
                            scheduler=cluster.scheduler_address, progress=False)
        assert summary.run == 4
        with distributed.Client(cluster) as client:
            run_sweep(load_sweep(TINY), tmp_path / "client", client=client, progress=False)
            assert client.status == "running"  # a client given is left open
    for out in ("address", "client"):
        assert _comparable(read_table(tmp_path / out, typed=False)) == _comparable(reference)


def test_a_cluster_without_distributed_installed_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(ImportError, match=r"pip install 'fdem-particles\[dask\]'"):
        run_sweep(load_sweep(TINY), tmp_path, scheduler="tcp://127.0.0.1:1", progress=False)


# --- 4. one and two numba threads ----------------------------------------------------------

def test_results_are_bitwise_identical_with_one_and_two_numba_threads(tmp_path):
    from fdem.config import PARALLEL_MIN_ELEMENTS

    group = next(g for g in shapes.TABLE2_GROUPS if g.name == "Rd=0.5")
    library = tmp_path / "library.npz"
    shapes.generate_library(group.EI, group.Rd, group.Rg, 2, seed=group.seed).save(library)
    files = {}
    for threads in (1, 2):
        files[threads] = tmp_path / f"threads{threads}.npz"
        # particle 1 on a 1.1 mm mesh: about 12700 elements, above PARALLEL_MIN_ELEMENTS, so the
        # parallel loops run on both threads; faces fail from 0.2 % strain on (at 0.1 m/s:
        # the default 0.03 m/s takes three times the steps to the same strain)
        command = [sys.executable, "-m", "studies", "crush", "--library", str(library),
                   "--index", "1", "--mesh-size", "1.1e-3", "--friction", "0.5",
                   "--speed", "0.1", "--strain", "0.003", "--out", str(files[threads])]
        run = subprocess.run(command, capture_output=True, text=True, timeout=300,
                             env={**os.environ, "NUMBA_NUM_THREADS": str(threads)})
        assert run.returncode == 0, run.stderr
    threads = subprocess.run([sys.executable, "-c", "import numba; print(numba.get_num_threads())"],
                             capture_output=True, text=True, timeout=120,
                             env={**os.environ, "NUMBA_NUM_THREADS": "2"})
    assert threads.stdout.strip() == "2"
    one, two = (np.load(files[t], allow_pickle=False) for t in (1, 2))
    assert len(one["mesh/triangles"]) + len(one["damage"]) >= PARALLEL_MIN_ELEMENTS
    assert one["failed"].any(), "no cohesive element failed: the test misses the cracks"
    assert sorted(one.files) == sorted(two.files)
    for name in one.files:
        if name == "metadata":
            meta = [json.loads(bytes(f[name]).decode()) for f in (one, two)]
            for m in meta:
                m.pop("wall_time")
            assert meta[0] == meta[1]
        else:
            assert one[name].dtype == two[name].dtype
            assert one[name].tobytes() == two[name].tobytes(), name


# --- 5. failures are rows ------------------------------------------------------------------

def test_failed_cases_are_recorded_and_the_others_complete(tmp_path, caplog):
    # dt 1e-6 is about 5 x the stable limit on this mesh: forced, the run goes unstable;
    # not forced, the scene refuses it
    sweep = Sweep(groups=["Rd=0.9"], n=1,
                  solver={"mesh_size": 5e-3, "stop": {"strain": 0.005},
                          "numerics.dt": [1e-7, 1e-6], "numerics.force_dt": [True, False]})
    out = tmp_path / "failing"
    seen = []
    summary = run_sweep(sweep, out, workers=0, progress=lambda *a: seen.append(a[:2]))
    assert (summary.run, summary.failed) == (4, 2)
    assert seen[0] == (0, 4) and seen[-1] == (4, 4)
    rows = read_table(out)
    by_id = {row["case_id"]: row for row in rows}
    assert by_id["Rd=0.9/s2/000"]["error"].startswith("InstabilityError: ")
    assert by_id["Rd=0.9/s3/000"]["error"].startswith("UnstableTimeStepError: dt = 1e-06 s is "
                                                      "above the stable limit")
    for failed in ("Rd=0.9/s2/000", "Rd=0.9/s3/000"):
        assert np.isnan(by_id[failed]["peak_force"]) and by_id[failed]["result_file"] == ""
    for done in ("Rd=0.9/s0/000", "Rd=0.9/s1/000"):
        row = by_id[done]
        assert row["error"] == "" and row["dt"] == 1e-7 and row["stop_reason"] == "displacement"
        # everything needed to rerun the row is in it
        options = crush_options(row)
        assert options["numerics"].dt == 1e-7 and options["stop"] == fdem.Stop(strain=0.005)
        assert options["material"] is fdem.SANDSTONE
        library = shapes.load_library(out / "libraries" / "Rd_0.9.npz")
        assert library.phase_seeds[row["particle"]] == row["phase_seed"]

    # resuming a finished sweep repeats nothing, failed cases included
    again = run_sweep(sweep, out, workers=0, progress=False)
    assert (again.run, again.skipped, again.failed) == (0, 4, 2)
    # the same sweep from the command line: some cases failed, so the exit code is 1
    toml = tmp_path / "failing.toml"
    toml.write_text('n = 1\ngroups = ["Rd=0.9"]\n[solver]\nmesh_size = 5e-3\n'
                    '[stop]\nstrain = 0.005\n[numerics]\ndt = [1e-7, 1e-6]\n'
                    'force_dt = [true, false]\n')
    assert main(["sweep", str(toml), "--out", str(out), "--no-progress"]) == 1
    # a result file deleted, another with one byte flipped: both cases run again, their
    # rows replaced (not doubled), the failed ones kept
    done = {row["case_id"]: out / row["result_file"] for row in rows if row["result_file"]}
    done["Rd=0.9/s0/000"].unlink()
    damaged = bytearray(done["Rd=0.9/s1/000"].read_bytes())
    damaged[len(damaged) // 2] ^= 0xFF
    done["Rd=0.9/s1/000"].write_bytes(bytes(damaged))
    rerun = run_sweep(sweep, out, workers=0, progress=False)
    assert (rerun.run, rerun.skipped, rerun.failed) == (2, 2, 2)
    assert "Rd=0.9/s0/000" in caplog.text and "is missing" in caplog.text
    assert "is damaged (its CRC-32 is not the row's)" in caplog.text
    assert sorted(row["case_id"] for row in read_table(out)) == sorted(by_id)
    for path in done.values():
        assert fdem.load_result(path).steps > 0
    # a cut last line is dropped when read, and truncated when the sweep resumes
    table = out / "results.csv"
    size = table.stat().st_size
    with table.open("ab") as handle:
        handle.write(b"Rd=0.9/s1/000,Rd=0.9,0.")
    assert len(read_table(out)) == 4 and "cut last line" in caplog.text
    run_sweep(sweep, out, workers=0, progress=False)
    assert table.stat().st_size == size
    # damage before the last line is not an interruption: refused
    lines = table.read_bytes().split(b"\n")
    lines[2] = lines[2].replace(b"Rd=0.9", b"Rd=0.8", 1)
    table.write_bytes(b"\n".join(lines))
    with pytest.raises(ValueError, match="damaged"):
        read_table(out)
    # another sweep in the same folder is refused before anything runs
    with pytest.raises(ValueError, match=r"holds another sweep .*what changed: n: 1 -> 2\. "
                                         r"To resume.*to start afresh, delete"):
        run_sweep(Sweep(groups=["Rd=0.9"], n=2, solver=dict(sweep.solver)), out, workers=0)


def test_a_sweep_generates_and_records_its_roughness_reading(tmp_path):
    """``reading`` of a sweep file: the libraries are generated and accepted under it,
    every row records it, and a folder of another reading is not resumed."""
    text = ('n = 1\ngroups = ["Rd=0.9"]\nreading = "lowpass"\n[solver]\nmesh_size = 5e-3\n'
            '[platens]\nfriction = 0.0\n[stop]\nstrain = 0.002\n')
    path = tmp_path / "lowpass.toml"
    path.write_text(text)
    sweep = load_sweep(path)
    assert sweep.reading == "lowpass"
    out = tmp_path / "out"
    run_sweep(sweep, out, workers=0, progress=False)
    (row,) = read_table(out)
    assert row["rg_reading"] == "lowpass"
    library = shapes.load_library(out / "libraries" / "Rd_0.9.npz")
    assert library.reading == "lowpass" and np.all(library.relative_errors <= 0.05)
    assert row["Rg"] == shapes.measure(library.contours[0], reading="lowpass").Rg
    with pytest.raises(ValueError, match="holds another sweep"):
        run_sweep(dataclasses.replace(sweep, reading="moving_average"), out, workers=0)
    path.write_text(text.replace('"lowpass"', '"smooth"'))
    with pytest.raises(ValueError, match="roughness reading 'smooth' is not one of"):
        load_sweep(path)


def test_a_sweep_with_a_design_runs_and_records_it(tmp_path):
    """``design`` of a sweep file: a Table 2 name takes the design's baseline (the smooth
    design's Rg for Rd=0.9), every row records the design, and so does the description;
    a default sweep's description stays as it was, so its folders resume."""
    text = ('n = 1\ngroups = ["Rd=0.9"]\ndesign = "smooth"\n[solver]\nmesh_size = 5e-3\n'
            '[platens]\nfriction = 0.0\n[stop]\nstrain = 0.002\n')
    path = tmp_path / "smooth.toml"
    path.write_text(text)
    sweep = load_sweep(path)
    rg = shapes.DESIGNS["smooth"].baseline()["Rg"]
    assert rg < shapes.DESIGNS["middle"].baseline()["Rg"]
    assert sweep.groups[0].targets == (0.75, 0.9, rg)
    assert sweep.describe()["design"] == "smooth"
    out = tmp_path / "out"
    run_sweep(sweep, out, workers=0, progress=False)
    (row,) = read_table(out)
    assert row["design"] == "smooth" and row["Rg_target"] == rg
    library = shapes.load_library(out / "libraries" / "Rd_0.9.npz")
    assert np.all(library.relative_errors <= 0.05)
    with pytest.raises(ValueError, match="holds another sweep"):
        run_sweep(Sweep(groups=["Rd=0.9"], n=1, solver=sweep.solver), out, workers=0)
    described = Sweep().describe()
    assert "design" not in described and "design" not in described["groups"][0]
    # a group of another design, or of this design under another reading, is refused
    with pytest.raises(ValueError, match="design 'middle' .* not one of the sweep's design "
                                         "'smooth'"):
        Sweep(groups=shapes.TABLE2_GROUPS[:1], design="smooth")
    with pytest.raises(ValueError, match="not one of the sweep's design 'smooth'"):
        dataclasses.replace(sweep, reading="lowpass")
    path.write_text(text.replace('"smooth"', '"rough"'))
    with pytest.raises(ValueError, match="design 'rough' is not a Table 2 design"):
        load_sweep(path)


def test_a_bad_range_is_refused_before_any_library_is_made(tmp_path, capsys):
    toml = tmp_path / "bad.toml"
    toml.write_text('n = 1\ngroups = ["Rd=0.5"]\n[solver]\nmesh_size = 5e-3\n'
                    '[platens]\nfriction = [0.5, -0.2]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(toml), "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"error: {toml}: solver setting 1 ({{'mesh_size': 0.005, 'platens.friction': -0.2}}): "
        "Platens.friction must be a non-negative finite number, got -0.2")
    assert not out.exists()  # no folder, no library, no sweep.json to tie it to the bad file
    toml.write_text(toml.read_text().replace("-0.2", "0.2"))
    sweep = load_sweep(toml)
    sweep.validate()  # the fixed file passes


# --- command line --------------------------------------------------------------------------

@pytest.mark.parametrize("command", ["sweep", "crush", "table2"])
def test_command_line_help(command):
    run = subprocess.run([sys.executable, "-m", "studies", command, "--help"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "--workers" in run.stdout or "--mesh-size" in run.stdout


def test_command_line_reports_a_bad_sweep_file(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text("[solver]\nfrction = 0.5\n")
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "unknown solver option 'frction'" in capsys.readouterr().err


def test_docstring_examples():
    import doctest

    import studies.sweep.definition

    failures, tried = doctest.testmod(studies.sweep.definition)
    assert tried > 0 and failures == 0


def test_a_worker_can_compile_a_kernel():
    """A sweep worker whose numba cache is cold compiles kernels after its setup; numba
    rereads its thread count before compiling and used to stop the worker with a
    RuntimeError (the setup had changed NUMBA_NUM_THREADS under a launched pool)."""
    code = ("import os, numba\n"
            "from studies.backends import init_worker\n"
            "init_worker(os.getppid())\n"
            "print(numba.njit(lambda x: x + 1)(1), numba.get_num_threads())\n")
    env = {key: value for key, value in os.environ.items() if key != "NUMBA_NUM_THREADS"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["2", "1"]
