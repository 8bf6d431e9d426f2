"""Population fits of breakage measures (studies.breakage): exact samples give back
their parameters, the breakage matrix keeps mass, batch grinding has its closed form."""

import math

import numpy as np
import pytest

import fdem
from studies import breakage as sb


def _hazen(n):
    return (np.arange(1, n + 1) - 0.5) / n


def test_vogel_peukert_quantile_samples_give_back_f_mat_and_w_min():
    size, f_mat, w_min = 0.05, 0.8, 12.0  # m, kg/(J m), J/kg
    e = sb.vogel_peukert_quantile(_hazen(40), size, f_mat, w_min)
    np.testing.assert_allclose(sb.vogel_peukert_probability(e, size, f_mat, w_min),
                               _hazen(40), rtol=1e-12)
    fit = sb.vogel_peukert_fit(e[::-1], size)
    assert fit.f_mat == pytest.approx(f_mat, rel=1e-10)
    assert fit.w_min == pytest.approx(w_min, rel=1e-10)
    assert fit.x_w_min == pytest.approx(size * w_min, rel=1e-10)
    many = sb.vogel_peukert_quantile(_hazen(20000), size, f_mat, w_min)
    mle = sb.vogel_peukert_fit(many, size, method="mle")
    assert mle.f_mat == pytest.approx(f_mat, rel=2e-3)
    assert mle.w_min == pytest.approx(w_min, rel=2e-3)
    with pytest.raises(fdem.InvalidInputError, match="method"):
        sb.vogel_peukert_fit(e, size, method="moments")


def test_tavares_quantile_samples_give_back_e50_sigma_and_emax():
    e50, sigma, emax = 40.0, 0.6, 200.0
    p = _hazen(60)
    e = sb.tavares_quantile(p, e50, sigma, emax)
    np.testing.assert_allclose(sb.tavares_cdf(e, e50, sigma, emax), p, rtol=1e-10)
    fit = sb.tavares_fit(e)
    assert fit.e50 == pytest.approx(e50, rel=1e-5)
    assert fit.sigma == pytest.approx(sigma, rel=1e-5)
    assert fit.emax == pytest.approx(emax, rel=1e-4)
    plain = sb.tavares_fit(sb.tavares_quantile(p, e50, sigma))
    assert plain.e50 == pytest.approx(e50, rel=1e-6)
    assert plain.sigma == pytest.approx(sigma, rel=1e-6)
    assert plain.emax > 1e3 * e50
    # the size law E50 = E_inf (1 + (d0 / d)^phi) from four sizes
    d = np.array([0.01, 0.025, 0.05, 0.1])
    law = sb.tavares_size_law(d, 20.0, 0.03, 1.4)
    np.testing.assert_allclose(sb.tavares_size_fit(d, law), (20.0, 0.03, 1.4), rtol=1e-6)


def test_jk_and_size_effect_fits_give_back_their_constants():
    ecs = np.array([0.1, 0.25, 0.5, 1.0, 2.0, 4.0])  # kWh/t
    t10 = sb.jk_t10(ecs, 0.45, 1.3)
    fit = sb.jk_fit(ecs, np.append(t10[:-1], np.nan)[:len(ecs)])
    assert (fit.A, fit.b, fit.n) == (pytest.approx(0.45, rel=1e-6),
                                     pytest.approx(1.3, rel=1e-6), 5)
    d = np.array([0.01, 0.025, 0.05, 0.1])
    power = sb.size_effect_fit(d, 3e6 * (d / 0.05) ** -0.4)
    assert power.exponent == pytest.approx(-0.4, rel=1e-12)
    assert power.apparent_m == pytest.approx(5.0, rel=1e-12)
    bazant = sb.size_effect_fit(d, 4e6 / np.sqrt(1 + d / 0.036))
    assert bazant.bazant_strength == pytest.approx(4e6, rel=1e-10)
    assert bazant.bazant_d0 == pytest.approx(0.036, rel=1e-10)


def test_breakage_columns_sum_to_one_and_an_intact_particle_gives_the_identity():
    grid = sb.size_grid(0.08, 8)
    np.testing.assert_allclose(grid[1:] / grid[:-1], 1 / math.sqrt(2))
    d0 = 0.05  # in class 1 (0.0566 > d0 >= 0.04)
    j, intact = sb.breakage_column([d0], [1.0], d0, grid)
    assert j == 1
    np.testing.assert_array_equal(intact, np.eye(8)[:, 1])
    _, excluded = sb.breakage_column([d0], [1.0], d0, grid, diagonal="excluded")
    assert np.all(np.isnan(excluded))
    # a piece of exactly a sieve's size is retained on it: class 2 for sieve 3
    sizes = np.array([0.045, grid[3], 0.022, 0.001])
    areas = np.array([5.0, 2.0, 2.0, 1.0])
    _, column = sb.breakage_column(sizes, areas, d0, grid)
    np.testing.assert_allclose(column, [0, 0.5, 0.2, 0.2, 0, 0, 0, 0.1], rtol=1e-15)
    _, renormal = sb.breakage_column(sizes, areas, d0, grid, diagonal="excluded")
    np.testing.assert_allclose(renormal, [0, 0, 0.4, 0.4, 0, 0, 0, 0.2], rtol=1e-15)
    # self-similar: column 2 is column 1 shifted down a class, the pan keeps its own
    b = sb.breakage_matrix({1: column}, 8, self_similar=True)
    assert np.all(np.isnan(b[:, 0]))  # coarser than the measured column: not filled
    np.testing.assert_allclose(b[:, 1:].sum(axis=0), 1.0, rtol=1e-12)
    assert np.all(np.triu(np.nan_to_num(b), 1) == 0)  # lower triangular
    np.testing.assert_allclose(b[:, 2], [0, 0, 0.5, 0.2, 0.2, 0, 0, 0.1], rtol=1e-15)
    np.testing.assert_allclose(b[:, 6], [0, 0, 0, 0, 0, 0, 0.5, 0.5], rtol=1e-15)
    assert np.all(np.isnan(sb.breakage_matrix({1: column}, 8)[:, 0]))
    identity = sb.breakage_matrix({k: np.eye(8)[:, k] for k in range(8)}, 8)
    np.testing.assert_array_equal(identity, np.eye(8))
    with pytest.raises(fdem.InvalidInputError, match="larger than the feed"):
        sb.breakage_column([0.06], [1.0], d0, grid)


