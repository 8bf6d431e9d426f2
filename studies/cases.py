"""Studies made of cases, one JSON file per case: run them (or resume) on a process pool.

A case is written to ``<folder>/<name>.json`` when it finishes, atomically (a temporary
file renamed), so an interrupted study loses at most the cases under way and resumes by
running only those without a record. A finished study packs its records into one file,
``<folder>.jsonl`` (:func:`pack_cases`: one line per case, sorted by name), which is what
is kept under ``docs/validation``; reading and resuming take the pack and the files
together (a file overrides the pack's line of the same name). Also what every study's
records name beside their results (:data:`COMMIT`, :data:`ENVIRONMENT`) and the
perturbed meshes of a band of runs (:func:`perturbed_mesh`).
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

import fdem

from .backends import LocalProcesses, Serial, drive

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


def packed(folder) -> Path:
    """The pack of the records of ``folder``: ``<folder>.jsonl``."""
    folder = Path(folder)
    return folder.with_name(folder.name + ".jsonl")


def case_records(folder) -> dict[str, dict]:
    """Every record of ``folder``, by name: its pack's (:func:`packed`), then its files'
    over them."""
    folder = Path(folder)
    records = {}
    pack = packed(folder)
    if pack.is_file():
        for number, line in enumerate(pack.read_text().splitlines(), 1):
            if not line.strip():
                continue
            try:
                entry = json.loads(line)
                records[entry["name"]] = entry["record"]
            except (ValueError, KeyError, TypeError) as error:
                raise fdem.DamagedFileError(f"{pack}: line {number} is not a case record "
                                            f"({type(error).__name__}: {error})") from None
    for path in folder.glob("*.json"):
        records[path.stem] = json.loads(path.read_text())
    return records


def done_cases(folder) -> set[str]:
    """The names of the cases of ``folder`` that have a record (a file or a pack line)."""
    return set(case_records(folder))


def read_cases(folder, names: Iterable[str] | None = None) -> list[dict]:
    """The records of ``folder`` (its pack and its ``*.json`` files, sorted by file name);
    of ``names`` only, if given."""
    wanted = None if names is None else set(names)
    records = case_records(folder)
    return [records[name] for name in sorted(records, key=lambda name: f"{name}.json")
            if wanted is None or name in wanted]


def pack_cases(folder) -> Path:
    """Write every record of ``folder`` into its pack (:func:`packed`), atomically, and
    remove the files it now holds (and the folder, once empty). Idempotent."""
    folder = Path(folder)
    records = case_records(folder)
    pack = packed(folder)
    temporary = pack.with_suffix(".tmp")
    lines = [json.dumps({"name": name, "record": records[name]}, default=_jsonable)
             for name in sorted(records, key=lambda name: f"{name}.json")]
    temporary.write_text("".join(line + "\n" for line in lines))
    os.replace(temporary, pack)
    if folder.is_dir():
        for path in folder.glob("*.json"):
            path.unlink()
        if not any(folder.iterdir()):
            folder.rmdir()
    return pack


def run_cases(folder, cases: Iterable[tuple[str, object]], task: Callable[[object], dict],
              workers: int = 2, label: str = "cases") -> int:
    """Run ``task(item)`` for each ``(name, item)`` of ``cases`` that has no record yet
    (no ``<folder>/<name>.json``, no line in the pack), in order, and write its record
    there as it finishes.

    ``task`` must be a module-level function (it is sent to spawned workers) that
    returns a JSON-ready dict; ``workers=0`` runs in this process. Returns the number of
    cases run.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cases = list(cases)
    done = done_cases(folder)
    pending = [(name, item) for name, item in cases if name not in done]
    log.info("%s: %d cases, %d to run", label, len(cases), len(pending))
    if not pending:
        return 0
    start = time.perf_counter()
    backend = Serial() if workers == 0 else LocalProcesses(min(workers, len(pending)))
    finished = 0

    def record(name: str, future) -> None:
        nonlocal finished
        write_json(folder / f"{name}.json", future.result())
        finished += 1
        log.info("%d/%d %s (%.0f s)", finished, len(pending), name,
                 time.perf_counter() - start)

    drive(backend, ((name, task, item) for name, item in pending), record)
    return len(pending)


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
    phase (``docs/validation/stability/crushing``)."""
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
