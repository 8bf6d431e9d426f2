"""What each roughness reading makes of Table 2's targets:
``python -m studies roughness-readings [--out docs/validation/table2] [-n 5]``.

For every reading of eq 14's outline r' (:data:`shapes.ROUGHNESS_READINGS`) and every
Table 2 target, a library of ``n`` particles (the group's seed, 50 mm, eq 25's
tolerance 0.05) and, per particle, averaged over the library (the extreme for the
valley and the tip):

- the RMS of the roughness band (polar harmonics n >= 16 of the radial signal about the
  area centroid, 1024 angles), in mm, and the mean radius it is taken on;
- the deepest valley: the largest depth of the outline below its n <= 15 outline, mm;
- the sharpest tip: the smallest radius of curvature at a convex vertex of the contour
  (circumscribed circle of three consecutive vertices of the 2048-point polygon), mm;
- F_16 / F_15 of the amplitude spectrum the particle was built from (eqs 19-20: a jump
  at n = 16 where it is far from 1);
- the library's acceptance rate (accepted over contours measured);
- what a 1 mm mesh keeps: the band RMS and the Rg under the reading of the mesh's
  boundary polygon over the contour's.

Writes ``roughness_readings.md`` and ``roughness_readings.csv``; figures of the band are
in the Table 2 gallery, not here.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

import fdem
import shapes
from shapes.indices import RD_HARMONICS, radial_signal

MESH_SIZE = 1e-3


def band(contour: np.ndarray) -> tuple[float, float, float]:
    """(RMS of the n >= 16 band, deepest valley below the n <= 15 outline, mean radius),
    in the contour's unit."""
    signal = radial_signal(np.asarray(contour, dtype=float))
    r = signal.r
    k = np.fft.fftfreq(r.size, d=1.0 / r.size)
    spec = np.fft.fft(r)
    spec[np.abs(k) > RD_HARMONICS] = 0.0
    smooth = np.fft.ifft(spec).real
    rough = r - smooth
    return float(np.sqrt(np.mean(rough**2))), float(max(0.0, (-rough).max())), float(r.mean())


def sharpest_tip(contour: np.ndarray) -> float:
    """Smallest radius of curvature at a convex vertex of a counter-clockwise polygon."""
    p = np.asarray(contour, dtype=float)
    a, b = np.roll(p, 1, axis=0) - p, np.roll(p, -1, axis=0) - p
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    chord = np.linalg.norm(a - b, axis=1)
    # circumradius |a| |b| |a - b| / (2 |a x b|); convex at a vertex of a ccw polygon
    # where the turn (b x a, the next edge against the previous) is positive
    radius = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * chord / (
        2.0 * np.maximum(np.abs(cross), 1e-300))
    convex = cross < 0.0
    return float(radius[convex].min()) if convex.any() else math.inf


def row(group, reading: str, n: int) -> dict:
    start = time.perf_counter()
    lib = shapes.generate_library(group.EI, group.Rd, group.Rg, n, seed=group.seed,
                                  reading=reading)
    generated = time.perf_counter() - start
    rms, valley, tip, jump, kept_rms, kept_rg, radius = [], [], [], [], [], [], []
    for contour, controls in zip(lib.contours, lib.controls, strict=True):
        s, v, r = band(contour)
        rms.append(s)
        valley.append(v)
        radius.append(r)
        tip.append(sharpest_tip(contour))
        f = shapes.amplitudes_from_controls(*controls, lib.parameters["n_harmonics"],
                                            lib.parameters["tail"])
        jump.append(f[16] / f[15] if f[15] > 0 else math.inf)
        mesh = fdem.mesh_contour(contour, MESH_SIZE)
        boundary = mesh.points[mesh.boundary_loops[0]]
        kept_rms.append(band(boundary)[0] / s)
        kept_rg.append(shapes.measure(boundary, reading=reading).Rg
                       / shapes.measure(contour, reading=reading).Rg)
    return {
        "group": group.name, "reading": reading, "EI": group.EI, "Rd": group.Rd,
        "Rg": group.Rg, "particles": len(lib),
        "measured_Rg": float(lib.measured[:, 2].mean()),
        "max_relative_error": float(lib.relative_errors.max()),
        "F16_over_Rg": float(np.mean(lib.controls[:, 2]) / group.Rg),
        "band_rms_mm": 1e3 * float(np.mean(rms)), "mean_radius_mm": 1e3 * float(np.mean(radius)),
        "deepest_valley_mm": 1e3 * float(np.max(valley)),
        "sharpest_tip_mm": 1e3 * float(np.min(tip)),
        "F16_over_F15": float(np.mean(jump)),
        "acceptance_rate": lib.overall_acceptance_rate,
        "mesh_keeps_band_rms": float(np.mean(kept_rms)),
        "mesh_keeps_Rg": float(np.mean(kept_rg)),
        "generation_s": generated,
    }


def markdown(rows: list[dict], n: int, machine: str, commit: str) -> str:
    lines = ["# Roughness readings and Table 2's targets", ""]
    if machine or commit:
        lines += [f"Measured on {machine} at commit {commit}.", ""]
    lines += [
        f"Written by `python -m studies roughness-readings` ({n} particles per target, the "
        "group's seed, 50 mm area-equivalent diameter, tolerance 0.05). Band: polar "
        "harmonics n >= 16 of the radial signal about the area centroid. Valley: deepest "
        "point below the n <= 15 outline (largest over the particles); tip: the smallest "
        "radius of curvature at a convex vertex (smallest over the particles); F16/F15 of "
        f"the spectrum built; a {MESH_SIZE * 1e3:g} mm mesh keeps: band RMS and Rg (under "
        "the reading) of the mesh boundary over the contour's. The other columns are "
        "means over the particles.", "",
        "| reading | group | Rg measured | largest eq 25 error | F16 / Rg | band RMS (mm) | "
        "deepest valley (mm) | sharpest tip (mm) | F16 / F15 | acceptance | 1 mm mesh keeps "
        "(band RMS) | (Rg) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['reading']} | {r['group']} | {r['measured_Rg']:.5f} | "
            f"{r['max_relative_error']:.3f} | {r['F16_over_Rg']:.1f} | {r['band_rms_mm']:.3f} | "
            f"{r['deepest_valley_mm']:.3f} | {r['sharpest_tip_mm']:.3f} | "
            f"{r['F16_over_F15']:.2f} | {r['acceptance_rate']:.2f} | "
            f"{r['mesh_keeps_band_rms']:.2f} | {r['mesh_keeps_Rg']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies roughness-readings",
                                description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=Path("docs/validation/table2"))
    p.add_argument("-n", type=int, default=5, help="particles per target (default 5)")
    p.add_argument("--machine", default="")
    p.add_argument("--commit", default="")
    args = p.parse_args(argv)
    rows = [row(g, reading, args.n) for reading in shapes.ROUGHNESS_READINGS
            for g in shapes.TABLE2_GROUPS]
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "roughness_readings.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    page = args.out / "roughness_readings.md"
    page.write_text(markdown(rows, args.n, args.machine, args.commit))
    print(page.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
