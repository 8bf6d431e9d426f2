"""The numerical stability suite (``studies.verification.stability``) at its reduced size.

Every case must meet the suite's pass rule (complete with a closed energy balance and
finite measures, or be refused with a clear error); beside it, the physics each case
stands for: the time step under stiffer cohesive penalties, one strength for the similar
1 mm and 1 m particles, and the refusals with their types and messages. The rule itself
is checked on made-up results, so that it can fail.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import fdem
from studies.verification import stability

REDUCED = stability.REDUCED


@pytest.fixture(scope="module")
def suite() -> dict[str, dict]:
    return {row["case"]: row for row in stability.run_suite("reduced")}


@pytest.mark.parametrize("name", stability.CASE_NAMES)
def test_case_meets_the_pass_rule(suite, name):
    row = suite[name]
    print(f"\n{name}: {row['outcome']}; energy error {row['energy_error']}; {row['note']}")
    assert row["passed"], row["outcome"]


def _undamped(limit: float, alpha: float) -> float:
    """The undamped limit ``2 / omega`` of a damped one, ``dt = 2 / (sqrt(omega^2 +
    alpha^2 / 4) + alpha / 2)`` (fdem.timestep)."""
    return 2.0 / math.sqrt(4.0 / limit**2 - 2.0 * alpha / limit)


def test_time_step_shrinks_as_the_square_root_of_the_cohesive_penalty(suite):
    """Gershgorin: the critical row sum over the mass is ``(S + k K) / m`` with ``S`` the
    solid and platen terms and ``K`` the cohesive and fragment-contact terms, which scale
    with kn. With the reference's terms alone (limits ``L_S, L_P, L_C, L_F``) that gives

        1 / sqrt(1/L_S^2 + 1/L_P^2 + k (1/L_C^2 + 1/L_F^2)) <= L(k)
            <= min(L_S, L_P, min(L_C, L_F) / sqrt(k)),

    and, row by row, ``L(1) / sqrt(k) <= L(k) <= L(1)``: once the cohesive term limits,
    the step falls as ``1 / sqrt(k)``."""
    reference = stability.CASES[0].build(REDUCED)
    scene = fdem.compression_scene(reference.particle, **reference.options)
    terms = scene.time_step
    alpha = scene.damping_coefficient
    limits = {k: _undamped(suite[name]["dt_limit"], alpha) for k, name in
              ((1, "reference"), (10, "cohesive_kn_x10"), (100, "cohesive_kn_x100"))}
    for k, limit in limits.items():
        low = 1.0 / math.sqrt(terms.solid**-2 + terms.contact**-2
                              + k * (terms.cohesive**-2 + terms.fragment**-2))
        high = min(terms.solid, terms.contact, min(terms.cohesive, terms.fragment) / math.sqrt(k))
        print(f"\nkn x {k}: undamped limit {limit:.4g} s in [{low:.4g}, {high:.4g}]")
        assert low <= limit <= high
        assert limits[1] / math.sqrt(k) <= limit <= limits[1]
    # the fragment contact's k_t = f kn hbar / 2 scales with kn too, and at the default
    # factors (2, corner term 2) its rows are the larger of the two kn terms
    assert terms.fragment < terms.cohesive
    assert suite["cohesive_kn_x10"]["dt_limiting"] == "fragment"
    assert suite["cohesive_kn_x100"]["dt_limiting"] == "fragment"
    # the ratio from 10 x to 100 x, where the kn terms dominate, is close to
    # 1 / sqrt(10): between it and the ratio of the bounds
    ratio = limits[100] / limits[10]
    print(f"dt(100 kn) / dt(10 kn) = {ratio:.4f}, 1/sqrt(10) = {10**-0.5:.4f}")
    assert 10**-0.5 <= ratio < limits[10] / limits[1]
    # the step used is the safety fraction of the limit
    for name in ("reference", "cohesive_kn_x10", "cohesive_kn_x100"):
        assert suite[name]["dt"] == pytest.approx(0.8 * suite[name]["dt_limit"], rel=1e-12)


def test_similar_particles_of_1_mm_and_1_m_have_one_strength(suite):
    """A law scaled with the diameter (G x s, k / s) keeps every dimensionless group on
    the same mesh scaled, so the two sizes give one strength."""
    small, large = suite["size_scaled_1mm"], suite["size_scaled_1m"]
    ratio = large["crushing_strength"] / small["crushing_strength"]
    print(f"\nstrength 1 m / 1 mm: {ratio:.6f}")
    assert abs(ratio - 1.0) <= 0.01
    for d in stability.PAIR_DIAMETERS:
        rock = fdem.SANDSTONE.with_cohesive(stability.scaled_law(d))
        h = d / REDUCED.pair_ratio
        assert stability.characteristic_length(rock) / d == pytest.approx(
            stability.characteristic_length(fdem.SANDSTONE) / stability.REFERENCE_DIAMETER)
        assert rock.cohesive.kn * h == pytest.approx(
            fdem.SANDSTONE.cohesive.kn * stability.REFERENCE_DIAMETER / REDUCED.pair_ratio)


def test_the_remeshed_1_m_particle_is_another_mesh_with_its_ratio_reported(suite):
    """Meshed on its own, the 1 m particle is not the 1 mm mesh scaled (round-off in the
    resampled boundary moves gmsh's frontal mesher), so its strength ratio holds mesh
    noise; it is reported, not held to 1 % (it fell either side of 1 % on two gmsh
    builds at this coarse mesh)."""
    small, large = stability.PAIR_DIAMETERS
    own = stability.case_mesh("disc", large, large / REDUCED.pair_ratio)
    scaled = stability.case_mesh("disc", small, small / REDUCED.pair_ratio)
    assert not (own.triangles.shape == scaled.triangles.shape
                and np.allclose(own.points, scaled.points * (large / small)))
    row = suite["size_scaled_1m_remeshed"]
    ratio = row["crushing_strength"] / suite["size_scaled_1mm"]["crushing_strength"]
    assert np.isfinite(ratio)
    assert f"own mesh: strength ratio 1 m / 1 mm = {ratio:.5f}" in row["note"]


@pytest.mark.parametrize("law", ["table1", "alpha"])
def test_size_effect_at_one_law_is_reported_with_l_ch_over_d(suite, law):
    """One law at 1 mm and 1 m: l_ch = E' GIc / tn0^2 = 39.6 mm is 40 and 0.04 diameters."""
    small, large = suite[f"size_{law}_1mm"], suite[f"size_{law}_1m"]
    l_ch = stability.characteristic_length(fdem.SANDSTONE)
    assert l_ch == pytest.approx(fdem.SANDSTONE.solid.E / (1 - 0.3**2) * 60.0 / 5e6**2)
    assert f"l_ch/d = {l_ch / 1e-3:.4g}" in small["note"]
    assert f"l_ch/d = {l_ch:.4g}" in large["note"]
    ratio = large["crushing_strength"] / small["crushing_strength"]
    assert f"size effect: strength 1 m / 1 mm = {ratio:.4f}" in large["note"]


def test_soft_penalty_takes_in_no_contact_energy_at_its_first_failure(suite):
    """The 1 mm Table 1 particle (``kn h / E = 0.063`` here) lets intact corner-sharing
    triangles part by ``sigma / kn`` and overlap before any face frees. With a corner
    window opening below that, the first candidate list took their overlap in at once:
    0.8 % of the work, the whole of its 0.81 % energy error (1.59 % with
    ``fragment_penalty=2``). With the window floored at that parting
    (``fdem.scene.CORNER_COMPRESSION``) it reads 0.18 %."""
    assert suite["size_table1_1mm"]["energy_error"] < 0.005


def test_inadmissible_law_is_refused_at_construction():
    with pytest.raises(fdem.InadmissibleLawError,
                       match="softening branch does not exist.*allowed is GIc >"):
        stability.brittle_law(0.8)
    law = stability.brittle_law(1.2)
    assert law.delta_nf / law.delta_n0 == pytest.approx(1.2)
    assert law.delta_sf / law.delta_s0 == pytest.approx(1.2)


def test_time_step_above_the_limit_is_refused_unless_forced(suite):
    call = stability.disc_call(REDUCED)
    options = call.options
    limit = fdem.compression_scene(call.particle, **options).time_step.limit
    with pytest.raises(fdem.UnstableTimeStepError, match="above the stable limit.*force_dt"):
        fdem.crush(call.particle, numerics=fdem.Numerics(dt=1.1 * limit), **options)
    # forced, above the limit of the terms acting before a face fails (the fragment
    # term, which may set the computed limit, acts only after)
    active = stability.active_limit(call)
    assert active >= limit
    with pytest.raises(fdem.InstabilityError) as info:
        fdem.crush(call.particle, stop=stability.SHORT_STOP,
                   numerics=fdem.Numerics(dt=stability.UNSTABLE_DT_FACTOR * active,
                                          force_dt=True),
                   **options)
    error = info.value
    # the limit in force when it blew up: the start's, lowered as failures freed faces
    # that gained platen contacts (their rows enter the step)
    assert 0.5 * limit < error.dt_limit <= limit
    assert error.dt / active == pytest.approx(stability.UNSTABLE_DT_FACTOR)
    assert 0 < error.step < 1000
    assert suite["dt_forced_unstable"]["steps"] == error.step


def _fake(energy_error=1e-3, failed=0, peak=1e5, history_value=1.0, penetration=0.0,
          bottom=1e5, edge=1e-3):
    """A stand-in for a Result with just what the pass rule reads (mesh size 1 mm)."""
    history = {"energy_error": np.array([0.0, energy_error]),
               "fragment_penetration": np.array([0.0, penetration]),
               "force_top": np.array([history_value, 1e5]),
               "force_bottom": np.array([0.0, bottom]),
               "displacement": np.array([0.0, 1e-4]), "max_damage": np.array([0.0, 1.0])}
    scene = SimpleNamespace(info={"mesh_size": 1e-3}, edge_lengths=np.full((4, 3), edge),
                            height=0.05)
    return SimpleNamespace(
        scene=scene, history=history, energy_balance_error=energy_error,
        force=0.5 * (history["force_top"] + history["force_bottom"]),
        failed=np.arange(10) < failed, peak=SimpleNamespace(found=True, index=1),
        peak_force=peak, crushing_strength=0.9 * peak / 0.05, max_penetration=penetration,
        peak_imbalance=abs(1e5 - bottom) / (1e5 + bottom))


COMPLETES = stability.Case("made_up", "", lambda size: None)
REFUSED = stability.Case("made_up", "", lambda size: None, expected="InstabilityError",
                         message=("stable limit", "lower the time step"))


@pytest.mark.parametrize("result, passed", [
    (_fake(), True),
    (_fake(energy_error=0.015), False),
    (_fake(energy_error=0.015, failed=3), True),
    (_fake(energy_error=0.025, failed=3), False),
    (_fake(peak=float("nan")), False),
    (_fake(history_value=float("nan")), False),
    (_fake(penetration=2e-3), False),
    (_fake(bottom=0.8e5), False),
    (_fake(edge=3e-3), False),
], ids=["ok", "energy", "energy-fracture", "energy-fracture-high", "no-peak", "nan",
        "penetration", "one-platen-peak", "coarse-mesh"])
def test_pass_rule_of_a_completing_case(result, passed):
    assert stability.judge(COMPLETES, result, None)[0] is passed


def test_a_dynamic_case_is_not_held_to_a_quasi_static_peak():
    dynamic = stability.Case("made_up", "", lambda size: None, quasi_static=False)
    assert stability.judge(dynamic, _fake(bottom=0.5e5), None)[0]


def test_pass_rule_of_a_refused_case():
    error = fdem.InstabilityError("the state became non-finite", step=3, dt=2.0, dt_limit=1.0)
    assert stability.judge(REFUSED, None, error) == (True, "refused: InstabilityError")
    assert not stability.judge(REFUSED, _fake(), None)[0]
    assert not stability.judge(REFUSED, None, fdem.InvalidInputError("dt above limit"))[0]
    vague = stability.Case("made_up", "", lambda size: None, expected="InstabilityError",
                           message=("force_dt",))
    assert not stability.judge(vague, None, error)[0]
    assert not stability.judge(COMPLETES, None, error)[0]


def test_a_crashing_or_hanging_case_is_recorded_not_raised():
    def crash(size):
        raise RuntimeError("boom")

    row, result = stability.run_case(stability.Case("crash", "", crash), REDUCED)
    assert result is None and not row["passed"]
    assert row["outcome"] == "FAILED: RuntimeError" and "boom" in row["note"]
    hung = stability.Size("hung", 10e-3, 1e-3, 10.0, budget=0.0)
    row, _ = stability.run_case(stability.CASES[0], hung)
    assert row["outcome"] == "FAILED: BudgetExceeded" and "budget" in row["note"]


def test_command_line_writes_the_table(tmp_path, capsys):
    code = stability.main(["--reduced", "--cases", "inadmissible_law", "dt_above_limit",
                           "--out", str(tmp_path)])
    assert code == 0
    lines = (tmp_path / "stability.csv").read_text().splitlines()
    assert lines[0].split(",")[:5] == ["case", "varies", "expected", "outcome", "passed"]
    assert len(lines) == 3
    table = (tmp_path / "table.md").read_text()
    assert "refused: InadmissibleLawError" in table and "refused: UnstableTimeStepError" in table
    assert "2 of 2 cases passed" in capsys.readouterr().out
