"""Benchmark of the explicit solver: numba step cost, threads, numpy baseline, compile, runs.

On the 50 mm disc (4000-vertex contour) built with
``fdem.compression_scene(disc, mesh_size=h, damping=Damping(ratio=0.1),
loading=Loading(speed=0.1), stop=Stop(strain=0.01))``,
for each mesh size ``h`` this prints

- the node, triangle and cohesive counts and the time step;
- the cost of the numba step driver :func:`fdem.kernels.step.advance` in ns per
  element (triangle or cohesive element) per time step, single-threaded
  (``numba.set_num_threads(1)``) and on all ``numba.config.NUMBA_NUM_THREADS`` threads:
  best of ``--repeats`` warm runs from a fresh state, timed with ``time.perf_counter``;
- whether the 1-thread and the all-thread states after those steps are bitwise identical
  (the parallel assembly is meant to be race-free and thread-count independent);
- the same for the vectorised numpy twin of the step
  (:mod:`studies.verification.numpy_step`), with the ratio numba / numpy of the costs and
  the largest position difference from numba after the same steps;

then the numba compile time (first call in a fresh process with ``NUMBA_CACHE_DIR`` at an
empty temporary directory) and the cached load (a fresh process with the normal cache),
and the package's default test (``fdem.compression_scene(disc, mesh_size=h)``: its
default platen speed, damping and stop rule; in a fresh process each, for clean memory
figures): steps and wall time to the first major peak and to the stop, the peak,
tracemalloc peaks of the Python-side allocations and the process's peak resident set
(``ru_maxrss``). A numpy / numba agreement check on a small cohesive disc (50 steps, and
2000 steps beyond its first failure; with ``--full`` also for either damping
reference, the "effective" mixed-mode law and an undamped start at rest) comes first.

Timings share the machine with whatever else runs: the load average is printed beside them
(a busy machine hurts the multi-threaded figures most: every step has several parallel
regions, each ending in a barrier: with another process busy on one of two cores, the
OpenMP layer's 2-thread steps can be tens of times slower than 1 thread).

Run: ``python -m studies bench [--sizes 2e-3 1e-3 5e-4] [--steps 2000] [--full]``;
``--quick`` is a tiny run (a coarse mesh, few steps, no compile from scratch) for tests.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

import fdem
import shapes
from fdem.kernels.step import advance
from fdem.scene import from_flat_options
from fdem.solver import State

from ..verification.numpy_step import GATHERS, numpy_advance

DISC_RADIUS = 0.025
DISC_VERTICES = 4000
SIZES = (2e-3, 1e-3, 5e-4)
#: Mesh sizes of the default-test runs (and with ``--full`` also 0.5 mm).
FAILURE_SIZES = (2e-3, 1e-3)
FULL_FAILURE_SIZES = (2e-3, 1e-3, 5e-4)
REFERENCE_SIZE = 1e-3
#: The arrays a step mutates, compared between runs.
STATE_ARRAYS = ("x", "v", "a", "state", "clock", "friction_state", "friction_work",
                "damping_work", "damping_force", "reference", "buffer")


def disc(radius: float = DISC_RADIUS, n: int = DISC_VERTICES) -> np.ndarray:
    """The disc contour of the benchmark (:func:`shapes.disc` of diameter ``2 radius``)."""
    return shapes.disc(2.0 * radius, n)


def table_scene(size: float, contour: np.ndarray | None = None) -> fdem.Scene:
    contour = disc() if contour is None else contour
    return fdem.compression_scene(contour, mesh_size=size,
                                  stop=fdem.Stop(strain=0.01, first_failure=False),
                                  loading=fdem.Loading(speed=0.1), damping=fdem.Damping(ratio=0.1))


def scaled_steps(steps_at_reference: int, size: float, minimum: int = 10) -> int:
    """Steps at ``size`` for the work of ``steps_at_reference`` steps at 1 mm (h^2 scaling)."""
    return max(minimum, round(steps_at_reference * (size / REFERENCE_SIZE) ** 2))


def _load() -> str:
    try:
        return "load {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:
        return "load n/a"


def _identical(s1: State, s2: State) -> bool:
    return all(np.array_equal(getattr(s1, name), getattr(s2, name)) for name in STATE_ARRAYS)


def _differences(reference: State, other: State, start: np.ndarray) -> dict[str, float]:
    """Largest differences of ``other`` from ``reference``, relative to scales of the motion."""
    dx = float(np.abs(other.x - reference.x).max())
    dv = float(np.abs(other.v - reference.v).max())
    return {
        "x": dx / float(np.abs(reference.x).max()),
        "u": dx / max(float(np.abs(reference.x - start).max()), 1e-300),
        "v": dv / max(float(np.abs(reference.v).max()), 1e-300),
        "bitwise": _identical(reference, other),
    }


def time_numba(scene: fdem.Scene, n_steps: int, threads: int, repeats: int):
    """Best wall time of ``n_steps`` numba steps from a fresh state, and that state."""
    numba.set_num_threads(threads)
    dt = scene.time_step.dt
    best = math.inf
    try:
        for _ in range(repeats):
            state = State(scene)
            start = time.perf_counter()
            state.advance(scene, n_steps, dt, False)
            best = min(best, time.perf_counter() - start)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return best, state


def time_numpy(scene: fdem.Scene, n_steps: int, repeats: int, gather: str = "csr"):
    """Best wall time of ``n_steps`` numpy steps from a fresh state, and that state."""
    dt = scene.time_step.dt
    best = math.inf
    for _ in range(repeats):
        state = State(scene)
        start = time.perf_counter()
        numpy_advance(state, scene, n_steps, dt, gather=gather)
        best = min(best, time.perf_counter() - start)
    return best, state


def warm_up(scene: fdem.Scene) -> float:
    """Compile (or load from the cache) the numba drivers; return the time it took."""
    start = time.perf_counter()
    state = State(scene)
    state.advance(scene, 1, scene.time_step.dt, False)
    state.energies(scene)
    numpy_advance(State(scene), scene, 1, scene.time_step.dt)
    return time.perf_counter() - start


# --- agreement of the numpy step with numba ---------------------------------------------

def agreement_variants(full: bool) -> list[tuple[str, dict]]:
    """Scene options of the agreement check past the first failure."""
    variants = [("friction 0.5", {"friction": 0.5})]
    if full:
        law = fdem.SANDSTONE.cohesive
        variants += [
            ("affine damping reference", {"damping_reference": "affine"}),
            ("mean damping reference", {"damping_reference": "mean"}),
            ("effective mixed-mode law", {"material": fdem.SANDSTONE.with_cohesive(
                dataclasses.replace(law, mixed_mode="effective"))}),
            ("no damping, at rest", {"damping": 0.0, "initial_velocity": "rest"}),
        ]
    return variants


def check_agreement(steps: int = 50, past_failure: int | None = 2000,
                    variants: list[tuple[str, dict]] | None = None) -> None:
    """numpy vs numba on a 2 mm cohesive disc at 0.25 mm (damping 0.1, friction 0.5)."""
    mesh = fdem.mesh_contour(disc(1e-3, 400), 0.25e-3)
    scene = fdem.compression_scene(mesh, mesh_size=0.25e-3, platens=fdem.Platens(friction=0.5),
                                   damping=fdem.Damping(ratio=0.1))
    dt = scene.time_step.dt
    print(f"numpy step vs numba advance: 2 mm cohesive disc at 0.25 mm, damping 0.1, "
          f"friction 0.5 ({scene.n_triangles} triangles, {scene.n_cohesive} cohesive, "
          f"dt {dt:.3g} s)")
    print("  max|dx| relative to max|x| and to max|x - x0| (displacement), max|dv| / max|v|")
    reference = State(scene)
    reference.advance(scene, steps, dt, False)
    for gather in GATHERS:
        state = State(scene)
        numpy_advance(state, scene, steps, dt, gather=gather)
        d = _differences(reference, state, scene.points)
        print(f"  {steps} steps, gather {gather:<6}: x {d['x']:.1e}, displacement "
              f"{d['u']:.1e}, v {d['v']:.1e}; all state arrays bitwise identical: "
              f"{_yes(d['bitwise'])}")
    if past_failure is None:
        return
    for label, options in variants or agreement_variants(False):
        scene = fdem.compression_scene(
            mesh, mesh_size=0.25e-3, **from_flat_options({"damping": 0.1, **options}))
        dt = scene.time_step.dt
        status, first = State(scene).advance(scene, 200_000, dt, True)
        if status != 1:
            print(f"  {label}: no failure within 200000 steps, no check past failure")
            continue
        n = first + past_failure
        reference = State(scene)
        reference.advance(scene, n, dt, False)
        state = State(scene)
        start_time = time.perf_counter()
        numpy_advance(state, scene, n, dt)
        elapsed = time.perf_counter() - start_time
        d = _differences(reference, state, scene.points)
        failed = [int((s.state[:, 10] != 0).sum()) for s in (reference, state)]
        print(f"  {label}: {n} steps (first failure at step {first}, then {past_failure} "
              f"more; numpy {elapsed:.1f} s): x {d['x']:.1e}, displacement {d['u']:.1e}, "
              f"v {d['v']:.1e}; failed elements numba {failed[0]} / numpy {failed[1]}; "
              f"bitwise identical: {_yes(d['bitwise'])}")


def _yes(flag: bool) -> str:
    return "yes" if flag else "NO"


# --- step cost per mesh size -------------------------------------------------------------

def bench_size(size: float, steps_at_reference: int, numpy_steps_at_reference: int,
               repeats: int, numpy_repeats: int) -> dict:
    contour = disc()
    start = time.perf_counter()
    scene = table_scene(size, contour)
    step = scene.time_step
    build = time.perf_counter() - start
    elements = scene.n_triangles + scene.n_cohesive
    n_steps = scaled_steps(steps_at_reference, size)
    n_numpy = scaled_steps(numpy_steps_at_reference, size, minimum=5)
    threads = numba.config.NUMBA_NUM_THREADS
    print(f"50 mm disc at {size * 1e3:g} mm: {scene.n_nodes} nodes, {scene.n_triangles} "
          f"triangles, {scene.n_cohesive} cohesive elements, {len(scene.contact_nodes)} "
          f"contact nodes; dt {step.dt:.3g} s ({step.limiting} limited); scene built in "
          f"{build:.2f} s; {_load()}")
    serial, serial_state = time_numba(scene, n_steps, 1, repeats)
    parallel, parallel_state = time_numba(scene, n_steps, threads, repeats)
    race_free = _identical(serial_state, parallel_state)
    ns = 1e9 / (n_steps * elements)
    print(f"  numba, {n_steps} steps, best of {repeats}: 1 thread {serial:.3f} s = "
          f"{serial * ns:.1f} ns/element-step; {threads} threads {parallel:.3f} s = "
          f"{parallel * ns:.1f} ns/element-step (x{serial / parallel:.2f})")
    print(f"  1 thread and {threads} threads, state after {n_steps} steps bitwise identical: "
          f"{_yes(race_free)}")
    if parallel > 3.0 * serial:
        print(f"  WARNING: {threads} threads are {parallel / serial:.0f} times slower than 1: "
              "another process is probably busy on these cores (oversubscribed barriers)")
    numpy_time, numpy_state = time_numpy(scene, n_numpy, numpy_repeats)
    reference = State(scene)
    reference.advance(scene, n_numpy, step.dt, False)
    d = _differences(reference, numpy_state, scene.points)
    ns_numpy = 1e9 / (n_numpy * elements)
    row = {
        "size": size, "nodes": scene.n_nodes, "triangles": scene.n_triangles,
        "cohesive": scene.n_cohesive, "dt": step.dt, "steps": n_steps,
        "serial": serial * ns, "parallel": parallel * ns, "numpy": numpy_time * ns_numpy,
        "race_free": race_free, "numpy_u": d["u"], "numpy_bitwise": d["bitwise"],
        "threads": threads,
    }
    print(f"  numpy, {n_numpy} steps, best of {numpy_repeats}: {numpy_time:.3f} s = "
          f"{row['numpy']:.1f} ns/element-step; numba/numpy {row['serial'] / row['numpy']:.3f}"
          f" (1 thread), {row['parallel'] / row['numpy']:.3f} ({threads} threads); vs numba "
          f"after {n_numpy} steps max|dx| / max|x - x0| {d['u']:.1e} "
          f"(bitwise identical: {_yes(d['bitwise'])})")
    return row


def print_step_table(rows: list[dict]) -> None:
    threads = rows[0]["threads"] if rows else numba.config.NUMBA_NUM_THREADS
    print("step cost, ns per (triangle + cohesive element) per time step:")
    header = (f"  {'h (mm)':>6} {'nodes':>6} {'tri':>6} {'coh':>6} {'dt (s)':>9} {'steps':>6}"
              f" {'numba 1T':>9} {f'numba {threads}T':>9} {'x par':>6} {'numpy':>8}"
              f" {'nb/np 1T':>9} {f'nb/np {threads}T':>9} {'1T==NT':>6}")
    print(header)
    for r in rows:
        print(f"  {r['size'] * 1e3:>6g} {r['nodes']:>6} {r['triangles']:>6} {r['cohesive']:>6}"
              f" {r['dt']:>9.3g} {r['steps']:>6} {r['serial']:>9.1f} {r['parallel']:>9.1f}"
              f" {r['serial'] / r['parallel']:>6.2f} {r['numpy']:>8.1f}"
              f" {r['serial'] / r['numpy']:>9.3f} {r['parallel'] / r['numpy']:>9.3f}"
              f" {_yes(r['race_free']):>6}")


# --- compile and cache load in fresh processes -------------------------------------------

_COMPILE_PROBE = r"""
import json, time
start = time.perf_counter()
import numpy as np
import fdem
from fdem.kernels.account import energies
from fdem.kernels.step import advance
from fdem.solver import State
imported = time.perf_counter()
theta = np.linspace(0.0, 2.0 * np.pi, 200, endpoint=False)
contour = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
scene = fdem.compression_scene(contour, mesh_size=5e-4, damping=fdem.Damping(ratio=0.1))
state = State(scene)
dt = scene.time_step.dt
built = time.perf_counter()
state.advance(scene, 1, dt, False)
advanced = time.perf_counter()
state.energies(scene)
done = time.perf_counter()
print(json.dumps({
    "import": imported - start, "advance": advanced - built, "energies": done - advanced,
    "hits": sum(advance.stats.cache_hits.values()) + sum(energies.stats.cache_hits.values()),
    "misses": sum(advance.stats.cache_misses.values())
    + sum(energies.stats.cache_misses.values()),
    "cache": advance.stats.cache_path}))
