"""One thread pool for the whole library: numpy's loops and BLAS release the GIL, so a sweep over the joints for
one chunk of configurations (or one batch of a scan) runs beside another on the next core.

``SCREW_THREADS`` sets how many threads a batch may use (``1`` turns this off, at most :data:`POOL_SIZE`); the
default is the number of cores this process may use, at most 8. Results never depend on it: each chunk is
computed the same way, alone, into its own slice of the output.

The pool's own threads never hand work to the pool again: work asked for on one of them (a scan's batch calls
the engine, which would split it into chunks) runs right there, so the pool cannot wait on itself.
"""

from __future__ import annotations

import contextlib
import os
import threading
from typing import TYPE_CHECKING

from ._deferred import deferred

# Deferred (screwcli/_deferred.py): ~8 ms, most of it the logging module it imports, and a command that evaluates
# one configuration never needs a pool.
futures = deferred("concurrent.futures")
if TYPE_CHECKING:
    from concurrent.futures import Future, ThreadPoolExecutor

POOL_SIZE = 32  # threads the pool may start; it starts them only when work waits, and callers submit fewer
_POOL: ThreadPoolExecutor | None = None
_LOCK = threading.Lock()
_WORKER = threading.local()  # .yes on the pool's own threads


def workers() -> int:
    """How many threads a batch may use: ``SCREW_THREADS``, else the usable cores (at most 8)."""
    env = os.environ.get("SCREW_THREADS", "").strip()
    if env:
        try:
            return min(POOL_SIZE, max(1, int(env)))
        except ValueError:
            return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return max(1, min(8, cores))


def on_pool_thread() -> bool:
    """Whether the calling thread is one of the pool's (then it must not wait on the pool)."""
    return getattr(_WORKER, "yes", False)


def _mark_worker() -> None:
    _WORKER.yes = True


@contextlib.contextmanager
def serial():
    """Run the calling thread's work right there, as on a pool thread: for a thread that is already one of many
    (a Dask worker's), where handing chunks to the pool would only put more threads on the same cores."""
    was = on_pool_thread()
    _WORKER.yes = True
    try:
        yield
    finally:
        _WORKER.yes = was


def executor() -> ThreadPoolExecutor:
    """The library's one thread pool, made on first need."""
    global _POOL
    with _LOCK:
        if _POOL is None:
            _POOL = futures.ThreadPoolExecutor(POOL_SIZE, thread_name_prefix="screw", initializer=_mark_worker)
        return _POOL


def cancel(jobs: list[Future]) -> None:
    """Cancel what has not started and wait for what has: nothing of ours runs on after the caller gives up."""
    running = [f for f in jobs if not f.cancel()]
    futures.wait(running)


def for_chunks(fn, n: int, chunk: int) -> None:
    """Call ``fn(start, stop)`` for consecutive chunks of ``range(n)``; in parallel when there are several."""
    bounds = [(s, min(n, s + chunk)) for s in range(0, n, chunk)]
    w = min(workers(), len(bounds))
    if w <= 1 or on_pool_thread():
        for s, e in bounds:
            fn(s, e)
        return
    # Give each thread a contiguous run of chunks: neighbouring output slices, fewer hand-offs.
    per = -(-len(bounds) // w)
    runs = [bounds[k : k + per] for k in range(0, len(bounds), per)]

    def run(group):
        for s, e in group:
            fn(s, e)

    jobs = [executor().submit(run, g) for g in runs]
    try:
        for f in jobs:
            f.result()
    finally:
        cancel(jobs)
