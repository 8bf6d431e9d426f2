"""What the cohesive penalty costs: stiffness kept and stable time step, by mesh size.

``python -m studies penalty-report`` prints, for the 50 mm disc at 2, 1 and 0.5 mm, the
static stiffness the cohesive springs leave the particle (``Scene.stiffness_ratio``: the
compliance ratio under a uniform uniaxial boundary traction, intact over cohesive) and
the stable time step (``Scene.time_step``) with Table 1's penalty (kn = 9.5e12 Pa/m) and
with the mesh-objective penalty ``kn = alpha E / h``, beside the 1D estimate
``1 / (1 + E / (kn h))``.
"""

from __future__ import annotations

import argparse
import time

import fdem
import shapes


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies penalty-report", description=__doc__)
    p.add_argument("--sizes", type=float, nargs="+", default=[2e-3, 1e-3, 5e-4])
    p.add_argument("--alpha", type=float, nargs="+", default=[10.0, 50.0])
    p.add_argument("--radius", type=float, default=0.025)
    args = p.parse_args(argv)
    rock = fdem.SANDSTONE
    print(f"{'h (mm)':>7} {'penalty':>12} {'kn (Pa/m)':>10} {'1D est':>7} {'kept':>6} "
          f"{'dt limit (s)':>12} {'vs intact':>9} {'limited by':>10} {'solve (s)':>9}")
    for h in args.sizes:
        mesh = fdem.mesh_contour(shapes.disc(2.0 * args.radius), h)
        intact = fdem.compression_scene(mesh, mesh_size=h, cohesive=False,
                                        damping=fdem.Damping(ratio=0.0))
        for penalty in ["table", *args.alpha]:
            scene = fdem.compression_scene(mesh, mesh_size=h,
                                           cohesive_factor=None if penalty == "table"
                                           else penalty,
                                           damping=fdem.Damping(ratio=0.0))
            kn = scene.law.kn
            start = time.perf_counter()
            kept = scene.stiffness_ratio
            solve = time.perf_counter() - start
            estimate = 1.0 / (1.0 + rock.solid.E / (kn * h))
            step = scene.time_step
            label = "Table 1" if penalty == "table" else f"alpha {penalty:g}"
            print(f"{h * 1e3:>7.2g} {label:>12} {kn:>10.3g} {estimate:>7.3f} {kept:>6.3f} "
                  f"{step.limit:>12.4g} {step.limit / intact.time_step.limit:>9.3f} "
                  f"{step.limiting:>10} {solve:>9.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
