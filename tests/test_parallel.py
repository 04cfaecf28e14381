"""The library's one thread pool: no nesting, no waiting on itself, answers that never depend on it."""

from __future__ import annotations

import threading

import pytest

from screwcli import _parallel


def test_one_pool_and_its_threads_know_it():
    assert _parallel.executor() is _parallel.executor()
    assert not _parallel.on_pool_thread()
    assert _parallel.executor().submit(_parallel.on_pool_thread).result(timeout=10)


def test_work_asked_for_on_a_pool_thread_runs_there(monkeypatch):
    """A task on the pool that asks for chunks in parallel gets them inline: the pool never waits on itself."""
    monkeypatch.setenv("SCREW_THREADS", "4")

    def task():
        seen = []
        _parallel.for_chunks(lambda s, e: seen.append((s, e, threading.get_ident())), 10, 3)
        return seen, threading.get_ident()

    futures = [_parallel.executor().submit(task) for _ in range(_parallel.POOL_SIZE + 4)]  # more than threads
    for f in futures:
        seen, me = f.result(timeout=30)
        assert [(s, e) for s, e, _ in seen] == [(0, 3), (3, 6), (6, 9), (9, 10)]
        assert {t for *_, t in seen} == {me}


@pytest.mark.parametrize("threads", ["1", "2", "5"])
def test_every_chunk_once(monkeypatch, threads):
    monkeypatch.setenv("SCREW_THREADS", threads)
    seen = []
    lock = threading.Lock()

    def fn(s, e):
        with lock:
            seen.append((s, e))

    _parallel.for_chunks(fn, 23, 4)
    assert sorted(seen) == [(s, min(23, s + 4)) for s in range(0, 23, 4)]


def test_an_error_in_a_chunk_reaches_the_caller(monkeypatch):
    monkeypatch.setenv("SCREW_THREADS", "2")

    def fn(s, e):
        if s == 4:
            raise RuntimeError("chunk 4")

    with pytest.raises(RuntimeError, match="chunk 4"):
        _parallel.for_chunks(fn, 12, 2)


@pytest.mark.parametrize(("env", "expected"), [("1", 1), ("0", 1), ("-3", 1), ("x", 1), ("1000", _parallel.POOL_SIZE)])
def test_screw_threads(monkeypatch, env, expected):
    monkeypatch.setenv("SCREW_THREADS", env)
    assert _parallel.workers() == expected
