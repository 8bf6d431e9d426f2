"""Where the Brazilian disc splits, and why: the contact zones against the centre.

``python -m studies brazilian`` crushes the 50 mm disc between the ISRM jaws (Table 1
sandstone, 0.1 m/s) with the cohesive elements within ``r`` of the two contact points
kept elastic (``elastic_zone=r``; r = 0 is the plain test) and prints, per ``r``: the
first major peak, the splitting stress (the Brazilian formula corrected for the contact
arc) over tn0, the contact half-angle, where the first face failed (distance from the
centre), the separating crack's angle to the loading axis and offset from the centre,
the energy balance error and the wall time. Each ``r`` is two runs: one to the first
failed face, one to the post-peak stop at 25 % of the peak (the default 50 % can stop
before the two halves separate). ``--shear-friction mu`` repeats the rows with the
Mohr-Coulomb onset shear strength ``ts0 + mu <-tn>`` (``CohesiveLaw.shear_friction``).
Figures, no assertions.

The seed 003 law's shear strength ts0 does not grow with compression; under the jaws
the Hertz shear reaches ts0 far below the splitting load, so with r = 0 the contact zone
cracks first and the split starts there, at about 0.58 tn0. The splitting stress as the
zone grows shows how much of the load that costs, and from which ``r`` on the split
starts at the centre, where the Brazilian formula assumes it. With a shear strength
that grows with compression, as a rock's does, the plain test (r = 0) needs no elastic
zone.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np

import fdem

from ..bench.solver import disc


def centre_face_onset(mesh, centre, law, reach: float) -> tuple[float, float]:
    """The splitting stress at which the first face within ``reach`` of the centre starts
    to damage, and that face's angle to the loading axis (degrees).

    At the centre the point loads give ``sigma_xx = sigma``, ``sigma_yy = -3 sigma``
    (``sigma = 2 F / (pi d)``). A face at ``theta`` to the axis carries
    ``tn = a sigma``, ``ts = b sigma`` with ``a = cos^2 - 3 sin^2``, ``b = 4 sin cos``;
    the QUADS onset (eq 3) gives ``sigma = (a^2 / tn0^2 + b^2 / ts0^2)^(-1/2)`` for
    ``a >= 0``, and with the Mohr-Coulomb strength ``ts0 / (b + mu a)`` for a compressed
    face. A crack has to run along faces, so on a mesh without a face along the axis
    the split needs more than tn0.
    """
    middle = mesh.cohesive_midpoints - centre
    near = np.hypot(*middle.T) < reach
    tangent = mesh.cohesive_tangents[near]
    c, s = np.abs(tangent[:, 1]), np.abs(tangent[:, 0])
    a, b = c * c - 3.0 * s * s, 4.0 * s * c
    opening = 1.0 / np.hypot(a / law.tn0, b / law.ts0)
    # a compressed face whose friction outgrows its shear never starts
    frictional = b + law.shear_friction * a
    closed = np.divide(law.ts0, frictional, out=np.full_like(frictional, np.inf),
                       where=frictional > 0)
    sigma = np.where(a >= 0, opening, closed)
    best = int(np.argmin(sigma))
    return float(sigma[best]), float(np.degrees(np.arctan2(s[best], c[best])))


def measure(radius: float, mesh_size: float, zone: float, speed: float,
            shear_friction: float = 0.0, sides: int = 1024) -> dict:
    """The figures of one elastic-zone radius and Mohr-Coulomb coefficient (two runs)."""
    law = dataclasses.replace(fdem.SANDSTONE.cohesive, shear_friction=shear_friction)
    # frictionless jaws: the contact-arc correction of the splitting stress (Hondros) is
    # that of a radial, frictionless load
    options = dict(mesh_size=mesh_size, loading=fdem.Loading(speed=speed),
                   platens=fdem.Platens(kind="jaws", friction=0.0), elastic_zone=zone,
                   material=fdem.SANDSTONE.with_cohesive(law))
    contour = disc(radius, sides)
    start = time.perf_counter()
    first = fdem.crush(contour, stop=fdem.Stop(strain=0.03, first_failure=True), **options)
    result = fdem.crush(contour, stop=fdem.Stop(strain=0.03, post_peak=0.25), **options)
    middle = first.scene.mesh.cohesive_midpoints[first.failed]
    centre = np.array([first.scene.x_centre, 0.5 * (first.scene.y_bottom + first.scene.y_top)])
    crack = result.separating_crack
    # faces within 0.1 d, where the centre's stresses hold to a few per cent
    onset, angle = centre_face_onset(first.scene.mesh, centre, law, 0.1 * 2 * radius)
    return {
        "sides": sides,
        "mesh_mm": 1e3 * mesh_size,
        "shear_friction": shear_friction,
        "zone_mm": 1e3 * zone,
        "locked": int(first.scene.unbreakable.sum()),
        "peak_kN_per_m": 1e-3 * result.peak_force,
        "splitting_over_tn0": result.splitting_strength / fdem.SANDSTONE.cohesive.tn0,
        "alpha_deg": math.degrees(result.contact_half_angle),
        "first_failure_from_centre_mm": 1e3 * float(np.hypot(*(middle - centre).T).min()),
        "first_failure_kN_per_m": 1e-3 * 0.5 * (first.history["force_top"][-1]
                                                + first.history["force_bottom"][-1]),
        "crack_angle_deg": crack.angle if crack.found else float("nan"),
        "crack_offset_mm": 1e3 * crack.offset if crack.found else float("nan"),
        "centre_face_onset_over_tn0": onset / law.tn0,
        "centre_face_deg": angle,
        "parts": int((result.fragments.mass_fractions >= 0.1).sum()),
        "energy_error": result.energy_balance_error,
        "wall_s": time.perf_counter() - start,
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies brazilian", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--zones", type=float, nargs="+", default=[0.0, 3e-3, 5e-3, 8e-3],
                        help="elastic-zone radii, m")
    parser.add_argument("--mesh-size", type=float, default=1e-3)
    parser.add_argument("--radius", type=float, default=0.025)
    parser.add_argument("--speed", type=float, default=0.1)
    parser.add_argument("--sides", type=int, default=1024, help="sides of the disc polygon")
    parser.add_argument("--shear-friction", type=float, nargs="+", default=[0.0],
                        help="Mohr-Coulomb coefficients tan(phi) of the onset shear strength")
    args = parser.parse_args(argv)
    print(f"50 mm disc between ISRM jaws, mesh {1e3 * args.mesh_size:g} mm, "
          f"{args.speed:g} m/s, Table 1 sandstone (tn0 5 MPa, ts0 18 MPa)")
    header = None
    for mu in args.shear_friction:
        for zone in args.zones:
            row = measure(args.radius, args.mesh_size, zone, args.speed, mu, args.sides)
            if header is None:
                header = list(row)
                print(" | ".join(header))
            print(" | ".join(f"{value:.3g}" if isinstance(value, float) else str(value)
                             for value in row.values()), flush=True)


if __name__ == "__main__":
    main()
