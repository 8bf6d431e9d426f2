"""Bad input, tried systematically: every public callable of the packages and every CLI
subcommand is fed a table of malformed inputs, and each must be refused with a clear
error of the package's own hierarchy (:class:`fdem.FdemError` or
:class:`shapes.ShapesError`), within a time limit: never a raw numpy, numba, zip or key
error, never a hang, never a silent result.

The public names come from the modules' ``__all__``; a name that has no row here (and is
not an exception, a constant, a module or a record listed in ``RECORDS``) fails
``test_every_public_name_has_a_row``.
"""

from __future__ import annotations

import contextlib
import inspect
import json
import math
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from bad_input_fdem import fdem_rows
from bad_input_studies import other_rows
from bad_input_support import _write, inputs

import fdem
import shapes
from fdem.post import breakage
from studies import breakage as sbk
from studies import cli, fidelity, report, sweep, weibull
from studies import strength_fractal as fractal

OURS = (fdem.FdemError, shapes.ShapesError)

#: Modules whose ``__all__`` is the public surface tried here.
MODULES = {"fdem": fdem, "shapes": shapes, "fdem.io": fdem.io, "fdem.post.plot": fdem.post.plot,
           "fdem.post.fields": fdem.post.fields, "fdem.post.breakage": breakage,
           "fdem.post.snapshots": fdem.post.snapshots, "studies.sweep": sweep,
           "studies.weibull": weibull, "studies.breakage": sbk,
           "studies.report": report, "studies.strength_fractal": fractal,
           "studies.fidelity": fidelity}

#: Public classes that are records a function returns, not built from user input; their
#: producers have rows.
RECORDS = {
    "fdem.Fragments": "returned by Result.fragments_at",
    "fdem.Peak": "returned by first_major_peak",
    "fdem.TimeStep": "returned by Scene.time_step",
    "fdem.MeshQuality": "returned by TriMesh.quality",
    "fdem.Result": "returned by run and load_result (rows for its methods below)",
    "fdem.post.breakage.BreakageRow": "returned by breakage_path",
    "shapes.Indices": "returned by measure",
    "shapes.TargetGroup": "checked where it is used: the Sweep row",
    "shapes.Design": "a record of shapes.DESIGNS; a design is chosen by name (table2_groups)",
    "studies.sweep.Case": "made by Sweep.cases",
    "studies.breakage.VogelPeukertFit": "returned by vogel_peukert_fit",
    "studies.breakage.TavaresFit": "returned by tavares_fit",
    "studies.breakage.JKFit": "returned by jk_fit",
    "studies.breakage.SizeEffectFit": "returned by size_effect_fit",
    "studies.sweep.SweepSummary": "returned by run_sweep",
    "studies.weibull.WeibullFit": "returned by fit_rank_regression",
    "studies.weibull.MaximumLikelihoodFit": "returned by fit_mle",
    "studies.sweep.TextProgress": "a progress printer; its stream is the caller's",
    "studies.report.GroupSummary": "returned by group_summaries",
    "studies.strength_fractal.FractalRelation": "returned by fractal_strength_relation",
}

NAN, INF = math.nan, math.inf
TIME_LIMIT = 30.0  # seconds: a call that takes longer is a hang