"""


def _probe(code: str, args=(), env=None) -> dict:
    out = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True,
                         text=True, env=env, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"probe failed ({out.returncode}):\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_compile(from_scratch: bool = True) -> None:
    print(f"numba compile, first call in a fresh process ({_load()}):")
    if from_scratch:
        with tempfile.TemporaryDirectory(prefix="fdem-numba-cache-") as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            p = _probe(_COMPILE_PROBE, env=env)
        print(f"  empty cache (NUMBA_CACHE_DIR=<new temp dir>): advance {p['advance']:.2f} s, "
              f"energies {p['energies']:.2f} s, total {p['advance'] + p['energies']:.2f} s "
              f"(import fdem {p['import']:.2f} s; cache hits {p['hits']}, misses "
              f"{p['misses']})")
    else:
        print("  empty cache: skipped")
    env = {k: v for k, v in os.environ.items()}
    p = _probe(_COMPILE_PROBE, env=env)
    kind = "loaded from the cache" if p["hits"] and not p["misses"] else "NOT all from cache"
    print(f"  normal cache ({p['cache']}): advance {p['advance']:.3f} s, energies "
          f"{p['energies']:.3f} s, total {p['advance'] + p['energies']:.3f} s "
          f"(import fdem {p['import']:.2f} s; cache hits {p['hits']}, misses {p['misses']}: "
          f"{kind})")


# --- the default test in fresh processes --------------------------------------------------

_FAILURE_PROBE = r"""
import json, resource, sys, time, tracemalloc
import numpy as np
import fdem
from studies.bench.solver import disc
size = float(sys.argv[1])
contour = disc()
# load the kernels from the cache before anything is measured
fdem.run(fdem.compression_scene(contour, mesh_size=4e-3, stop=fdem.Stop(strain=0.01,
                                                                         max_steps=2)))
rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
start = time.perf_counter()
# the package's default test: platen speed, damping and stop rule of compression_scene
scene = fdem.compression_scene(contour, mesh_size=size)
scene.time_step
built = time.perf_counter()
_, build_peak = tracemalloc.get_traced_memory()
# not traced while it runs: tracemalloc takes the GIL on every numba allocation (the
# fragment-contact kernels allocate small arrays), which made the run 1.5 x slower
tracemalloc.stop()
run_start = time.perf_counter()
result = fdem.run(scene)
total = built - start + time.perf_counter() - run_start
h = result.history
peak = result.peak
to_peak = round(float(h["time"][peak.index]) / result.dt) if peak.found else -1
print(json.dumps({
    "triangles": scene.n_triangles, "cohesive": scene.n_cohesive, "steps": result.steps,
    "dt": result.dt, "wall": result.wall_time, "build": built - start, "total": total,
    "reason": result.stop_reason, "strain": h["displacement"][-1] / scene.height,
    "speed": scene.loading.speed, "to_peak": to_peak,
    "force": float(result.peak_force), "failed": int(result.failed.sum()),
    "energy_error": result.energy_balance_error, "build_peak": build_peak,
    "rss_before": rss_before,
    "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def bench_failure(sizes, threads: int | None = None) -> None:
    threads = threads or numba.config.NUMBA_NUM_THREADS
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    print("the default test (fdem.compression_scene's platen speed, damping 0.1 and stop "
          f"rule) to its stop, {threads} thread(s), a fresh process each (kernels from the "
          "cache); to the peak: steps to the first major peak, and the wall time in "
          "proportion:")
    print(f"  {'h (mm)':>6} {'tri':>6} {'coh':>6} {'m/s':>5} {'to peak':>7} {'wall':>6}"
          f" {'steps':>7} {'wall (s)':>8} {'total':>6} {'us/step':>8}"
          f" {'ns/el-st':>8} {'strain':>8} {'F peak N/m':>11} {'failed':>6} {'E err':>8}"
          f" {'build (s)':>9} {'trace build':>11} {'maxrss':>9} {'(+run)':>9}"
          "  stop")
    for size in sizes:
        load = _load()
        p = _probe(_FAILURE_PROBE, [size], env=env)
        elements = p["triangles"] + p["cohesive"]
        to_peak = p["wall"] * p["to_peak"] / p["steps"]
        print(f"  {size * 1e3:>6g} {p['triangles']:>6} {p['cohesive']:>6} {p['speed']:>5g}"
              f" {p['to_peak']:>7} {to_peak:>6.2f} {p['steps']:>7}"
              f" {p['wall']:>8.2f} {p['total']:>6.2f} {1e6 * p['wall'] / p['steps']:>8.1f}"
              f" {1e9 * p['wall'] / (p['steps'] * elements):>8.1f} {p['strain']:>8.2e}"
              f" {p['force']:>11.4g} {p['failed']:>6} {p['energy_error']:>8.1e}"
              f" {p['build']:>9.2f} {_mb(p['build_peak']):>11}"
              f" {_mb(1024 * p['rss']):>9} {_mb(1024 * (p['rss'] - p['rss_before'])):>9}"
              f"  {p['reason']} ({load})")
    print("  wall: inside fdem.run (steps, history, guards); total: scene build and the whole "
          "fdem.run call (with the Result and its static stiffness ratio); trace build: "
          "tracemalloc peak of the Python-side allocations while building the scene (mesh, "
          "insertion, time step); the run is not traced (tracemalloc slows numba's "
          "allocations); maxrss: peak resident set of the process (ru_maxrss: Python, numba, "
          "gmsh and the run), +run: its growth over the process warmed up on a 4 mm run")


def _mb(n_bytes: float) -> str:
    return f"{n_bytes / 2**20:.1f} MB"


def _parser(prog: str = "python -m studies bench") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog,
                                description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=float, nargs="+", default=list(SIZES),
                   help="mesh sizes in m (default 2e-3 1e-3 5e-4)")
    p.add_argument("--steps", type=int, default=2000,
                   help="timed numba steps per measurement at 1 mm, scaled by (h / 1 mm)^2 "
                        "(default 2000)")
    p.add_argument("--numpy-steps", type=int, default=50,
                   help="timed numpy steps at 1 mm, scaled likewise (default 50)")
    p.add_argument("--repeats", type=int, default=3, help="best of this many (default 3)")
    p.add_argument("--full", action="store_true",
                   help="also run the default test at 0.5 mm (minutes) and check more "
                        "variants against numpy")
    p.add_argument("--failure-threads", type=int, default=None,
                   help="numba threads of the default-test runs (default all)")
    p.add_argument("--quick", action="store_true",
                   help="tiny run for tests: one coarse mesh, few steps, no compile from "
                        "scratch, short agreement check")
    return p


def main(argv: list[str] | None = None, prog: str = "python -m studies bench") -> int:
    args = _parser(prog).parse_args(argv)
    failure_threads = args.failure_threads
    if args.quick:
        # a coarse mesh, ~200 timed steps, the run to failure on 1 thread (seconds even on
        # a busy machine)
        sizes, failure_sizes = [4e-3], [4e-3]
        steps, numpy_steps, repeats, numpy_repeats = 12, 1, 1, 1
        failure_threads = 1
    else:
        sizes = args.sizes
        failure_sizes = FULL_FAILURE_SIZES if args.full else FAILURE_SIZES
        steps, numpy_steps = args.steps, args.numpy_steps
        repeats = numpy_repeats = args.repeats
    started = time.perf_counter()
    print(f"python {platform.python_version()}, numpy {np.__version__}, numba "
          f"{numba.__version__}; {os.cpu_count()} CPUs, NUMBA_NUM_THREADS "
          f"{numba.config.NUMBA_NUM_THREADS}; {_load()}")
    compile_time = warm_up(table_scene(4e-3))
    parallel = advance.targetoptions.get("parallel", False)
    print(f"warm-up (compile or cache load in this process): {compile_time:.2f} s; threading "
          f"layer {numba.threading_layer()}; advance compiled with parallel={parallel}")
    print()
    check_agreement(past_failure=None if args.quick else 2000,
                    variants=agreement_variants(args.full))
    print()
    rows = [bench_size(size, steps, numpy_steps, repeats, numpy_repeats) for size in sizes]
    print()
    print_step_table(rows)
    print()
    bench_compile(from_scratch=not args.quick)
    print()
    bench_failure(failure_sizes, failure_threads)
    print()
    usage = resource.getrusage(resource.RUSAGE_SELF)
    print(f"this process: peak resident set {_mb(1024 * usage.ru_maxrss)}; total "
          f"{time.perf_counter() - started:.0f} s; {_load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
