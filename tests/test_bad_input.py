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
import dataclasses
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


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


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


def _damaged_file_rows(files, kind: str, loader) -> list:
    return [(f"{kind} {how}", (lambda p=path: loader(p)))
            for (k, how), path in files["damaged"].items() if k == kind]


# --- the table ------------------------------------------------------------------------------

def rows(f) -> dict[str, list]:
    """Public name -> [(label, call)]: each call must be refused with one of OURS."""
    C, M, R, L = f["contour"], f["mesh"], f["result"], f["library"]
    CM = fdem.insert_cohesive(M)
    scene = fdem.compression_scene(M, mesh_size=2.5e-3)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) * 0.01
    bowtie = np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float) * 0.01
    mm = shapes.disc(0.01, 64) * 1000  # a contour in millimetres
    e, law = fdem.SANDSTONE.solid, fdem.SANDSTONE.cohesive
    good_law = dict(kn=law.kn, ks=law.ks, tn0=law.tn0, ts0=law.ts0, GIc=law.GIc,
                    GIIc=law.GIIc)
    return {
        # fdem: meshing
        "fdem.mesh_contour": [
            ("millimetres", lambda: fdem.mesh_contour(mm, 1e-3)),
            ("size 0", lambda: fdem.mesh_contour(C, 0.0)),
            ("size negative", lambda: fdem.mesh_contour(C, -1e-3)),
            ("size nan", lambda: fdem.mesh_contour(C, NAN)),
            ("size inf", lambda: fdem.mesh_contour(C, INF)),
            ("size str", lambda: fdem.mesh_contour(C, "1e-3")),
            ("size tiny: too many elements", lambda: fdem.mesh_contour(C, 1e-7)),
            ("contour nan", lambda: fdem.mesh_contour(np.full((10, 2), NAN), 1e-3)),
            ("contour empty", lambda: fdem.mesh_contour(np.zeros((0, 2)), 1e-3)),
            ("contour 3 columns", lambda: fdem.mesh_contour(np.zeros((10, 3)), 1e-3)),
            ("contour self-intersecting", lambda: fdem.mesh_contour(bowtie, 1e-3)),
            ("contour strings", lambda: fdem.mesh_contour([["a", "b"]] * 4, 1e-3)),
            ("algorithm", lambda: fdem.mesh_contour(C, 1e-3, algorithm="fast")),
        ],
        "fdem.normalized_contour": [
            ("None", lambda: fdem.normalized_contour(None)),
            ("inf", lambda: fdem.normalized_contour(np.full((5, 2), INF))),
            ("two points", lambda: fdem.normalized_contour(square[:2])),
            ("self-intersecting", lambda: fdem.normalized_contour(bowtie)),
        ],
        "fdem.polygon_area": [
            ("strings", lambda: fdem.polygon_area("square")),
            ("1D", lambda: fdem.polygon_area(np.arange(4.0))),
            ("nan", lambda: fdem.polygon_area(np.full((4, 2), NAN))),
        ],
        "fdem.resampled_contour": [
            ("spacing 0", lambda: fdem.resampled_contour(C, 0.0)),
            ("spacing nan", lambda: fdem.resampled_contour(C, NAN)),
            ("contour nan", lambda: fdem.resampled_contour(np.full((5, 2), NAN), 1e-3)),
        ],
        "fdem.TriMesh": [
            ("index out of range", lambda: fdem.TriMesh(M.points, M.triangles + 10**6)),
            ("negative index", lambda: fdem.TriMesh(M.points, M.triangles - 10**6)),
            ("points nan", lambda: fdem.TriMesh(np.full_like(M.points, NAN), M.triangles)),
            ("triangles float", lambda: fdem.TriMesh(M.points, M.triangles + 0.5)),
            ("empty", lambda: fdem.TriMesh(np.zeros((0, 2)), np.zeros((0, 3), int))),
            ("4 columns", lambda: fdem.TriMesh(M.points, np.zeros((3, 4), int))),
        ],
        "fdem.insert_cohesive": [
            ("a contour", lambda: fdem.insert_cohesive(C)),
            ("None", lambda: fdem.insert_cohesive(None)),
        ],
        "fdem.CohesiveMesh": [
            ("points of another mesh", lambda: dataclasses.replace(CM, points=CM.points[:5])),
            ("sides out of range", lambda: dataclasses.replace(
                CM, cohesive_side_a=CM.cohesive_side_a + 10**6)),
        ],
        # fdem: materials
        "fdem.Elastic": [
            ("E negative", lambda: fdem.Elastic(E=-1.0, nu=0.2, density=2000.0)),
            ("nu 0.5", lambda: fdem.Elastic(E=1e9, nu=0.5, density=2000.0)),
            ("density nan", lambda: fdem.Elastic(E=1e9, nu=0.2, density=NAN)),
            ("E str", lambda: fdem.Elastic(E="1e9", nu=0.2, density=2000.0)),
        ],
        "fdem.CohesiveLaw": [
            ("tn0 0", lambda: fdem.CohesiveLaw(**{**good_law, "tn0": 0.0})),
            ("GIc negative", lambda: fdem.CohesiveLaw(**{**good_law, "GIc": -1.0})),
            ("kn inf", lambda: fdem.CohesiveLaw(**{**good_law, "kn": INF})),
            ("mixed_mode", lambda: fdem.CohesiveLaw(**good_law, mixed_mode="other")),
            ("softening absent", lambda: fdem.CohesiveLaw(**{**good_law, "GIc": 1e-12})),
        ],
        "fdem.Rock": [
            ("solid a number", lambda: fdem.Rock(1.0, law, e)),
            ("cohesive None", lambda: fdem.Rock(e, None, e)),
        ],
        # fdem: scenes and runs
        "fdem.Stop": [
            ("strain negative", lambda: fdem.Stop(strain=-0.1)),
            ("strain nan", lambda: fdem.Stop(strain=NAN)),
            ("max_steps 0", lambda: fdem.Stop(max_steps=0)),
            ("post_peak 2", lambda: fdem.Stop(post_peak=2.0)),
            ("nothing stops", lambda: fdem.Stop()),
        ],
        "fdem.AdaptiveLoading": [
            ("fast 0", lambda: fdem.AdaptiveLoading(fast=0.0)),
            ("onset nan", lambda: fdem.AdaptiveLoading(onset=NAN)),
            ("settle negative", lambda: fdem.AdaptiveLoading(settle=-1.0)),
        ],
        "fdem.compression_scene": [
            ("particle None", lambda: fdem.compression_scene(None)),
            ("mesh_size negative", lambda: fdem.compression_scene(C, mesh_size=-1e-3)),
            ("mesh_size of another mesh", lambda: fdem.compression_scene(M, mesh_size=1e-2)),
            ("friction negative", lambda: fdem.compression_scene(M,
                                                                 platens=fdem.Platens(friction=-0.5))),
            ("speed nan", lambda: fdem.compression_scene(M, loading=fdem.Loading(speed=NAN))),
            ("speed 0", lambda: fdem.compression_scene(M, loading=fdem.Loading(speed=0.0))),
            ("damping inf", lambda: fdem.compression_scene(M, damping=fdem.Damping(ratio=INF))),
            ("safety 2", lambda: fdem.compression_scene(M, numerics=fdem.Numerics(safety=2.0))),
            ("dt above the limit",
             lambda: fdem.compression_scene(M, numerics=fdem.Numerics(dt=1.0)).time_step),
            ("outputs unknown",
             lambda: fdem.compression_scene(M, recording=fdem.Recording(outputs=("everything",)))),
            ("history_points 10**9", lambda: fdem.compression_scene(M,
                                                                    recording=fdem.Recording(history_points=10**9))),
            ("platens", lambda: fdem.compression_scene(M, platens=fdem.Platens(kind="round"))),
            ("material", lambda: fdem.compression_scene(M, material="SANDSTONE")),
            ("mesh_options on a mesh", lambda: fdem.compression_scene(
                M, mesh_options={"algorithm": "delaunay"})),
            ("cohesive_factor 'table'", lambda: fdem.compression_scene(
                M, cohesive_factor="table")),
            ("cohesive_factor 0", lambda: fdem.compression_scene(M, cohesive_factor=0.0)),
        ],
        "fdem.Scene": [
            ("mesh a contour", lambda: fdem.Scene(mesh=C, solid=e, law=law,
                                                  platens=fdem.Platens(stiffness=1e12))),
            ("platen stiffness unset", lambda: fdem.Scene(mesh=CM, solid=e, law=law,
                                                          platens=fdem.Platens())),
            ("platens a string", lambda: fdem.Scene(mesh=CM, solid=e, law=law, platens="flat")),
            ("law missing", lambda: fdem.Scene(mesh=CM, solid=e, law=None,
                                               platens=fdem.Platens(stiffness=1e12))),
            ("adaptive with an elastic zone", lambda: fdem.Scene(
                mesh=CM, solid=e, law=law, platens=fdem.Platens(stiffness=1e12),
                loading=fdem.Loading(adaptive=fdem.AdaptiveLoading()), elastic_zone=1e-3)),
        ],
        "fdem.Platens": [
            ("kind round", lambda: fdem.Platens(kind="round")),
            ("stiffness negative", lambda: fdem.Platens(stiffness=-1.0)),
            ("friction nan", lambda: fdem.Platens(friction=NAN)),
            ("width 0", lambda: fdem.Platens(width=0.0)),
            ("friction a string", lambda: fdem.Platens(friction="high")),
        ],
        "fdem.Loading": [
            ("speed 0", lambda: fdem.Loading(speed=0.0)),
            ("adaptive a dict", lambda: fdem.Loading(adaptive={"fast": 1.0})),
            ("initial velocity", lambda: fdem.Loading(initial_velocity="still")),
            ("adaptive from rest", lambda: fdem.Loading(adaptive=fdem.AdaptiveLoading(),
                                                        initial_velocity="rest")),
        ],
        "fdem.FragmentContact": [
            ("on 1", lambda: fdem.FragmentContact(on=1)),
            ("friction negative", lambda: fdem.FragmentContact(friction=-0.1)),
            ("face factor 0", lambda: fdem.FragmentContact(face_factor=0.0)),
            ("corner factor inf", lambda: fdem.FragmentContact(corner_factor=INF)),
            ("edge window reversed", lambda: fdem.FragmentContact(edge_window=(0.5, 0.2))),
            ("corner window of three", lambda: fdem.FragmentContact(corner_window=(0, 1, 2))),
        ],
        "fdem.Damping": [
            ("ratio negative", lambda: fdem.Damping(ratio=-0.1)),
            ("reference", lambda: fdem.Damping(reference="zero")),
        ],
        "fdem.Numerics": [
            ("safety 0", lambda: fdem.Numerics(safety=0.0)),
            ("dt negative", lambda: fdem.Numerics(dt=-1e-8)),
            ("force_dt a string", lambda: fdem.Numerics(force_dt="yes")),
            ("energy tolerance nan", lambda: fdem.Numerics(energy_tolerance=NAN)),
        ],
        "fdem.Recording": [
            ("history points 1", lambda: fdem.Recording(history_points=1)),
            ("history strain 0", lambda: fdem.Recording(history_strain=0.0)),
            ("outputs a string", lambda: fdem.Recording(outputs="snapshots")),
            ("outputs unknown", lambda: fdem.Recording(outputs=("movie",))),
        ],
        "fdem.crush": [
            ("unknown option", lambda: fdem.crush(C, frixion=0.5)),
            ("a flat option of before the items", lambda: fdem.crush(C, friction=0.5)),
            ("cohesive_penalty, now cohesive_factor",
             lambda: fdem.crush(C, cohesive_penalty="table")),
            ("millimetres", lambda: fdem.crush(mm)),
            ("progress a number", lambda: fdem.crush(M, mesh_size=2.5e-3, progress=3,
                                                     stop=fdem.Stop(max_steps=1))),
        ],
        "fdem.run": [
            ("a contour", lambda: fdem.run(C)),
            ("a mesh", lambda: fdem.run(M)),
        ],
        "fdem.first_major_peak": [
            ("empty", lambda: fdem.first_major_peak([])),
            ("nan", lambda: fdem.first_major_peak([1.0, NAN, 2.0])),
            ("2D", lambda: fdem.first_major_peak(np.zeros((3, 3)))),
            ("drop 2", lambda: fdem.first_major_peak(np.arange(10.0), drop=2.0)),
            ("start beyond", lambda: fdem.first_major_peak(np.arange(10.0), start=20)),
        ],
        "fdem.load_result": _damaged_file_rows(f, "result", fdem.load_result),
        "fdem.Result.fragments_at": [
            ("sample beyond", lambda: R.fragments_at(10**6)),
            ("sample float", lambda: R.fragments_at(0.5)),
        ],
        "fdem.Result.parting_crack": [
            ("fraction 0", lambda: R.parting_crack(fraction=0.0)),
            ("fraction nan", lambda: R.parting_crack(fraction=NAN)),
        ],
        "fdem.Result.save": [
            ("into a missing folder's file", lambda: R.save(f["good"]["result"] / "x.npz")),
        ],
        "fdem.post.snapshots.write_snapshots": [
            ("a result without snapshots",
             lambda: fdem.post.snapshots.write_snapshots(R, f["folder"] / "run.xdmf")),
        ],
        # fdem.io, fdem.post.plot, fdem.post.fields
        "fdem.io.read_mesh": _damaged_file_rows(f, "mesh", fdem.io.read_mesh),
        "fdem.io.read_mesh_with_data": _damaged_file_rows(f, "mesh",
                                                           fdem.io.read_mesh_with_data),
        "fdem.io.from_meshio": [
            ("a number", lambda: fdem.io.from_meshio(3)),
            ("a contour", lambda: fdem.io.from_meshio(C)),
        ],
        "fdem.io.to_meshio": [
            ("a contour", lambda: fdem.io.to_meshio(C)),
            ("point data of another size", lambda: fdem.io.to_meshio(
                M, point_data={"u": np.zeros(3)})),
        ],
        "fdem.io.write_mesh": [
            ("unknown format", lambda: fdem.io.write_mesh(f["folder"] / "m.unknown", M)),
            ("cell data nan shape", lambda: fdem.io.write_mesh(
                f["folder"] / "m.vtu", M, cell_data={"s": np.zeros((2, 2, 2))})),
        ],
        "fdem.post.plot.plot_crack_pattern": [
            ("a contour", lambda: fdem.post.plot.plot_crack_pattern(C)),
            ("snapshot without snapshots", lambda: fdem.post.plot.plot_crack_pattern(R,
                                                                               snapshot=3)),
        ],
        "fdem.post.plot.plot_force_displacement": [
            ("a library", lambda: fdem.post.plot.plot_force_displacement(L)),
        ],
        # fdem.post.breakage
        "fdem.post.breakage.specific_energy": [
            ("density 0", lambda: breakage.specific_energy(1.0, 0.0, 1.0)),
            ("area nan", lambda: breakage.specific_energy(1.0, 2650.0, NAN)),
            ("density str", lambda: breakage.specific_energy(1.0, "2650", 1.0))],
        "fdem.post.breakage.specific_energies": [
            ("not a history", lambda: breakage.specific_energies([1, 2], 2650.0, 1.0)),
            ("sample out", lambda: breakage.specific_energies(R.history, 2650.0, 1.0,
                                                               10**6)),
            ("sample float", lambda: breakage.specific_energies(R.history, 2650.0, 1.0,
                                                                 1.5))],
        "fdem.post.breakage.min_feret_width": [
            ("two points", lambda: breakage.min_feret_width([[0, 0], [1, 1]])),
            ("nan", lambda: breakage.min_feret_width([[0, 0], [1, NAN], [1, 1]])),
            ("3D", lambda: breakage.min_feret_width(np.zeros((4, 3))))],
        "fdem.post.breakage.piece_sizes": [
            ("measure", lambda: breakage.piece_sizes(CM.points, CM.triangles,
                                                     np.zeros(CM.n_triangles, int), [1.0],
                                                     "sieve")),
            ("labels short", lambda: breakage.piece_sizes(CM.points, CM.triangles, [0],
                                                          [1.0])),
            ("label beyond", lambda: breakage.piece_sizes(
                CM.points, CM.triangles, np.full(CM.n_triangles, 3), [1.0], "min_feret")),
            ("negative area", lambda: breakage.piece_sizes(
                CM.points, CM.triangles, np.zeros(CM.n_triangles, int), [-1.0]))],
        "fdem.post.breakage.parent_size": [
            ("index beyond", lambda: breakage.parent_size(CM.points, CM.triangles + 10**6)),
            ("float triangles", lambda: breakage.parent_size(CM.points, CM.triangles * 1.0)),
            ("measure", lambda: breakage.parent_size(CM.points, CM.triangles, "sieve"))],
        "fdem.post.breakage.passing": [
            ("lengths differ", lambda: breakage.passing([1.0, 2.0], [1.0], 1.5)),
            ("no area", lambda: breakage.passing([1.0], [0.0], 1.5)),
            ("aperture nan", lambda: breakage.passing([1.0], [1.0], NAN)),
            ("size inf", lambda: breakage.passing([INF], [1.0], 1.0)),
            ("text", lambda: breakage.passing(["a"], [1.0], 1.0))],
        "fdem.post.breakage.t_n": [
            ("n 0", lambda: breakage.t_n([1.0], [1.0], 1.0, 0)),
            ("d0 negative", lambda: breakage.t_n([1.0], [1.0], -1.0, 10)),
            ("floor nan", lambda: breakage.t_n([1.0], [1.0], 1.0, 10, floor=NAN))],
        "fdem.post.breakage.t_family": [
            ("family 0", lambda: breakage.t_family([1.0], [1.0], 1.0, family=(10, 0))),
            ("floor -1", lambda: breakage.t_family([1.0], [1.0], 1.0, floor=-1.0))],
        "fdem.post.breakage.perimeter": [
            ("3 columns", lambda: breakage.perimeter(np.zeros((4, 3)), CM.triangles,
                                                     CM.cohesive_lengths)),
            ("index beyond", lambda: breakage.perimeter(CM.points, CM.triangles + 10**6,
                                                        CM.cohesive_lengths))],
        "fdem.post.breakage.new_surface": [
            ("short", lambda: breakage.new_surface(CM.cohesive_lengths, [True])),
            ("not boolean", lambda: breakage.new_surface(
                CM.cohesive_lengths, np.zeros(CM.n_cohesive)))],
        "fdem.post.breakage.specific_surface": [
            ("perimeter 0", lambda: breakage.specific_surface(0.0, 0.0, 2650.0, 1.0)),
            ("new negative", lambda: breakage.specific_surface(1.0, -1.0, 2650.0, 1.0))],
        "fdem.post.breakage.loading_stiffness": [
            ("lengths differ", lambda: breakage.loading_stiffness([0, 1], [0, 1, 2], 1)),
            ("peak beyond", lambda: breakage.loading_stiffness([0, 1], [0, 1], 2)),
            ("peak float", lambda: breakage.loading_stiffness([0, 1], [0, 1], 1.0)),
            ("low above high", lambda: breakage.loading_stiffness([0, 1], [0, 1], 1, 0.6,
                                                                  0.5)),
            ("no force", lambda: breakage.loading_stiffness([0, 1], [0, 0], 1)),
            ("nan", lambda: breakage.loading_stiffness([0, NAN], [0, 1], 1))],
        "fdem.post.breakage.breakage_path": [
            ("not a result", lambda: breakage.breakage_path("result.npz")),
            ("sample out", lambda: breakage.breakage_path(R, samples=[10**6])),
            ("sample text", lambda: breakage.breakage_path(R, samples="0")),
            ("measure", lambda: breakage.breakage_path(R, measure="sieve"))],
        "fdem.post.breakage.measures_of": [
            ("not a result", lambda: breakage.measures_of(None)),
            ("measure", lambda: breakage.measures_of(R, measure="sieve"))],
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
        "shapes.load_library": _damaged_file_rows(f, "library", shapes.load_library),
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
        "studies.sweep.read_table": _damaged_file_rows(f, "table", sweep.read_table),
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
            ("an argument", lambda: _no_arguments(sweep.table_columns)),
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


def _no_arguments(function):
    """A function without parameters takes no input to get wrong: checked by its signature."""
    if inspect.signature(function).parameters:
        raise AssertionError(f"{function.__name__} takes parameters: give it rows")
    raise fdem.InvalidInputError("no parameters")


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
    source of its return statement, so that tests can be parametrized by them)."""
    import ast
    import textwrap

    function = ast.parse(textwrap.dedent(inspect.getsource(rows))).body[0]
    table = next(node.value for node in function.body if isinstance(node, ast.Return))
    return [key.value for key in table.keys]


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
    ]


_CLI_LABELS = ["weibull missing", "weibull a result file", "weibull another csv",
               "weibull bad confidence", "report missing", "sweep missing", "sweep binary",
               "crush missing contour", "crush millimetres", "crush damaged library",
               "crush index beyond", "crush negative friction", "library bad target",
               "library bad area", "table2 bad n", "table2 bad design", "demo bad n",
               "demo bad mesh size", "breakage missing", "breakage no cases",
               "breakage bad classes"]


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
