"""Benchmark of meshing (gmsh) and cohesive insertion.

Default: the 50 mm disc at 1 mm and at 0.5 mm; prints the median wall time of meshing
plus insertion over several runs, the node / triangle / cohesive counts and the mesh
quality. With ``--table2``: meshes the 180 particles of Table 2 of seed 003 (nine
groups of 20 from :mod:`shapes`) at 1 mm and prints the distributions of area error and
smallest angle, and the shape indices of the meshed boundary beside the contour's.

Run: ``python -m studies bench-meshing [--runs 7] [--table2] [--per-group 20]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fdem
import shapes

DISC_DIAMETER = 0.05
DISC_SIZES = (1e-3, 5e-4)

def table2_contours(total: int) -> list[tuple[str, np.ndarray]]:
    """``total`` particles spread evenly over the Table 2 groups, as (group, contour)."""
    groups = shapes.TABLE2_GROUPS
    counts = [total // len(groups) + (i < total % len(groups)) for i in range(len(groups))]
    particles = []
    for group, count in zip(groups, counts, strict=True):
        if count == 0:
            continue
        library = shapes.generate_library(*group.targets, count, seed=group.seed)
        particles.extend((group.name, np.asarray(c)) for c in library.contours)
    return particles


def bench_disc(size: float, runs: int) -> None:
    contour = shapes.disc(DISC_DIAMETER, 2000)
    mesh_times, insert_times = [], []
    for _ in range(runs):
        start = time.perf_counter()
        mesh = fdem.mesh_contour(contour, size)
        meshed = time.perf_counter()
        cohesive = fdem.insert_cohesive(mesh)
        mesh_times.append(meshed - start)
        insert_times.append(time.perf_counter() - meshed)
    total = np.median(np.add(mesh_times, insert_times))
    quality = mesh.quality
    exact = np.pi * (0.5 * DISC_DIAMETER) ** 2
    print(f"50 mm disc at {size * 1e3:g} mm ({runs} runs, median):")
    print(
        f"  wall time {total:.3f} s = mesh {np.median(mesh_times):.3f} s "
        f"+ insertion {np.median(insert_times) * 1e3:.1f} ms"
    )
    print(
        f"  {quality.n_nodes} nodes, {quality.n_triangles} triangles, "
        f"{quality.n_boundary_edges} boundary edges; cohesive: {cohesive.n_nodes} nodes, "
        f"{cohesive.n_cohesive} cohesive elements"
    )
    print(
        f"  min angle {quality.min_angle:.1f} deg, worst aspect ratio "
        f"{quality.worst_aspect_ratio:.3f}, edge length mean {quality.edge_length_mean * 1e3:.3f}"
        f" mm (min {quality.edge_length_min * 1e3:.3f}, max {quality.edge_length_max * 1e3:.3f},"
        f" std {quality.edge_length_std * 1e3:.3f})"
    )
    print(
        f"  area error vs pi r^2 {mesh.area / exact - 1:+.2e}, vs contour "
        f"{mesh.area / fdem.polygon_area(contour) - 1:+.2e}"
    )


def _distribution(values: np.ndarray) -> str:
    q = np.percentile(values, [0, 5, 50, 95, 100])
    return " / ".join(f"{v:.3g}" for v in q)


def bench_table2(per_group: int) -> None:
    groups = shapes.TABLE2_GROUPS
    start = time.perf_counter()
    particles = table2_contours(per_group * len(groups))
    print(f"Table 2: {len(particles)} particles generated in {time.perf_counter() - start:.1f} s")
    rows = []
    for name, contour in particles:
        start = time.perf_counter()
        mesh = fdem.mesh_contour(contour, 1e-3)
        cohesive = fdem.insert_cohesive(mesh)
        elapsed = time.perf_counter() - start
        plain = fdem.mesh_contour(contour, 1e-3, preserve_area=False)
        area = fdem.polygon_area(fdem.normalized_contour(contour))
        boundary = mesh.points[mesh.boundary_loops[0]]
        rows.append(
            {
                "group": name,
                "time": elapsed,
                "area_error": mesh.area / area - 1.0,
                "area_error_plain": plain.area / area - 1.0,
                "min_angle": mesh.quality.min_angle,
                "aspect": mesh.quality.worst_aspect_ratio,
                "triangles": mesh.n_triangles,
                "cohesive": cohesive.n_cohesive,
                "contour": np.asarray(shapes.measure(contour).as_array()),
                "mesh": np.asarray(shapes.measure(boundary).as_array()),
            }
        )

    def column(key, subset=rows):
        return np.array([row[key] for row in subset])

    print("distributions over all particles: min / 5 % / median / 95 % / max")
    print(f"  mesh + insertion time (s)   {_distribution(column('time'))}")
    print(f"  triangles                   {_distribution(column('triangles'))}")
    print(f"  area error (area offset)    {_distribution(column('area_error'))}")
    print(f"  area error (no offset)      {_distribution(column('area_error_plain'))}")
    print(f"  smallest angle (deg)        {_distribution(column('min_angle'))}")
    print(f"  worst aspect ratio          {_distribution(column('aspect'))}")
    print()
    print("shape indices, group means: contour -> meshed boundary (max relative difference)")
    print(f"  {'group':<9} {'EI':>24} {'Rd':>24} {'Rg':>28}")
    for group in groups:
        subset = [row for row in rows if row["group"] == group.name]
        contour = column("contour", subset)
        meshed = column("mesh", subset)
        relative = np.abs(meshed / contour - 1.0).max(axis=0)
        cells = [
            f"{contour[:, k].mean():.4f} -> {meshed[:, k].mean():.4f} ({relative[k]:.1%})"
            for k in range(3)
        ]
        print(f"  {group.name:<9} {cells[0]:>24} {cells[1]:>24} {cells[2]:>28}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies bench-meshing",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="repetitions per disc size")
    parser.add_argument("--table2", action="store_true", help="mesh the Table 2 particles")
    parser.add_argument("--per-group", type=int, default=20, help="Table 2 particles per group")
    args = parser.parse_args(argv)
    for size in DISC_SIZES:
        bench_disc(size, args.runs)
    if args.table2:
        print()
        bench_table2(args.per_group)


if __name__ == "__main__":
    main()
