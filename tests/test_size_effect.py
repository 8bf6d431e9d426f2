"""The size-effect study: its scaling, its order of cases, its fits and one real case."""

import math

import numpy as np
import pytest

import fdem
import shapes
from shapes.polygon import area_centroid, scaled_to_diameter
from studies import size_effect as se


def test_a_particle_is_scaled_to_its_area_equivalent_diameter_about_its_centroid():
    contour = shapes.disc(0.05, 64) * np.array([1.0, 0.5]) + 0.3
    for d in (0.01, 0.1):
        area, centroid = area_centroid(scaled_to_diameter(contour, d))
        assert area == pytest.approx(math.pi * d**2 / 4, rel=1e-12)
        assert np.allclose(centroid, 0.0, atol=1e-15)
    assert np.allclose(scaled_to_diameter(contour, 0.1),
                       10.0 * scaled_to_diameter(contour, 0.01), rtol=1e-12, atol=1e-15)


def test_cases_run_cheapest_first_and_bad_input_is_refused():
    contours = {"disc": shapes.disc(0.05, 64), "Rd=0.7/00": shapes.disc(0.05, 32)}
    items = se.cases(contours)
    assert len(items) == len(contours) * len(se.SIZES) * len(se.PENALTIES)
    assert len({name for name, _ in items}) == len(items)
    costs = [se._COST[item[2]] * item[1] ** 3 for _, item in items]
    assert costs == sorted(costs)
    assert items[0][0] == "disc@10mm_table" and items[-1][0].endswith("@100mm_alpha50")
    with pytest.raises(fdem.InvalidInputError, match="sizes"):
        se.cases(contours, sizes=(0.0,))
    with pytest.raises(fdem.InvalidInputError, match="penalty"):
        se.cases(contours, penalties=("alpha10",))
    with pytest.raises(fdem.InvalidInputError, match="not a Table 2 group"):
        se.particles("Rd=0.8", 1)


def test_the_fits_give_back_a_bazant_law_and_a_tavares_size_law():
    strength, d0 = 3.0e6, 0.04  # B f_t (Pa), m
    e_inf, e_d0, phi = 8.0, 0.02, 1.3  # J/kg, m
    rows = []
    for size in (10.0, 25.0, 50.0, 100.0):
        d = size * 1e-3
        for k, f in enumerate((0.9, 1.0, 1.1)):  # a spread symmetric about the law
            rows.append({"particle": f"g/{k:02d}", "set": "g", "size_mm": size,
                         "penalty": "table", "peak_is_fracture": True,
                         "crushing_strength": strength / math.sqrt(1 + d / d0) * f,
                         "specific_fracture_energy": e_inf * (1 + (e_d0 / d) ** phi) * f,
                         "steps": 10, "wall_time": 1.0})
    (fit,) = se.fits(se.summary(rows))
    assert fit["bazant_strength"] == pytest.approx(strength, rel=1e-9)
    assert fit["bazant_d0"] == pytest.approx(d0, rel=1e-9)
    assert fit["apparent_m"] == pytest.approx(-2 / fit["exponent"])
    assert (fit["tavares_e_inf"], fit["tavares_d0"], fit["tavares_phi"]) == pytest.approx(
        (e_inf, e_d0, phi), rel=1e-6)
    text = se.markdown(rows)
    assert "| g | table | 4 |" in text and "| g | table | 100 | 3 / 3 |" in text


def test_a_real_case_records_strength_and_specific_fracture_energy(tmp_path):
    rows = se.run(tmp_path, n=0, sizes=(10.0,), penalties=("table",), workers=0)
    (row,) = rows
    assert not row.get("error") and row["peak_is_fracture"]
    # 10 mm is a quarter of the cohesive length: the whole ligament near tn0 at the peak,
    # so the splitting stress 2 F / (pi d) is close to tn0 and the strength above the 50 mm
    # disc's 2.56 MPa
    tn0 = fdem.SANDSTONE.cohesive.tn0
    assert 0.9 * tn0 < row["brazilian_strength"] < 1.3 * tn0
    assert row["crushing_strength"] > 2.56e6
    assert row["specific_fracture_energy"] > 0
    assert (tmp_path / "size_effect.csv").read_text().count("\n") == 2
    assert (tmp_path / "size_effect.png").stat().st_size > 0
    assert "| disc | table | 10 | 1 / 1 |" in (tmp_path / "size_effect.md").read_text()
