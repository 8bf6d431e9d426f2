"""Five reference runs and their digest: what a restructuring of the code must leave
unchanged, bit for bit.

``python -m studies reference-runs --write FILE`` runs them and writes their digest;
``--check FILE`` runs them and compares (exit 1 on a difference, naming the run and what
moved); ``--mesh`` regenerates the stored meshes (only for a new reference: a mesh is
gmsh's, and another gmsh version may move a node).

The runs, each on its stored mesh (:data:`MESHES`, 1 mm triangles) and otherwise the
package defaults (1 mm, friction 0.5, damping 0.1):

- ``fragment_friction``: a 15 mm disc past its peak to 6 % platen strain with friction
  between fragments (0.5): the fragment contact with its tangential term;
- ``affine_damping``: the crushing-phase reproduction particle at 15 mm with the damping
  measured against the platens' affine field (``Damping(reference="affine")``);
- ``effective_law``: a 15 mm disc under the effective-separation mixed-mode law;
- ``jaws``: a 15 mm disc between the jaws;
- ``disc50``: the 50 mm disc to 3 % platen strain.

The runs past the peak use the crushing family's adaptive loading (0.3 m/s on the elastic
approach, the default speed near the peak, 1 m/s after it), the others the default stop.

The digest of a run is the SHA-256 of its step count, every history column (by name),
the damage and failed flags of every cohesive element and the final node positions, as
bytes: any change of round-off changes it. Round-off also depends on the compilers and
the processor (numba, LLVM, numpy): a digest holds only on the environment it names.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

import fdem
import shapes
from shapes.polygon import scaled_to_diameter

from ..cases import COMMIT, ENVIRONMENT

#: The stored meshes of the runs (points and triangles per run).
MESHES = Path(__file__).parents[2] / "tests" / "data" / "reference_meshes.npz"
#: The reproduction particle of the crushing family (its contour, stored).
REPRODUCTION = Path(__file__).parents[2] / "tests" / "data" / "crushing_reproduction.npz"
MESH_SIZE = 1e-3
RUNS = ("fragment_friction", "affine_damping", "effective_law", "jaws", "disc50")


def _loading() -> fdem.AdaptiveLoading:
    return fdem.AdaptiveLoading(fast=0.3, onset=0.5, post_peak=1.0, settle=1)


def contours() -> dict:
    """The contour each run's mesh is made from (m)."""
    disc = shapes.disc(0.015, 512)
    with np.load(REPRODUCTION) as data:
        particle = np.asarray(data["contour"], dtype=float)
    particle = scaled_to_diameter(particle, 0.015)
    return {"fragment_friction": disc, "affine_damping": particle, "effective_law": disc,
            "jaws": disc, "disc50": shapes.disc(0.05, 1024)}


def write_meshes(path=MESHES) -> Path:
    """Mesh every run's contour at :data:`MESH_SIZE` and store the meshes in ``path``."""
    arrays = {}
    for name, contour in contours().items():
        mesh = fdem.mesh_contour(contour, MESH_SIZE)
        arrays[f"{name}/points"] = np.asarray(mesh.points)
        arrays[f"{name}/triangles"] = np.asarray(mesh.triangles)
    np.savez_compressed(path, **arrays)
    return Path(path)


def meshes(path=MESHES) -> dict:
    """The stored meshes, by run."""
    with np.load(path, allow_pickle=False) as data:
        return {name: fdem.TriMesh(data[f"{name}/points"], data[f"{name}/triangles"],
                                   size=MESH_SIZE) for name in RUNS}


def options(name: str) -> dict:
    """The keywords of :func:`fdem.compression_scene` of run ``name`` beside its mesh."""
    law = fdem.SANDSTONE
    effective = dataclasses.replace(
        law, cohesive=dataclasses.replace(law.cohesive, mixed_mode="effective"))
    return {
        "fragment_friction": dict(contact=fdem.FragmentContact(friction=0.5),
                                  loading=fdem.Loading(adaptive=_loading()),
                                  stop=fdem.Stop(strain=0.06)),
        "affine_damping": dict(damping=fdem.Damping(reference="affine")),
        "effective_law": dict(material=effective),
        "jaws": dict(platens=fdem.Platens(kind="jaws")),
        "disc50": dict(loading=fdem.Loading(adaptive=_loading()), stop=fdem.Stop(strain=0.03)),
    }[name]


def digest(result) -> str:
    """SHA-256 of a run's steps, history, damage, failed flags and final positions."""
    h = hashlib.sha256()
    h.update(np.int64(result.steps).tobytes())
    for key in sorted(result.history):
        h.update(key.encode())
        h.update(np.ascontiguousarray(result.history[key], dtype=np.float64).tobytes())
    for array in (result.damage, result.failed, result.state["final_positions"]):
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()


def run_all(names=RUNS, stream=sys.stderr) -> dict:
    """Run the reference runs; their digests, steps and peak forces by name."""
    stored = meshes()
    out = {}
    for name in names:
        start = time.perf_counter()
        scene = fdem.compression_scene(stored[name], mesh_size=MESH_SIZE, **options(name))
        result = fdem.run(scene)
        out[name] = {"digest": digest(result), "steps": int(result.steps),
                     "peak_force": float(result.peak_force),
                     "n_fragments": int(result.n_fragments),
                     "wall_time": float(result.wall_time)}
        print(f"{name}: {result.steps} steps, {time.perf_counter() - start:.1f} s, "
              f"{out[name]['digest'][:16]}", file=stream)
    return out


def compare(found: dict, expected: dict) -> list[str]:
    """The differences between two digests' runs, as text (empty: the same)."""
    lines = []
    for name in RUNS:
        a, b = expected.get("runs", {}).get(name), found.get("runs", {}).get(name)
        if a is None or b is None:
            lines.append(f"{name}: missing from {'the reference' if a is None else 'this run'}")
        elif a["digest"] != b["digest"]:
            lines.append(f"{name}: digest moved ({a['steps']} -> {b['steps']} steps, peak "
                         f"{a['peak_force']!r} -> {b['peak_force']!r} N/m, fragments "
                         f"{a['n_fragments']} -> {b['n_fragments']})")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies reference-runs", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", type=Path, metavar="FILE", help="write the digest")
    group.add_argument("--check", type=Path, metavar="FILE", help="compare with a digest")
    group.add_argument("--mesh", action="store_true", help="regenerate the stored meshes")
    args = p.parse_args(argv)
    if args.mesh:
        print(f"written {write_meshes()}")
        return 0
    if args.check is not None and not args.check.exists():
        p.exit(2, f"error: no digest at {args.check}\n")
    found = {"commit": COMMIT, "environment": ENVIRONMENT, "runs": run_all()}
    if args.write is not None:
        args.write.write_text(json.dumps(found, indent=1) + "\n")
        print(f"written {args.write}")
        return 0
    expected = json.loads(args.check.read_text())
    if expected.get("environment") != ENVIRONMENT:
        print(f"note: the digest was written on {expected.get('environment')}; this is "
              f"{ENVIRONMENT}: round-off may differ", file=sys.stderr)
    lines = compare(found, expected)
    print("\n".join(lines) if lines else
          f"all {len(RUNS)} runs bitwise equal to {args.check} ({expected.get('commit')})")
    return 1 if lines else 0


if __name__ == "__main__":
    raise SystemExit(main())