def test_vogel_peukert_breakage_function_fit_gives_back_q_and_y_prime():
    x = 0.05
    y = x * np.array([0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 0.9])
    cumulative = sb.vogel_peukert_breakage(y, x, 0.8, 0.012)
    q, y_prime = sb.vogel_peukert_breakage_fit(y, x, cumulative)
    assert q == pytest.approx(0.8, rel=1e-6) and y_prime == pytest.approx(0.012, rel=1e-6)


def test_batch_grinding_keeps_mass_and_matches_the_closed_forms():
    t = np.linspace(0.0, 5.0, 11)
    # one breaking class into a pan
    m = sb.batch_grinding([1.0, 0.0], [0.7, 0.0], [[0.0, 0.0], [1.0, 1.0]], t)
    np.testing.assert_allclose(m[:, 0], np.exp(-0.7 * t), rtol=1e-12)
    np.testing.assert_allclose(m[:, 1], 1 - np.exp(-0.7 * t), rtol=1e-12, atol=1e-15)
    # two breaking classes (the retained convention: a fifth stays) and a pan
    s1, s2 = 0.9, 0.4
    b = np.array([[0.2, 0, 0], [0.5, 0.0, 0], [0.3, 1.0, 1.0]])
    m = sb.batch_grinding([2.0, 0.0, 0.0], [s1, s2, 0.0], b, t)
    k1 = s1 * (1 - 0.2)
    np.testing.assert_allclose(m[:, 0], 2 * np.exp(-k1 * t), rtol=1e-12)
    m2 = 2 * 0.5 * s1 * (np.exp(-s2 * t) - np.exp(-k1 * t)) / (k1 - s2)
    np.testing.assert_allclose(m[:, 1], m2, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(m.sum(axis=1), 2.0, rtol=1e-12)
    with pytest.raises(fdem.InvalidInputError, match="sum to one"):
        sb.batch_grinding([1.0, 0.0], [0.7, 0.0], [[0.0, 0.0], [0.5, 1.0]], t)


def test_export_of_a_small_sweep_writes_the_three_files(tmp_path):
    """Two groups x 3 particles on a 5 mm mesh to 3 % strain: every particle has a row
    with units in the column names, its pieces' mass fractions sum to one, and the model
    file names its format, its units, the size grid and a column per feed class that
    sums to one."""
    import csv
    import json

    from studies.sweep import Sweep, run_sweep

    sweep = Sweep(groups=["Rd=0.5", "Rd=0.9"], n=3,
                  solver={"mesh_size": 5e-3, "platens.friction": 0.0, "loading.speed": 0.3,
                          "stop": fdem.Stop(strain=0.03)})
    run_sweep(sweep, tmp_path / "sweep", workers=0, progress=False)
    paths = sb.export(tmp_path / "sweep", tmp_path / "out")
    rows = list(csv.DictReader(open(paths["breakage"])))
    assert len(rows) == 6
    assert {"specific_fracture_energy_J_per_kg", "t10", "surface_ratio",
            "loading_stiffness_N_per_m2"} <= set(rows[0])
    assert all(float(r["mesh_floor_m"]) == pytest.approx(0.015) for r in rows)
    assert all(math.isnan(float(r["t10"])) for r in rows)  # 5 mm < three 5 mm elements
    pieces = list(csv.DictReader(open(paths["fragments"])))
    for case in {r["case_id"] for r in rows}:
        total = sum(float(p["mass_fraction"]) for p in pieces if p["case_id"] == case)
        assert total == pytest.approx(1.0, rel=1e-12)
    model = json.loads(paths["model"].read_text())
    assert (model["format"], model["version"], model["diagonal"]) == (
        "fdem-particles.breakage-model", 1, "retained")
    assert model["units"]["f_Mat"] == "kg/(J m)"
    assert set(model["groups"]) == {"Rd=0.5", "Rd=0.9"}
    for group in model["groups"].values():
        for column in group["b_ij_columns"].values():
            assert len(column) == len(model["size_grid_m"])
            assert sum(column) == pytest.approx(1.0, rel=1e-12)
