"""Guards on units and sizes, the mesh size of a pre-built mesh, progress, reprs, compile
time and the command line's help texts."""

from __future__ import annotations

import argparse
import io
import math

import numba
import numpy as np
import pytest
from numba.core import event as numba_event

import fdem
import shapes
from fdem.scene import MESH_SIZE_RANGE
from fdem.solver import _CompileClock
from studies import cli
from studies.sweep import TextProgress

DISC = shapes.disc(0.01, 64)


@pytest.fixture(scope="module")
def mesh():
    return fdem.mesh_contour(DISC, 2.5e-3)


def test_the_element_count_is_checked_before_meshing():
    # 9e7 triangles expected: refused with the count, and no unit hint for a 10 mm disc
    with pytest.raises(fdem.InvalidInputError) as caught:
        fdem.mesh_contour(DISC, 1e-6)
    text = str(caught.value)
    expected = fdem.mesh.expected_elements(fdem.polygon_area(DISC), 1e-6)
    assert expected > fdem.mesh.MAX_ELEMENTS
    assert f"about {expected:,.0f} triangles" in text and "MAX_ELEMENTS" in text
    assert "millimetres" not in text
    count = fdem.mesh.expected_elements(fdem.polygon_area(DISC), 2.5e-3)
    assert count == pytest.approx(fdem.mesh_contour(DISC, 2.5e-3).n_triangles, rel=0.3)


def test_a_particle_of_unusual_size_warns_with_the_unit_hint():
    # contour and size both in millimetres: a normal count, a 10 m particle
    with pytest.warns(UserWarning, match="9.99 m across.*if the contour is in millimetres"):
        fdem.mesh_contour(DISC * 1000, 2.5)


def test_a_library_area_in_square_millimetres_warns():
    with pytest.warns(UserWarning, match="50 m across.*square millimetres, divide it by 1e6"):
        shapes.generate_library(0.75, 0.9, 1e-4, 1, seed=2, n_points=512,
                                area=shapes.DEFAULT_AREA * 1e6)


def test_a_prebuilt_mesh_has_its_own_mesh_size(mesh):
    # a mesh that does not know the size it was made at: its median edge
    bare = fdem.TriMesh(mesh.points, mesh.triangles)
    median = float(np.median(bare.edge_lengths))
    scene = fdem.compression_scene(bare)
    assert scene.info["mesh_size"] == median
    assert scene.platens.stiffness == pytest.approx(
        fdem.SANDSTONE.solid.plane_strain_modulus / median)
    # a given size close to it is kept (the perturbed-mesh studies give theirs)
    low, high = MESH_SIZE_RANGE
    for h in (0.71 * median, 1.39 * median):
        assert fdem.compression_scene(bare, mesh_size=h).info["mesh_size"] == h
    for h in (0.69 * median, 1.41 * median, 1e-3 * median):
        with pytest.raises(fdem.InvalidInputError, match=r"whose size is .* \(its median edge\)"):
            fdem.compression_scene(bare, mesh_size=h)
    assert fdem.compression_scene(fdem.insert_cohesive(bare)).info["mesh_size"] == median
    # a contour without a size is meshed at the declared default
    assert fdem.compression_scene(DISC).info["mesh_size"] == fdem.scene.MESH_SIZE


def test_a_mesh_made_by_mesh_contour_keeps_its_size():
    # a boundary rippled below the size: gmsh refines there and the median edge falls to
    # about half the size, which is still the size the mesh was made at
    theta = np.linspace(0.0, 2.0 * np.pi, 4000, endpoint=False)
    radius = 0.005 * (1.0 + 0.01 * np.sin(196 * theta))  # a 0.16 mm ripple on a 10 mm disc
    rippled = np.column_stack([radius * np.cos(theta), radius * np.sin(theta)])
    mesh = fdem.mesh_contour(rippled, 1e-3)
    assert mesh.size == 1e-3
    assert np.median(mesh.edge_lengths) < 0.7e-3
    assert fdem.compression_scene(mesh).info["mesh_size"] == 1e-3
    assert fdem.compression_scene(mesh, mesh_size=1e-3).info["mesh_size"] == 1e-3
    cohesive = fdem.insert_cohesive(mesh)
    assert cohesive.size == 1e-3 and cohesive.merged().size == 1e-3
    with pytest.raises(fdem.InvalidInputError, match=r"\(the size it was meshed at\)"):
        fdem.compression_scene(cohesive, mesh_size=2e-3)


def test_an_extreme_damping_ratio_warns(mesh):
    with pytest.warns(UserWarning, match="Damping.ratio 5 is above 1 of critical"):
        fdem.compression_scene(mesh, damping=fdem.Damping(ratio=5.0))


