"""Crushing tests to the stop rule with fragment contact: fragments, interpenetration,
energy, the Brazilian disc between curved jaws and the disc between flat platens.

Measured (50 mm disc, SANDSTONE, 1 mm mesh, 0.1 m/s, default stop, frictionless platens
and jaws: the Brazilian arc correction is that of a radial, frictionless load, and the
flat-platen figures below were measured so; the package default friction is tested in
``test_disc_between_flat_platens_at_the_default_settings_overlaps_less_than_5_percent``):

- jaws: first major peak 227 kN/m at a contact half-angle of 3.4 degrees; splitting stress
  2F/(pi d) = 2.89 MPa = 0.58 tn0 (the arc correction changes it by 0.1 %). Damage starts
  at 194 kN/m and the first face fails at 223 kN/m, 2 mm inside the disc under the top
  jaw: the crack starts in the contact wedge, not at the centre, so the Brazilian formula
  is not met (0.8-1.3 tn0 would need a centre-initiated split; the effective mixed-mode
  law and the mesh-objective penalty alpha = 50 give 0.58 and 0.57 tn0). The disc then
  splits along the axis. With the Mohr-Coulomb onset shear strength ts0 + 0.6 <-tn>
  (``CohesiveLaw.shear_friction``) the contact zones hold: the first face fails 0.31 mm
  from the centre at 404 kN/m, the crack runs 4.0 degrees and 0.02 mm from the axis, and
  the arc-corrected splitting stress is 1.02 tn0 (``studies.verification.brazilian`` keeps the
  elastic-zone evidence: 8 mm zones give the same 1.02 tn0);
- flat platens: peak 150.6 kN/m, crushing strength 2.71 MPa; the first face fails at
  147 kN/m, 1.3 mm inside the disc above the bottom platen, while the disc is one piece,
  and it splits in two (0.61 and 0.39 of its area) at the stop.
"""

import dataclasses
import math

import naive
import numpy as np
import pytest

import fdem

H = 1e-3
RADIUS = 25e-3


def _disc(radius, n=1024):
    theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


def _deepest_overlaps(result):
    h = result.history
    return max(result.max_penetration, h["fragment_penetration"].max(),
               h["failed_overlap"].max())


@pytest.fixture(scope="module")
def broken_small_disc():
    """A 10 mm disc broken to 3 % strain between platens of friction 0.5: its fragments
    fly and touch (fragment contact and friction both at work)."""
    return fdem.crush(_disc(5e-3, 400), mesh_size=H, stop=fdem.Stop(strain=0.03),
                      platens=fdem.Platens(friction=0.5), loading=fdem.Loading(speed=0.1),
                      recording=fdem.Recording(outputs=("snapshots",), snapshot_strain=1e-3))


