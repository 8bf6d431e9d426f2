"""Studies made of cases, one JSON file per case: run them (or resume) on a process pool.

A case is written to ``<folder>/<name>.json`` when it finishes, atomically (a temporary
file renamed), so an interrupted study loses at most the cases under way and resumes by
running only those without a file. Also what every study's records name beside their
results (:data:`COMMIT`, :data:`ENVIRONMENT`) and the perturbed meshes of a band of
runs (:func:`perturbed_mesh`).
"""

from __future__ import annotations

import concurrent.futures
import json
import logging
import multiprocessing
import os
import subprocess
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numba
import numpy as np

import fdem

log = logging.getLogger(__name__)


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` to ``path`` as JSON, atomically; numpy scalars become numbers."""
    path = Path(path)
    temporary = path.with_suffix(".tmp")
    temporary.write_text(json.dumps(data, indent=1, default=_jsonable))
    os.replace(temporary, path)


def _jsonable(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON-ready: {value!r}")


def read_cases(folder, names: Iterable[str] | None = None) -> list[dict]:
    """The records in ``folder`` (``*.json``, sorted by name); of ``names`` only, if
    given."""
    wanted = None if names is None else set(names)
    return [json.loads(path.read_text()) for path in sorted(Path(folder).glob("*.json"))
            if wanted is None or path.stem in wanted]


def run_cases(folder, cases: Iterable[tuple[str, object]], task: Callable[[object], dict],
              workers: int = 2, label: str = "cases") -> int:
    """Run ``task(item)`` for each ``(name, item)`` of ``cases`` that has no
    ``<folder>/<name>.json`` yet, in order, and write its record there as it finishes.

    ``task`` must be a module-level function (it is sent to spawned workers) that
    returns a JSON-ready dict; ``workers=0`` runs in this process. Returns the number of
    cases run.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cases = list(cases)
    pending = [(name, item) for name, item in cases
               if not (folder / f"{name}.json").exists()]
    log.info("%s: %d cases, %d to run", label, len(cases), len(pending))
    start = time.perf_counter()
    if workers == 0:
        for i, (name, item) in enumerate(pending):
            write_json(folder / f"{name}.json", task(item))
            log.info("%d/%d %s (%.0f s)", i + 1, len(pending), name,
                     time.perf_counter() - start)
    elif pending:
        # spawn: each worker a fresh interpreter, gmsh in its main thread (as the sweep's)
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(
                workers, mp_context=context, initializer=init_worker,
                initargs=(os.getpid(),)) as pool:
            futures = {pool.submit(task, item): name for name, item in pending}
            for i, future in enumerate(concurrent.futures.as_completed(futures)):
                name = futures[future]
                write_json(folder / f"{name}.json", future.result())
                log.info("%d/%d %s (%.0f s)", i + 1, len(pending), name,
                         time.perf_counter() - start)
    return len(pending)


def _exit_with_parent(parent: int) -> None:
    # a worker whose study was killed (kill -9 leaves no time to stop it) would otherwise
    # wait on its task queue for ever
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def init_worker(parent: int) -> None:
    """Worker process: numba on one thread (its child processes too), exit with the parent."""
    os.environ["NUMBA_NUM_THREADS"] = "1"
    # numba rereads its configuration before every compilation and refuses a thread count
    # that differs from that of a launched pool: read it now, before the pool starts, or a
    # worker that must compile a kernel (a cold cache) stops with a RuntimeError
    numba.config.reload_config()
    numba.set_num_threads(1)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


def _commit() -> str | None:
    """The commit the code runs at (``+`` if the work tree differs), None outside git."""
    root = Path(__file__).parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, capture_output=True, text=True,
                               check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+" if dirty else "")


#: The commit of the code this process imported (a commit made while it runs is not its
#: code).
COMMIT = _commit()


def _environment() -> str:
    """The versions that decide a run's round-off beside the commit (numba and LLVM
    compile the kernels; numpy, scipy and gmsh build the mesh and the scene) and the
    processor: the same commit on another machine gives another sample of the crushing
    phase (``docs/stability/crushing``)."""
    import platform
    from importlib import metadata

    versions = []
    for name in ("numba", "llvmlite", "numpy", "scipy", "gmsh"):
        try:
            versions.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{name} ?")
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as handle:
            cpu = next((line.split(":", 1)[1].strip() for line in handle
                        if line.startswith("model name")), cpu)
    except OSError:
        pass
    return ", ".join(versions) + f", {cpu}"


#: :func:`_environment` of this process, read once.
ENVIRONMENT = _environment()


def perturbed_mesh(mesh: fdem.TriMesh, amplitude: float, seed: int, h: float):
    """``mesh`` with its interior nodes moved by up to ``amplitude h`` in x and y
    (uniform), the boundary kept."""
    points = np.array(mesh.points, dtype=float)
    boundary = np.unique(np.asarray(mesh.boundary_edges).ravel())
    interior = np.setdiff1d(np.arange(len(points)), boundary)
    rng = np.random.default_rng(seed)
    points[interior] += amplitude * h * rng.uniform(-1.0, 1.0, (len(interior), 2))
    return fdem.TriMesh(points, mesh.triangles, size=mesh.size)
