"""The bad-input rows of :mod:`fdem` (tests/test_bad_input.py): public name -> [(label,
call)], each call refused with an error of the packages' own hierarchy."""

from __future__ import annotations

import dataclasses

import numpy as np
from bad_input_support import INF, NAN, damaged_file_rows

import fdem
from fdem.post import breakage


def fdem_rows(f, v) -> dict[str, list]:
    """Rows of fdem: meshing, materials, scenes and runs, io, post (``v``: :func:`inputs`)."""
    C = v['C']
    M = v['M']
    R = v['R']
    L = v['L']
    CM = v['CM']
    square = v['square']
    bowtie = v['bowtie']
    mm = v['mm']
    e = v['e']
    law = v['law']
    good_law = v['good_law']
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
        "fdem.load_result": damaged_file_rows(f, "result", fdem.load_result),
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
        "fdem.io.read_mesh": damaged_file_rows(f, "mesh", fdem.io.read_mesh),
        "fdem.io.read_mesh_with_data": damaged_file_rows(f, "mesh",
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
    }
