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


_MALLOC = {"users": 0}  # threads inside large_allocations()
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters


@contextlib.contextmanager
def large_allocations():
    """Let glibc keep freed memory while the calling thread runs batches, then give it back.

    A Dask worker starts with ``MALLOC_TRIM_THRESHOLD_=65536`` (so that freed memory goes back to the system),
    which also pins glibc's mmap threshold at 128 kB: each batch's arrays (megabytes) are then mapped and
    unmapped afresh, page faults and all, and a batch costs about twice its time in a plain process (measured
    in tests/benchmarks/bench_dask.py). Inside this context both thresholds are raised; when the last thread
    leaves, they are put back as that variable set them and the freed memory is trimmed. Nothing happens where
    the variable is unset (glibc then adapts by itself) or the C library is not glibc.
    """
    env = os.environ.get("MALLOC_TRIM_THRESHOLD_")
    libc = _glibc() if env is not None else None
    if env is None or libc is None:
        yield
        return
    with _LOCK:
        _MALLOC["users"] += 1
        if _MALLOC["users"] == 1:
            libc.mallopt(_M_MMAP_THRESHOLD, 32 << 20)
            libc.mallopt(_M_TRIM_THRESHOLD, 256 << 20)
    try:
        yield
    finally:
        with _LOCK:
            _MALLOC["users"] -= 1
            if _MALLOC["users"] == 0:
                try:
                    trim = int(env)
                except ValueError:
                    trim = 128 << 10
                libc.mallopt(_M_MMAP_THRESHOLD, 128 << 10)  # glibc's default, fixed once the variable is set
                libc.mallopt(_M_TRIM_THRESHOLD, trim)
                libc.malloc_trim(0)


def _glibc():
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt, libc.malloc_trim  # noqa: B018 - both exist in glibc alone
        return libc
    except (OSError, AttributeError):
        return None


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