def test_fragments_at_any_sample_follow_from_the_failure_times(broken_small_disc):
    """The failure time of each element (recorded at its step) rebuilds the fragments at
    any sample: equal to those of the failed sets the snapshots stored, and to the counts
    the history recorded during the run."""
    result = broken_small_disc
    times = result.state["failure_time"]
    assert np.isnan(times[~result.failed]).all() and np.isfinite(times[result.failed]).all()
    for moment, failed in zip(result.state["snapshot_time"], result.state["snapshot_failed"],
                              strict=True):
        np.testing.assert_array_equal(times <= moment, failed)
    h = result.history
    split = int(np.argmax(h["n_pieces"] > 1))
    for sample in (0, split, split + 3, len(h["time"]) // 2, len(h["time"]) - 1):
        pieces = result.fragments_at(sample)
        assert pieces.n_fragments == h["n_fragments"][sample]
        assert pieces.n_pieces == h["n_pieces"][sample]
        assert pieces.mass_fractions[0] == pytest.approx(h["largest_fragment"][sample])
    assert h["n_fragments"][-1] == result.n_fragments >= 2
    # the crack that parted it: read at the first sample with two pieces of 0.1 or more
    parted = np.flatnonzero([result.fragments_at(i).mass_fractions[1:2].sum() >= 0.1
                             for i in range(len(h["time"]))])[0]
    crack = result.parting_crack()
    assert crack.found and crack.n_faces >= 2
    assert crack == fdem.post.measures.separating_crack(
        result.scene.mesh, times <= h["time"][parted], result.fragments_at(parted).labels)
    with pytest.raises(fdem.InvalidInputError, match="fraction"):
        result.parting_crack(0.6)


def test_breakage_measures_of_the_broken_disc_follow_its_history(broken_small_disc):
    """fdem.post.breakage on a run: the path's fragments are the history's, its energy the
    platen work over rho A, its surface only grows; sizes below three elements across
    (a 10 mm disc at 1 mm: t4 and finer) are NaN; the pieces' mass fractions sum to
    one."""
    from fdem.post import breakage

    result = broken_small_disc
    h, scene = result.history, result.scene
    mass = scene.solid.density * scene.area
    rows = breakage.breakage_path(result)
    assert [r.sample for r in rows] == sorted(r.sample for r in rows) and len(rows) >= 3
    for r in rows:
        assert r.n_fragments == h["n_fragments"][r.sample]
        assert r.specific_energy == pytest.approx(h["external_work"][r.sample] / mass,
                                                  rel=1e-12)
        assert math.isnan(r.t10)
    assert all(b.surface_ratio >= a.surface_ratio for a, b in zip(rows, rows[1:], strict=False))
    assert rows[-1].surface_ratio > 1.0
    end = breakage.measures_of(result)
    assert end["d0"] == pytest.approx(2 * 5e-3, rel=1e-3)
    assert end["mesh_floor"] == pytest.approx(3 * H)
    assert 0.0 <= end["t2"] <= 1.0 and math.isnan(end["t4"]) and math.isnan(end["t10"])
    assert end["specific_fracture_energy"] == end["platen_work_peak"] > 0
    assert end["platen_work_end"] > end["platen_work_peak"]
    assert end["fracture_end"] > 0 and end["loading_stiffness"] > 0
    new = breakage.new_surface(scene.mesh.cohesive_lengths, result.failed)
    assert end["new_surface"] == new and new > 0
    assert end["energy_per_new_surface"] == pytest.approx(end["fracture_end"] * mass / new)
    assert result.fragments.mass_fractions.sum() == pytest.approx(1.0, rel=1e-12)


def test_broken_disc_has_two_main_fragments_equal_to_a_flood_fill(broken_small_disc):
    result = broken_small_disc
    fragments = result.fragments
    assert (fragments.mass_fractions >= 0.1).sum() >= 2
    assert naive.same_partition(fragments.labels,
                                naive.flood_fill(result.scene.mesh, result.failed))


def test_broken_disc_energy_and_interpenetration(broken_small_disc):
    result = broken_small_disc
    h = result.history
    assert h["fragment_contact"].max() > 0, "fragment contact never acted"
    assert h["friction"][-1] > 0
    assert result.energy_balance_error < 0.02
    assert abs(h["fragment_created"][-1]) < 1e-3 * h["external_work"][-1]
    assert _deepest_overlaps(result) < 0.05 * H


def test_friction_between_fragments_dissipates_within_the_energy_balance():
    """The broken disc again with friction 0.5 between its fragments: the faces of its
    failed elements slide under compression, and that dissipation is a positive,
    growing term of an energy balance still closed within 2 %."""
    result = fdem.crush(_disc(5e-3, 400), mesh_size=H, stop=fdem.Stop(strain=0.03),
                        platens=fdem.Platens(friction=0.5), loading=fdem.Loading(speed=0.1),
                        contact=fdem.FragmentContact(friction=0.5))
    h = result.history
    assert result.energy_balance_error < 0.02
    assert np.all(np.diff(h["fragment_friction"]) >= 0)
    assert h["fragment_friction"][-1] > 0.01 * h["external_work"][-1]
    assert (result.fragments.mass_fractions >= 0.1).sum() >= 2
    assert _deepest_overlaps(result) < 0.05 * H


@pytest.fixture(scope="module")
def jaws():
    """The Brazilian disc to its first failed face, and on to a quarter of the peak: the
    default stop (half the peak) comes about 10 um of platen travel before the two halves
    part."""
    disc = _disc(RADIUS)
    first = fdem.crush(disc, mesh_size=H, stop=fdem.Stop(strain=0.02, first_failure=True),
                       platens=fdem.Platens(kind="jaws", friction=0.0),
                       loading=fdem.Loading(speed=0.1))
    return first, fdem.crush(disc, mesh_size=H, stop=fdem.Stop(strain=0.05, post_peak=0.25),
                             platens=fdem.Platens(kind="jaws", friction=0.0),
                             loading=fdem.Loading(speed=0.1))


def _failed_positions(result):
    """Reference midpoints of the failed faces."""
    return result.scene.mesh.cohesive_midpoints[result.failed]


def test_brazilian_disc_breaks_from_its_peak_within_the_energy_balance(jaws):
    """Past the peak the Table 1 disc between jaws cracks from the contact wedges. Which
    of two nearly equal paths the crack takes at 1 mm turns on round-off, so whether it
    has parted by a quarter of the peak is not a property of the model: this test held
    two parts of at least 0.1 on the machine of 553bd1f, and on another machine the same
    trajectories (bfa7d1a) end in 0.993 and 0.005; there, two round-offs of the contact
    kernel move the Mohr-Coulomb disc's parting crack from 5.2 degrees and 8.1 mm to
    16.4 degrees and 9.8 mm off the axis (``docs/validation/measurements.md``). What holds: a
    fracture peak, cracks growing past it, the energy balance, the overlap, the contact
    arc."""
    first, result = jaws
    assert result.peak.found and result.peak_is_fracture
    assert result.failed.sum() > first.failed.sum() > 0
    assert result.energy_balance_error < 0.02
    assert _deepest_overlaps(result) < 0.05 * H
    # contact half-angle at the peak, from the contact nodes (module notes for the stress):
    # Result.contact_half_angle is asin(b / R) of their mean half-width b
    i = result.peak.index
    h = result.history
    half = 0.5 * (h["contact_half_width_top"][i] + h["contact_half_width_bottom"][i])
    alpha = result.contact_half_angle
    assert alpha == pytest.approx(math.asin(half / RADIUS), rel=1e-3)
    assert 0 < math.degrees(alpha) < 10
    print(f"splitting stress {result.brazilian_strength / 1e6:.2f} MPa = "
          f"{result.brazilian_strength / fdem.SANDSTONE.cohesive.tn0:.2f} tn0 at alpha "
          f"{math.degrees(alpha):.1f} deg")


def test_brazilian_disc_first_fails_under_a_jaw(jaws):
    """Shear and tension in the contact wedge start the crack, before the centre reaches
    tn0: the first failed face lies within 0.2 R of a jaw, below the peak force."""
    first, result = jaws
    assert first.stop_reason == "first_failure"
    y = _failed_positions(first)[:, 1]
    assert np.all(np.abs(y) > 0.8 * RADIUS)
    force = 0.5 * (first.history["force_top"][-1] + first.history["force_bottom"][-1])
    assert force < result.peak_force
    assert first.n_fragments == 1


def test_brazilian_disc_with_jaw_friction_breaks_within_the_energy_balance():
    """A 10 mm disc between jaws of friction 0.3, broken to 3 % strain: the friction on the
    arcs dissipates, the platen forces carry its vertical part, and the energy balance
    (the top jaw's work against everything stored and dissipated) closes within 2 %."""
    result = fdem.crush(_disc(5e-3, 400), mesh_size=5e-4, stop=fdem.Stop(strain=0.03),
                        platens=fdem.Platens(kind="jaws", friction=0.3),
                        loading=fdem.Loading(speed=0.1))
    h = result.history
    assert result.failed.sum() > 0 and result.peak.found
    assert h["friction"][-1] > 1e-3 * h["external_work"][-1]
    assert np.all(np.diff(h["friction"]) >= 0)
    assert result.energy_balance_error < 0.02
    assert (result.fragments.mass_fractions >= 0.1).sum() >= 2


def test_brazilian_disc_with_mohr_coulomb_shear_strength_splits_from_the_centre_at_tn0():
    """The Brazilian validation with a shear strength that grows with compression
    (``shear_friction`` 0.6, an internal friction angle of 31 degrees, as sandstones have):
    the contact zones no longer fail in shear, the first face fails near the centre, the
    splitting stress (Brazilian formula corrected for the contact arc) is tn0 within
    0.8-1.3, and the disc parts in two (the crack read when it parts,
    :meth:`fdem.Result.parting_crack`, is printed: its path past the peak turns on
    round-off). Seed 003's law as written (no friction) splits from a jaw at 0.58 tn0."""
    disc = _disc(RADIUS)
    law = fdem.SANDSTONE_MOHR_COULOMB.cohesive
    assert law == dataclasses.replace(fdem.SANDSTONE.cohesive, shear_friction=0.6)
    options = dict(mesh_size=H, loading=fdem.Loading(speed=0.1),
                   platens=fdem.Platens(kind="jaws", friction=0.0),
                   material=fdem.SANDSTONE_MOHR_COULOMB)
    first = fdem.crush(disc, stop=fdem.Stop(strain=0.03, first_failure=True), **options)
    result = fdem.crush(disc, stop=fdem.Stop(strain=0.03, post_peak=0.25), **options)
    assert result.scene.law.shear_friction == 0.6
    middle = _failed_positions(first)
    assert np.all(np.hypot(*middle.T) < 0.15 * 2 * RADIUS)
    tn0 = law.tn0
    assert 0.8 * tn0 < result.splitting_strength < 1.3 * tn0
    assert result.splitting_strength < result.brazilian_strength
    assert 0 < math.degrees(result.contact_half_angle) < 10
    # read when the disc parts (by the stop its halves go on breaking under the jaws);
    # its path after the peak turns on round-off (test above), so it is reported, not held
    # to the axis: the split starts at the centre, asserted above before the peak
    crack = result.parting_crack()
    assert crack.found
    assert (result.fragments.mass_fractions >= 0.1).sum() >= 2
    assert result.energy_balance_error < 0.02
    assert _deepest_overlaps(result) < 0.05 * H
    print(f"splitting stress {result.splitting_strength / tn0:.3f} tn0, alpha "
          f"{math.degrees(result.contact_half_angle):.2f} deg, first failure "
          f"{1e3 * np.hypot(*middle.T).min():.2f} mm from the centre at "
          f"{0.5e-3 * (first.history['force_top'][-1] + first.history['force_bottom'][-1]):.1f}"
          f" kN/m, crack {crack.angle:.1f} deg {1e3 * crack.offset:.2f} mm, deepest overlap "
          f"{_deepest_overlaps(result) / H:.3f} h, energy error {result.energy_balance_error:.2e}")


@pytest.fixture(scope="module")
def flat():
    """The 50 mm disc between frictionless flat platens at 0.1 m/s, to the default stop."""
    return fdem.crush(_disc(RADIUS), mesh_size=H, platens=fdem.Platens(friction=0.0),
                      loading=fdem.Loading(speed=0.1))


def test_disc_between_flat_platens_fails_locally_then_splits(flat):
    """The seed 003 arrangement: the first face fails under a platen (the contact is
    narrower than an element) while the disc is whole; at the stop it is in two parts."""
    disc = _disc(RADIUS)
    first = fdem.crush(disc, mesh_size=H, stop=fdem.Stop(strain=0.02, first_failure=True),
                       platens=fdem.Platens(friction=0.0), loading=fdem.Loading(speed=0.1))
    y = _failed_positions(first)[:, 1]
    assert np.all(np.abs(y) > 0.8 * RADIUS)
    assert first.n_fragments == 1
    result = flat
    assert result.stop_reason == "post_peak"
    assert (result.fragments.mass_fractions >= 0.1).sum() == 2
    assert result.crushing_strength == pytest.approx(0.9 * result.peak_force / (2 * RADIUS),
                                                     rel=1e-3)
    assert result.energy_balance_error < 0.02


def test_disc_between_flat_platens_overlaps_less_than_5_percent_at_the_default_contact(flat):
    """With crack faces held by the platens, corners of the crushed zone over a platen are
    squeezed into their neighbours: the former contact (``fragment_penalty`` 1, no corner
    term) lets them sink past 5 % of h, the defaults (2 and 2, chosen over the crushing
    pilot, ``docs/validation/stability/crushing``) hold the deepest overlap of any kind below it,
    at the same peak, and the disc still splits in two."""
    assert (flat.scene.contact.face_factor, flat.scene.contact.corner_factor) == (
        fdem.scene.FACE_FACTOR, fdem.scene.CORNER_FACTOR) == (2.0, 2.0)
    soft = fdem.crush(_disc(RADIUS), mesh_size=H, platens=fdem.Platens(friction=0.0),
                      loading=fdem.Loading(speed=0.1),
                      contact=fdem.FragmentContact(face_factor=1.0, corner_factor=0.0))
    assert _deepest_overlaps(flat) < 0.05 * H
    assert _deepest_overlaps(flat) < 0.75 * _deepest_overlaps(soft)
    assert flat.peak_force == pytest.approx(soft.peak_force, rel=1e-3)
    assert (flat.fragments.mass_fractions >= 0.1).sum() == 2
    assert flat.energy_balance_error < 0.02
    print(f"deepest overlap {_deepest_overlaps(soft) / H:.3f} h (1, 0), "
          f"{_deepest_overlaps(flat) / H:.3f} h (defaults); steps {soft.steps}, "
          f"{flat.steps}")


def test_disc_between_flat_platens_at_the_default_settings_overlaps_less_than_5_percent():
    """At the package's defaults (0.03 m/s) the flat disc's deepest overlap of any kind
    stays below 5 % of h to the stop and the balance closes.
    At that stop, the force 20 % below its first major peak, it is one main piece (0.99 of
    its area) with chips under the platens; at 0.1 m/s it has split in two by then."""
    result = fdem.crush(_disc(RADIUS), mesh_size=H)
    assert result.scene.loading.speed == 0.03
    assert result.stop_reason == "post_peak"
    assert result.failed.any()
    assert _deepest_overlaps(result) < 0.05 * H
    assert result.energy_balance_error < 0.02
    print(f"deepest overlap {_deepest_overlaps(result) / H:.3f} h, {result.steps} steps")


def test_a_run_reports_its_time_by_part(broken_small_disc):
    """Result.timings splits the run's wall time (compilation left out) into the step
    driver, the contact search and the rest: positive parts that add up to it."""
    t = broken_small_disc.timings
    assert set(t) == {"steps", "contact_search", "other"}
    assert t["steps"] > 0 and t["contact_search"] > 0 and t["other"] >= 0
    assert sum(t.values()) == pytest.approx(broken_small_disc.wall_time, rel=1e-6)