class Hang(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds: float):
    def fire(signum, frame):
        raise Hang(f"no answer within {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


# --- inputs ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Good files of each format, and damaged copies of each kind."""
    folder = tmp_path_factory.mktemp("bad_input")
    contour = shapes.disc(0.01, 64)
    result = fdem.crush(contour, mesh_size=2.5e-3, stop=fdem.Stop(strain=0.002),
                        loading=fdem.Loading(speed=0.3))
    library = shapes.generate_library(0.75, 0.9, 1e-4, 1, seed=3, n_points=512)
    good = {"result": result.save(folder / "result.npz"),
            "library": library.save(folder / "library.npz")}
    mesh = fdem.mesh_contour(contour, 2.5e-3)
    fdem.io.write_mesh(folder / "mesh.vtu", mesh)
    good["mesh"] = folder / "mesh.vtu"
    table = folder / "sweep" / "results.csv"
    table.parent.mkdir()
    table.write_text(",".join(sweep.table_columns()) + "\n")
    good["table"] = table
    damaged = {}
    for kind, path in good.items():
        data = path.read_bytes()
        damaged[kind, "empty"] = _write(folder / f"{kind}-empty{path.suffix}", b"")
        damaged[kind, "truncated"] = _write(folder / f"{kind}-cut{path.suffix}",
                                            data[:len(data) // 2])
        damaged[kind, "text"] = _write(folder / f"{kind}-text{path.suffix}",
                                       b"not a file of this kind\n")
        damaged[kind, "missing"] = folder / f"{kind}-missing{path.suffix}"
    for kind, member in (("result", "metadata.npy"), ("result", "history/force_top.npy"),
                         ("library", "metadata.npy"), ("library", "contours.npy")):
        damaged[kind, f"flipped {member}"] = _flipped(good[kind], member, folder)
    for kind, path in (("result", good["result"]), ("library", good["library"])):
        damaged[kind, "version 99"] = _rewritten(path, folder, lambda m: m.update(version=99))
        damaged[kind, "version '1'"] = _rewritten(path, folder, lambda m: m.update(version="1"))
    damaged["result", "a library"] = good["library"]
    damaged["library", "a result"] = good["result"]
    damaged["result", "no metadata"] = folder / "plain.npz"
    np.savez(damaged["result", "no metadata"], x=np.arange(3))
    damaged["library", "no metadata"] = damaged["result", "no metadata"]
    damaged["library", "altered contour"] = _altered_library(good["library"], folder)
    lines = table.read_bytes() + b"Rd=0.5/s0/000,broken row\nRd=0.5/s0/001,another\n"
    damaged["table", "rows without checksums"] = _write(folder / "rows.csv", lines)
    damaged["table", "another csv"] = _write(folder / "other.csv", b"a,b\n1,2\n")
    return {"good": good, "damaged": damaged, "contour": contour, "mesh": mesh,
            "result": result, "library": library, "folder": folder}


def _flipped(path: Path, member: str, folder: Path) -> Path:
    """A copy of the archive with one byte flipped in the middle of ``member``'s data."""
    with zipfile.ZipFile(path) as archive:
        info = archive.getinfo(member)
    data = bytearray(path.read_bytes())
    offset = info.header_offset
    name_length = int.from_bytes(data[offset + 26:offset + 28], "little")
    extra_length = int.from_bytes(data[offset + 28:offset + 30], "little")
    start = offset + 30 + name_length + extra_length
    data[start + info.compress_size // 2] ^= 0xFF
    return _write(folder / f"flipped-{member.replace('/', '-')}-{path.name}", bytes(data))


def _rewritten(path: Path, folder: Path, change) -> Path:
    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files}
    meta = json.loads(arrays["metadata"].tobytes())
    change(meta)
    arrays["metadata"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    out = folder / f"rewritten-{meta['version']}-{path.name}"
    np.savez(out, **arrays)
    return out


def _altered_library(path: Path, folder: Path) -> Path:
    """Valid zip, valid metadata, a contour that its controls do not give."""
    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files}
    arrays["contours"] = arrays["contours"] * 1.01
    out = folder / "altered.npz"
    np.savez(out, **arrays)
    return out


# --- the table ------------------------------------------------------------------------------

def rows(f) -> dict[str, list]:
    """Public name -> [(label, call)]: each call must be refused with one of OURS."""
    v = inputs(f)  # built once: a scene, a cohesive mesh
    return {**fdem_rows(f, v), **other_rows(f, v)}


def _public_names() -> set[str]:
    names = set()
    for prefix, module in MODULES.items():
        for name in module.__all__:
            value = getattr(module, name)
            if (inspect.ismodule(value) or not callable(value)
                    or (inspect.isclass(value) and issubclass(value, BaseException))):
                continue
            names.add(f"{prefix}.{name}")
    return names


def _table_names() -> list[str]:
    """The names of :func:`rows` (the calls need the files; the names are read from the
    source of the return statements of its parts, so that tests can be parametrized by
    them)."""
    import ast
    import textwrap

    names = []
    for part in (fdem_rows, other_rows):
        function = ast.parse(textwrap.dedent(inspect.getsource(part))).body[0]
        table = next(node.value for node in function.body if isinstance(node, ast.Return))
        names += [key.value for key in table.keys]
    return names


def test_every_public_name_has_a_row():
    public = _public_names()
    covered = set(_table_names()) | set(RECORDS)
    missing = sorted(public - covered)
    assert not missing, f"public names without bad-input rows: {missing}"
    # a row is a public name, or a method of a public class ("fdem.Result.save")
    stale = sorted(name for name in covered - public if name.rsplit(".", 1)[0] not in public)
    assert not stale, f"rows for names that are not public: {stale}"


@pytest.fixture(scope="module")
def table(files):
    return rows(files)


@pytest.mark.parametrize("name", _table_names())
def test_bad_input_is_refused_clearly(table, name):
    """Each malformed input raises one of the package's errors, with a message, in time."""
    assert table[name], f"{name} has no inputs"
    wrong = []
    for label, call in table[name]:
        with time_limit(TIME_LIMIT):
            try:
                value = call()
            except OURS as error:
                if not str(error).strip():
                    wrong.append(f"[{label}] an empty message")
                continue
            except Hang:
                wrong.append(f"[{label}] no answer within {TIME_LIMIT:g} s")
                continue
            except Exception as error:
                wrong.append(f"[{label}] raised {type(error).__name__}: {error}")
                continue
        wrong.append(f"[{label}] accepted, returned {type(value).__name__}")
    assert not wrong, f"{name}: " + "; ".join(wrong)


def test_damaged_files_name_their_path(files):
    """Every loader names the path and what is wrong, for every kind of damage."""
    loaders = {"result": fdem.load_result, "library": shapes.load_library,
               "mesh": fdem.io.read_mesh, "table": sweep.read_table}
    for (kind, how), path in files["damaged"].items():
        with pytest.raises(OURS) as caught:
            loaders[kind](path)
        assert str(path) in str(caught.value), (kind, how, str(caught.value))


def test_a_mm_contour_is_refused_before_gmsh(monkeypatch):
    import fdem.mesh

    def entered(*args, **kwargs):
        raise AssertionError("gmsh was entered")

    monkeypatch.setattr(fdem.mesh.meshing, "_meshed", entered)
    with pytest.raises(fdem.InvalidInputError, match="millimetres, divide it by 1000"):
        fdem.mesh_contour(shapes.disc(0.01, 64) * 1000, 1e-3)


# --- the CLI ----------------------------------------------------------------------------------

def cli_rows(f) -> list[tuple[str, list[str]]]:
    folder = f["folder"]
    contour_mm = folder / "mm.npy"
    np.save(contour_mm, shapes.disc(0.01, 64) * 1000)
    return [
        ("weibull missing", ["weibull", str(folder / "none.csv")]),
        ("weibull a result file", ["weibull", str(f["good"]["result"])]),
        ("weibull another csv", ["weibull", str(f["damaged"]["table", "another csv"])]),
        ("weibull bad confidence", ["weibull", str(f["good"]["table"]), "--confidence",
                                    "2"]),
        ("report missing", ["report", str(folder / "none.csv"), "--out", str(folder / "r")]),
        ("sweep missing", ["sweep", str(folder / "none.toml")]),
        ("sweep binary", ["sweep", str(f["good"]["library"])]),
        ("crush missing contour", ["crush", "--contour", str(folder / "none.npy")]),
        ("crush millimetres", ["crush", "--contour", str(contour_mm), "--out",
                               str(folder / "c.npz")]),
        ("crush damaged library", ["crush", "--library",
                                   str(f["damaged"]["library", "truncated"])]),
        ("crush index beyond", ["crush", "--library", str(f["good"]["library"]), "--index",
                                "9"]),
        ("crush negative friction", ["crush", "--library", str(f["good"]["library"]),
                                     "--friction", "-1", "--mesh-size", "2e-3"]),
        ("library bad target", ["library", "--EI", "2", "--Rd", "0.7", "--Rg", "0.002",
                                "--out", str(folder / "l.npz")]),
        ("library bad area", ["library", "--EI", "0.75", "--Rd", "0.7", "--Rg", "0.002",
                              "--area", "-1", "--out", str(folder / "l.npz")]),
        ("table2 bad n", ["table2", "-n", "0", "--out", str(folder / "t2")]),
        ("table2 bad design", ["table2", "--design", "rough", "--out", str(folder / "t2")]),
        ("demo bad n", ["demo", "-n", "0", "--out", str(folder / "d")]),
        ("demo bad mesh size", ["demo", "-n", "1", "--mesh-size=-2e-3", "--out",
                                str(folder / "d")]),
        ("breakage missing", ["breakage", str(folder / "none"), "--out", str(folder / "b")]),
        ("breakage no cases", ["breakage", str(f["good"]["table"].parent), "--out",
                               str(folder / "b")]),
        ("breakage bad classes", ["breakage", str(f["good"]["table"].parent), "--out",
                                  str(folder / "b"), "--classes", "0"]),
        ("end-of-test no records", ["end-of-test", "--crushing", str(folder), "--out",
                                    str(folder / "e")]),
    ]


_CLI_LABELS = ["weibull missing", "weibull a result file", "weibull another csv",
               "weibull bad confidence", "report missing", "sweep missing", "sweep binary",
               "crush missing contour", "crush millimetres", "crush damaged library",
               "crush index beyond", "crush negative friction", "library bad target",
               "library bad area", "table2 bad n", "table2 bad design", "demo bad n",
               "demo bad mesh size", "breakage missing", "breakage no cases",
               "breakage bad classes", "end-of-test no records"]


def test_cli_rows_are_listed(files):
    assert [label for label, _ in cli_rows(files)] == _CLI_LABELS


@pytest.mark.parametrize("label", _CLI_LABELS)
def test_cli_refuses_bad_input_in_one_line(files, capsys, label):
    """In-process: exit code 2, one line on stderr starting 'error:', no traceback."""
    argv = dict(cli_rows(files))[label]
    with time_limit(TIME_LIMIT):
        code = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, (label, code, err)
    assert len(err) == 1 and err[0].startswith("error: "), (label, err)
    assert "Traceback" not in err[0] and "internal error" not in err[0]


def test_cli_in_a_process_exits_2_without_traceback_and_debug_shows_it(files):
    missing = str(files["folder"] / "none.csv")
    plain = subprocess.run([sys.executable, "-m", "studies", "weibull", missing],
                           capture_output=True, text=True, timeout=120)
    assert plain.returncode == 2
    assert plain.stderr.strip().splitlines() == [
        f"error: {missing} does not exist: expected a sweep's results.csv or its folder"]
    debug = subprocess.run([sys.executable, "-m", "studies", "--debug", "weibull", missing],
                           capture_output=True, text=True, timeout=120)
    assert debug.returncode != 0 and "Traceback" in debug.stderr
