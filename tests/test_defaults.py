"""One set of crushing defaults (``fdem.DEFAULTS``), read by every place that sets one,
and the default platen speed checked at the defaults as shipped."""

import dataclasses
import inspect

import pytest

import fdem
import shapes
from studies import sweep
from studies.cli import _parser
from studies.verification import accuracy, crushing_phase

#: The keys of a crushing default that an item declares as a field (``<item>.<field>``).
FIELDS = ("loading.speed", "platens.friction", "damping.ratio", "numerics.safety",
          "contact.face_factor", "contact.corner_factor")


def test_the_declaration_holds_every_default_once():
    assert set(fdem.DEFAULTS) == {"mesh_size", "stop", *FIELDS}
    with pytest.raises(TypeError):
        fdem.DEFAULTS["platens.friction"] = 0.0  # read-only: a default changes in one place


def test_the_builder_and_the_scene_read_the_declaration():
    builder = inspect.signature(fdem.compression_scene).parameters
    fields = {f.name: f.default for f in dataclasses.fields(fdem.Scene)}
    built = fdem.compression_scene(shapes.disc(0.01))
    for key in FIELDS:
        item, name = key.split(".")
        # the builder's item keywords default to None: the item with its own defaults
        assert builder[item].default is None, key
        assert getattr(getattr(built, item), name) == fdem.DEFAULTS[key], key
        # a Scene is given its platens (their stiffness): the item's own defaults
        default = fdem.Platens() if item == "platens" else fields[item]
        assert getattr(default, name) == fdem.DEFAULTS[key], key
    assert builder["stop"].default == fields["stop"] == built.stop == fdem.DEFAULTS["stop"]
    # the mesh size: None meshes a contour at the declared size
    assert builder["mesh_size"].default is None
    assert built.info["mesh_size"] == fdem.DEFAULTS["mesh_size"]
    # fdem.crush has no defaults of its own: it passes everything to the builder
    assert [p for p in inspect.signature(fdem.crush).parameters.values()
            if p.default is not inspect.Parameter.empty] == [
        inspect.signature(fdem.crush).parameters["progress"]]


def test_the_command_line_and_the_studies_read_the_declaration():
    args = _parser().parse_args(["crush", "--contour", "particle.npy"])
    assert args.friction == fdem.DEFAULTS["platens.friction"]
    assert args.mesh_size == fdem.DEFAULTS["mesh_size"]
    # unset: fdem's own defaults apply
    assert args.speed is None and args.damping is None
    for key in FIELDS:
        assert sweep.SOLVER_DEFAULTS[key] == fdem.DEFAULTS[key], key
    for name, value in fdem.DEFAULTS["stop"].describe().items():
        assert sweep.SOLVER_DEFAULTS[f"stop.{name}"] == value, name
    assert sweep.SOLVER_DEFAULTS["mesh_size"] == fdem.DEFAULTS["mesh_size"]
    # Table 2 sets only the material and the mesh size; the rest is the declaration's
    assert {key for key, _ in sweep.table2_sweep().solver} == {"material", "mesh_size"}
    setting = accuracy.Setting("", "", 0.0)
    assert (accuracy.FRICTION, setting.mesh_size, setting.damping, setting.safety) == (
        fdem.DEFAULTS["platens.friction"], fdem.DEFAULTS["mesh_size"],
        fdem.DEFAULTS["damping.ratio"], fdem.DEFAULTS["numerics.safety"])
    assert (crushing_phase.FRICTION, crushing_phase.MESH_SIZE) == (
        fdem.DEFAULTS["platens.friction"], fdem.DEFAULTS["mesh_size"])