def test_compile_time_is_counted_apart():
    # a function never compiled before (no cache): its compilation is counted, and a second
    # call compiles nothing
    @numba.njit(cache=False)
    def doubled(x):
        return 2.0 * x

    clock = _CompileClock()
    with numba_event.install_listener("numba:compile", clock):
        doubled(1.0)
    first = clock.seconds
    with numba_event.install_listener("numba:compile", clock):
        doubled(2.0)
    assert first > 0.0 and clock.seconds == first


@pytest.fixture(scope="module")
def crushed():
    seen = []
    result = fdem.crush(DISC, mesh_size=2.5e-3, stop=fdem.Stop(strain=0.004), progress=seen.append,
                        loading=fdem.Loading(speed=0.3))
    return result, seen


def test_progress_reaches_the_end_and_compile_time_is_recorded(crushed, tmp_path):
    result, seen = crushed
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0)
    assert math.isfinite(result.compile_time) and result.compile_time >= 0.0
    assert fdem.load_result(result.save(tmp_path / "r.npz")).compile_time == result.compile_time
    # progress=True draws a bar only on a terminal: under pytest it is silent and runs
    quiet = fdem.crush(DISC, mesh_size=2.5e-3, stop=fdem.Stop(strain=0.001), progress=True,
                       loading=fdem.Loading(speed=0.3))
    assert quiet.steps > 0


def test_result_and_library_reprs_are_short_and_useful(crushed):
    result, _ = crushed
    text = repr(result)
    assert text.startswith("Result(") and "\n" not in text and len(text) < 250
    if result.peak.found:
        assert f"{result.crushing_strength / 1e6:.4g} MPa" in text
    else:
        assert "no first major peak" in text
    library = shapes.generate_library(0.75, 0.9, 1e-4, 3, seed=2, n_points=512)
    text = repr(library)
    assert text.startswith("ParticleLibrary(n=3, targets EI=0.75 Rd=0.9 Rg=0.0001")
    assert len(text) < 200 and "array" not in text


def test_library_progress_counts_particles():
    seen = []
    shapes.generate_library(0.75, 0.9, 1e-4, 3, seed=2, n_points=512, progress=seen.append)
    assert seen == [1, 2, 3]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_true_draws_a_bar_on_a_terminal_only(monkeypatch):
    terminal = _Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    shapes.generate_library(0.75, 0.9, 1e-4, 2, seed=2, n_points=512, progress=True)
    # tqdm draws at most every 0.1 s and clears the bar at the end: its start is there
    assert "library:" in terminal.getvalue() and "/2 [" in terminal.getvalue()
    fdem.crush(DISC, mesh_size=2.5e-3, stop=fdem.Stop(strain=0.001), progress=True,
               loading=fdem.Loading(speed=0.3))
    assert "crush:" in terminal.getvalue() and "% of travel" in terminal.getvalue()
    pipe = io.StringIO()  # not a terminal: nothing
    monkeypatch.setattr("sys.stderr", pipe)
    shapes.generate_library(0.75, 0.9, 1e-4, 1, seed=2, n_points=512, progress=True)
    assert pipe.getvalue() == ""


def test_sweep_progress_on_a_terminal_is_a_bar():
    stream = _Terminal()
    report = TextProgress(stream)
    report(0, 2, None)
    report(1, 2, {"case_id": "a/s0/000", "error": "InstabilityError: x"})
    report(2, 2, {"case_id": "a/s0/001", "error": ""})
    text = stream.getvalue()
    assert "2/2" in text and "failed=1" in text
    plain = io.StringIO()
    report = TextProgress(plain)
    report(0, 1, None)
    report(1, 1, {"case_id": "a/s0/000", "error": ""})
    assert plain.getvalue() == "sweep: 1/1 cases, 0:00:00\n"


def _options(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from ((f"{name} {option}", a) for option, a in _options(sub))
        elif not isinstance(action, argparse._HelpAction):
            yield (action.option_strings or [action.dest])[0], action


@pytest.mark.parametrize("module", ["cli", "bench.solver", "verification.accuracy",
                                    "verification.stability.run"])
def test_every_cli_option_has_a_help_text_with_its_default(module):
    import importlib

    parser = importlib.import_module(f"studies.{module}")._parser()
    missing, no_default = [], []
    for name, action in _options(parser):
        if not action.help or action.help == argparse.SUPPRESS:
            if not isinstance(action, argparse._SubParsersAction):
                missing.append(name)
            continue
        takes_value = action.nargs != 0 and not isinstance(
            action, argparse._StoreTrueAction | argparse._StoreFalseAction)
        if takes_value and action.option_strings and not action.required and not any(
                word in action.help for word in ("default", "required")):
            no_default.append(name)
    assert not missing, f"options without help: {missing}"
    assert not no_default, f"optional values whose help gives no default: {no_default}"


@pytest.mark.parametrize("command", list(cli.FORWARDED))
def test_dispatched_commands_print_their_own_program_name(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main([command, "--help"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: python -m studies {command}")
