"""Where the cases of a sweep or a study run: in this process, on local worker processes,
on a Dask cluster. One interface for all three, so the sweep (:mod:`studies.sweep`) and
the studies of case records (:func:`studies.cases.run_cases`) share them.

A backend keeps ``ahead`` cases submitted (``submit(function, task)`` returns a future),
``wait(futures)`` gives those done, and ``close(futures)`` stops the ones still running
(none given: waits for a clean shutdown). ``premesh`` says that gmsh cannot run where the
tasks do (a Dask worker's thread), so the caller meshes the particles first.
:func:`drive` is the loop every caller runs on a backend.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterable

import numba

__all__ = ["DaskCluster", "LocalProcesses", "Serial", "drive", "init_worker"]


def drive(backend, tasks: Iterable[tuple[object, Callable, object]],
          finished: Callable[[object, concurrent.futures.Future], None]) -> None:
    """Run ``function(task)`` for each ``(key, function, task)`` of ``tasks`` on
    ``backend``, keeping ``backend.ahead`` of them submitted, and call
    ``finished(key, future)`` as each one ends, in the order they end; then close the
    backend.

    ``tasks`` is read lazily, one entry per free slot, so a generator may record a case
    it cannot submit. Submitting only a few ahead is what lets an interrupted study (or a
    ``finished`` that raises) stop its workers at once (``backend.close`` of the running
    futures) instead of waiting for every queued case.
    """
    queue = iter(tasks)
    running: dict = {}
    try:
        while True:
            while len(running) < backend.ahead:
                entry = next(queue, None)
                if entry is None:
                    break
                key, function, task = entry
                running[backend.submit(function, task)] = key
            if not running:
                break
            for future in backend.wait(list(running)):
                finished(running.pop(future), future)
    except BaseException:
        backend.close(list(running))
        raise
    backend.close()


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


class Serial:
    """Cases in this process, one after the other (``workers=0``: for debugging)."""

    premesh = False
    ahead = 1  # a case runs when submitted: record each before the next one

    def submit(self, function, task):
        future = concurrent.futures.Future()
        try:
            future.set_result(function(task))
        except Exception as error:
            future.set_exception(error)
        return future

    def wait(self, futures):
        return set(futures)

    def close(self, futures=()):
        pass


class LocalProcesses:
    """Worker processes started with "spawn"; gmsh runs in each one's main thread."""

    premesh = False

    def __init__(self, workers: int) -> None:
        self.ahead = 2 * workers  # queued cases keep every worker busy
        self.executor = concurrent.futures.ProcessPoolExecutor(
            workers, mp_context=multiprocessing.get_context("spawn"),
            initializer=init_worker, initargs=(os.getpid(),))

    def submit(self, function, task):
        return self.executor.submit(function, task)

    def wait(self, futures):
        done, _ = concurrent.futures.wait(futures, return_when=concurrent.futures.FIRST_COMPLETED)
        return done

    def close(self, futures=()):
        if not futures:
            self.executor.shutdown(wait=True)
            return
        # stopped early: running cases would otherwise finish (minutes each) before the
        # pool shuts down; the executor has no public way to stop its workers
        processes = list(getattr(self.executor, "_processes", {}).values())
        self.executor.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()


class DaskCluster:
    """A Dask distributed cluster. Its tasks run in worker threads, not in a process's
    main thread, so the particles are meshed (gmsh) here and sent as meshes."""

    premesh = True

    def __init__(self, scheduler=None, client=None) -> None:
        try:
            import distributed
        except ImportError as error:
            raise ImportError("running cases on a Dask cluster needs dask.distributed: "
                              "pip install 'fdem-particles[dask]'") from error
        self.distributed = distributed
        self.owned = client is None
        if client is None:
            try:
                client = distributed.Client(scheduler)
            except (OSError, TimeoutError) as error:
                raise RuntimeError(f"cannot reach the Dask scheduler at {scheduler!r}: "
                                   f"{error}") from error
        self.client = client
        self.ahead = 2 * max(1, sum(client.nthreads().values()))

    def submit(self, function, task):
        return self.client.submit(function, task, pure=False)

    def wait(self, futures):
        return self.distributed.wait(futures, return_when="FIRST_COMPLETED").done

    def close(self, futures=()):
        if futures:
            self.client.cancel(list(futures))
        if self.owned:
            self.client.close()