def test_the_default_speed_is_within_2_percent_of_a_run_three_times_slower():
    """At the defaults as shipped (nothing passed but the speed of the slower run), a
    20 mm disc on the default 1 mm mesh: the first major peak at the default speed lies
    within 2 % of the one at a third of it. Between frictionless platens, the defaults
    before platen friction 0.5, the same pair differs by 5.8 % (99.9 against 106.1 kN/m):
    which face fails first decides that peak (``docs/validation/accuracy/defaults/defaults.md``)."""
    disc = shapes.disc(0.02)
    default = fdem.crush(disc)
    slower = fdem.crush(disc, loading=fdem.Loading(speed=fdem.DEFAULTS["loading.speed"] / 3.0))
    assert default.scene.loading.speed == fdem.DEFAULTS["loading.speed"]
    assert default.scene.platens.friction == fdem.DEFAULTS["platens.friction"]
    assert default.peak_is_fracture and slower.peak_is_fracture
    error = abs(default.peak_force - slower.peak_force) / slower.peak_force
    print(f"peak {default.peak_force / 1e3:.2f} kN/m at {default.scene.loading.speed:g} m/s, "
          f"{slower.peak_force / 1e3:.2f} at a third of it: {100 * error:.2f} %")
    assert error < 0.02
    assert max(default.energy_balance_error, slower.energy_balance_error) < 0.02


def _record(question, particle, friction, speed, peak, seed=0, fracture=True):
    return {"question": question, "particle": particle, "friction": friction,
            "platen_speed": speed, "seed": seed, "peak_force": peak,
            "peak_is_fracture": fracture, "case_id": f"{particle}{friction}{speed}{seed}",
            "energy_balance_error": 1e-4, "steps": 1, "n_fragments": 1,
            "crushing_strength": peak, "peak_imbalance": 0.0}


def test_the_defaults_study_applies_its_criteria_as_written():
    """On made-up records: the friction with the fewest peaks that are not a fracture
    wins, ties to the smaller; the speed reference is the slowest run, converged when
    its move from the next faster one is within the perturbed spread."""
    from studies.verification import defaults as study

    records = []
    for mu, tipped in ((0.0, 5), (0.25, 1), (0.5, 1)):
        records += [_record("friction", f"demo:Rd=0.5/{i}", mu, 0.03, 1.0, fracture=i >= tipped)
                    for i in range(len(study.DEMO_GROUPS) * study.DEMO_PARTICLES)]
    rows = study.friction_rows(records)
    assert [r["not_fracture"] for r in rows] == [5, 1, 1]
    assert study.chosen_friction(rows) == 0.25
    peaks = {0.1: 110.0, 0.03: 101.0, 0.01: 100.2, 0.003: 100.0}
    speed = [_record("speed", "disc", 0.5, v, f) for v, f in peaks.items()]
    speed += [_record("speed", "disc", 0.5, 0.03, 100.0 + k, seed=k) for k in (1, 2)]
    (row,) = study.speed_rows(speed)
    assert row["reference"] == 0.003
    assert row["spread"] == pytest.approx(1.0 / 101.5)
    assert row["converged"]  # moved 0.2 %, within the 0.99 % spread
    assert row["default_error"] == pytest.approx(0.01)
    assert row["fastest_within"] == 0.03  # 0.1 m/s is 10 % off
    speed[3] = _record("speed", "disc", 0.5, 0.003, 98.0)
    (row,) = study.speed_rows(speed)
    assert not row["converged"]  # moved 2.2 %
    # not converged: the next slower speed is called for, and then the one after it
    assert study.slower_cases(speed) == [study.Case("speed", "disc", 0.5, 0.001)]
    speed.append(_record("speed", "disc", 0.5, 0.001, 96.0))
    (row,) = study.speed_rows(speed)
    assert row["reference"] == 0.001 and not row["converged"]
    assert study.slower_cases(speed) == [study.Case("speed", "disc", 0.5, 0.0003)]
    # converged, or the slowest run, or not a fracture: no more
    assert study.slower_cases([*speed, _record("speed", "disc", 0.5, 0.0003, 96.5)]) == []
    assert study.slower_cases([*speed, _record("speed", "disc", 0.5, 0.0003, 80.0)]) == []
    speed[-1] = _record("speed", "disc", 0.5, 0.001, 96.0, fracture=False)
    assert study.slower_cases(speed) == []
