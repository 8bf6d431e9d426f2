"""The pilot of the Table 2 criterion: its seeds, its stages and its report."""

import numpy as np
import pytest

import fdem
import shapes
from studies import fidelity, pilot
from studies.report import group_summaries

DISC = 2.5e6


def test_pilot_groups_are_table2_targets_with_seeds_of_their_own():
    for design, reading in fidelity.CANDIDATES:
        table2 = shapes.table2_groups(design, reading)
        ours = pilot.pilot_groups(design, reading)
        assert [(g.name, g.targets, g.design) for g in ours] == \
            [(g.name, g.targets, g.design) for g in table2]
        seeds = {g.seed for g in ours}
        assert len(seeds) == len(ours)
        assert not seeds & {g.seed for g in table2}
        sweep = pilot.pilot_sweep(design, reading)
        assert sweep.n == fidelity.PILOT_PARTICLES and sweep.design == design
        assert sweep.reading == reading and sweep.settings() == \
            shapes_settings(design, reading)


def shapes_settings(design, reading):
    from studies.sweep import table2_sweep

    return table2_sweep(design=design, reading=reading).settings()


def test_the_end_of_test_can_lift_a_candidate_by_at_most_its_three_statements():
    counts = {"a": 7, "b": 4, "c": 3}
    assert pilot.still_possible(counts) == ["a", "b"]
    assert pilot.still_possible({"a": 2, "b": 0}) == ["a", "b"]
    with pytest.raises(fdem.InvalidInputError):
        pilot.still_possible({})


def rows_of(means, n=6, spread=0.04, fragments=None, energy=None):
    """Synthetic sweep rows: each group's strengths at ``mean (1 +- spread)``."""
    rows = []
    offsets = np.linspace(-spread, spread, n)
    for group, mean in means.items():
        for i, o in enumerate(offsets):
            rows.append({
                "case_id": f"{group}/s0/{i:03d}", "group": group, "error": "",
                "crushing_strength": mean * (1 + o), "peak_is_fracture": True,
                "n_fragments": (fragments or {}).get(group, 3) + i % 2,
                "elastic_energy_at_peak": (energy or {}).get(group, 0.5) * (1 + o),
                "fractal_dimension_intact": 1.05 - 0.01 * mean * (1 + o) / 1e6,
                "fractal_dimension_broken": 1.15 - 0.01 * mean * (1 + o) / 1e6,
                "wall_time": 10.0, "steps": 1000})
    return rows


#: Strengths (Pa) that hold every first-peak statement against DISC, and their reverse.
FAITHFUL = {"EI=0.6": 2.5e6, "EI=0.75": 2.5e6, "EI=0.9": 2.5e6, "Rd=0.5": 2.8e6,
            "Rd=0.7": 3.3e6, "Rd=0.9": 3.7e6, "Rg=0.001": 2.2e6, "Rg=0.002": 1.8e6,
            "Rg=0.003": 1.4e6}
UNFAITHFUL = {"EI=0.6": 1.0e6, "EI=0.75": 1.5e6, "EI=0.9": 2.0e6, "Rd=0.5": 1.4e6,
              "Rd=0.7": 1.2e6, "Rd=0.9": 1.0e6, "Rg=0.001": 1.0e6, "Rg=0.002": 1.2e6,
              "Rg=0.003": 3.0e6}


def contours():
    """One outline whose spectrum is a power law (deviation 0 but for sampling)."""
    theta = np.linspace(0, 2 * np.pi, 512, endpoint=False)
    r = 1 + sum(0.3 * k**-2.0 * np.cos(k * theta + k) for k in range(2, 40))
    return [np.column_stack([r * np.cos(theta), r * np.sin(theta)])]


def test_the_report_counts_what_the_rows_hold_and_chooses_only_with_every_candidate():
    energy = {"Rg=0.001": 0.9, "Rg=0.003": 0.3}
    good = pilot.judge_candidate(rows_of(FAITHFUL, energy=energy), contours(), DISC)
    bad = pilot.judge_candidate(rows_of(UNFAITHFUL), contours(), DISC)
    held = {s["id"]: s["held"] for s in good["statements"]}
    assert all(held[k] is True for k in pilot.FIRST_PEAK), held
    assert good["first_peak"] == len(pilot.FIRST_PEAK)
    assert {s["id"]: s["held"] for s in bad["statements"]}["b1"] is False
    assert bad["first_peak"] == 0
    assert good["wall_time"] == 10.0 * 54 and good["steps"] == 54_000
    discs = DISC * np.array([0.98, 1.0, 1.02])
    two = {fidelity.CANDIDATES[0]: good, fidelity.CANDIDATES[1]: bad}
    text = pilot.markdown(two, discs)
    assert f"| first-peak statements held (of {len(pilot.FIRST_PEAK)}) | | 7 | 0 |" in text
    assert "no choice yet" in text
    # a candidate stopped part-way shows the groups it has not run as such
    part = pilot.judge_candidate([r for r in rows_of(FAITHFUL) if r["group"] != "Rg=0.003"],
                                 contours(), DISC)
    partial = pilot.markdown({fidelity.CANDIDATES[0]: good, fidelity.CANDIDATES[1]: part},
                             discs)
    row = next(line for line in partial.splitlines() if line.startswith("| Rg=0.003 |"))
    assert row.endswith("| not run |")
    assert "still make the default" not in text
    every = {c: (good if i == 2 else bad) for i, c in enumerate(fidelity.CANDIDATES)}
    text = pilot.markdown(every, discs)
    assert "Provisional choice" in text
    # the second stage may only lift the candidates that can still reach seven
    possible = text.split("still make the default")[1].split("\n")[0]
    assert pilot.candidate_name(fidelity.CANDIDATES[2]) in possible
    assert pilot.candidate_name(fidelity.CANDIDATES[1]) not in possible
    assert pilot.candidate_name(fidelity.CANDIDATES[2]) in text.split("Provisional choice")[1]
    # the group table holds each group's mean and interval beside the paper's
    row = next(line for line in text.splitlines() if line.startswith("| Rd=0.9 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "3.69"
    for candidate, cell in zip(fidelity.CANDIDATES, cells[2:], strict=True):
        rows = rows_of(FAITHFUL if candidate == fidelity.CANDIDATES[2] else UNFAITHFUL)
        s = next(s for s in group_summaries(rows) if s.name == "Rd=0.9")
        assert cell == (f"{s.mean * 1e-6:.2f} [{s.interval[0] * 1e-6:.2f}, "
                        f"{s.interval[1] * 1e-6:.2f}] (6/6)")
