"""The end of the test: the fragment rule and the settling rule on exact samples."""

import math

import numpy as np
import pytest

import fdem
from studies.end_of_test import count_fragments, mass_median, qualifying, settled_strain


def _disc_area(diameter):
    return math.pi * diameter ** 2 / 4.0


def test_a_fragment_is_three_elements_across_and_smaller_pieces_are_not_counted():
    h = 1e-3
    areas = [_disc_area(d) for d in (10e-3, 3.001e-3, 2.999e-3, 0.5e-3)]
    assert count_fragments(areas, h) == 2
    assert count_fragments(areas, h, floor=0.4) == 4
    assert count_fragments([], h) == 0


def test_mass_median_is_the_size_at_which_half_the_area_passes():
    # areas 1, 1, 2 (in units of a 1 mm disc): half the area is reached at the second
    # piece from the smallest, so the median is a 1 mm piece; of 1, 1, 4, 4 it is the
    # first 4 (0.6 of the area up to it), a 2 mm piece
    unit = _disc_area(1e-3)
    assert mass_median([unit, 2 * unit, unit]) == pytest.approx(1e-3)
    assert mass_median([4 * unit, unit, 4 * unit, unit]) == pytest.approx(2e-3)
    assert math.isnan(mass_median([]))


def test_the_end_is_the_first_strain_from_which_the_mean_rises_by_at_most_one_sd():
    # strains 2, 5, 10, 15 %; three meshes
    rising = np.array([[2, 10, 20, 30], [4, 12, 22, 32], [6, 14, 24, 34]])
    assert settled_strain(rising) is None
    # from 10 %: mean 20 -> 21 (a rise of 1), sd at 10 % is 2: settled there
    settles = np.array([[2, 10, 18, 19], [4, 12, 20, 21], [6, 14, 22, 23]])
    assert settled_strain(settles) == 2
    # a count that falls later (pieces splitting below three elements) still settles
    flat = np.array([[9, 9, 8, 8], [11, 11, 10, 10], [10, 10, 9, 9]])
    assert settled_strain(flat) == 0
    # the rise is read to the largest later mean, not only to the last strain
    peak = np.array([[2, 10, 30, 18], [4, 12, 32, 20], [6, 14, 34, 22]])
    assert settled_strain(peak) == 2
    # for two bands alike: the first strain that qualifies for both, not the later of
    # their own first strains (A from 5 %; B at 2 %, not at 5 % (its mean falls and
    # rises again), at 10 %: both first at 10 %)
    a = np.array([[2, 10, 11, 11], [4, 12, 13, 13], [6, 14, 15, 15]])
    b = np.array([[6, 4, 11, 11], [10, 5, 12, 12], [14, 6, 13, 13]])
    assert qualifying(a).tolist() == [False, True, True]
    assert qualifying(b).tolist() == [True, False, True]
    assert settled_strain(a) == 1 and settled_strain(b) == 0 and settled_strain(a, b) == 2
    with pytest.raises(fdem.InvalidInputError, match="two meshes"):
        settled_strain(np.array([[1, 2, 3, 4]]))


def test_the_study_decides_from_band_records_and_says_why(tmp_path):
    """Five meshes of each deciding particle, written as a band pack: pieces of 4 mm
    (counted) and 1 mm (not) whose counts settle from 10 % on both: the page says so."""
    import json

    from studies.end_of_test import DECIDING, KEYS, write_study

    big, small = _disc_area(4e-3), _disc_area(1e-3)
    lines = []
    for particle in DECIDING:
        for mesh in range(1, 6):
            counts = [2 + mesh % 2, 5 + mesh, 9 + mesh % 3, 9 + mesh % 3]
            record = {"particle": particle, "speed": 0.1, "perturbation": mesh}
            for key, n in zip(KEYS, counts, strict=True):
                record[f"piece_areas_{key}"] = [big] * n + [small] * 7
            name = f"{particle.replace('/', '_')}@0.1~p{mesh}"
            lines.append(json.dumps({"name": name, "record": record}))
    (tmp_path / "band").mkdir()
    (tmp_path / "band" / "cases.jsonl").write_text("\n".join(lines) + "\n")
    (tmp_path / "cases.jsonl").write_text("")
    text = write_study(tmp_path, tmp_path / "out")
    assert "**End of test: 10 % platen strain.**" in text
    assert text.count("qualifies at 2 % no, 5 % no, 10 % yes") == 2
    assert (tmp_path / "out" / "fragments_strain.png").stat().st_size > 0
