"""``--dask ADDRESS|local:N`` (and ``SCREW_DASK``): a ``dask.distributed`` client for a command, or None.

Dask is the optional extra ``screw[dask]``: this module imports it only when the option (or the variable) asks
for a cluster, and without it says how to install it (exit 2). ``ADDRESS`` is a scheduler's address
(``tcp://host:8786``, ``host:8786``); ``local:N`` starts a ``LocalCluster`` of ``N`` worker processes of one
thread each on this machine, listening on loopback only, for the length of the command; ``off`` (or an empty
``SCREW_DASK``) runs here, as without the option.
"""

from __future__ import annotations

import os
import warnings
from contextlib import contextmanager

import click

from ..errors import ScrewError

ENV = "SCREW_DASK"
INSTALL = "pip install 'screw[dask]' (or pip install 'dask[distributed]')"
CONNECT_SECONDS = 10


def dask_option(f, help: str | None = None):
    return click.option(
        "--dask", "dask_address", metavar="ADDRESS|local:N",
        help=(help or "Run on a Dask cluster: a scheduler's address, or local:N for N worker processes here "
                      f"(default ${ENV}; 'off' runs here). The same answer as without it.") + " Needs screw[dask].")(f)


def address(option: str | None) -> str | None:
    """What ``--dask`` (else ``SCREW_DASK``) asks for: an address, ``local:N``, or None for no cluster."""
    text = option if option is not None else os.environ.get(ENV, "")
    text = text.strip()
    return None if text in ("", "off") else text


def _workers(text: str) -> int:
    n = text.partition(":")[2].strip()
    try:
        k = int(n)
    except ValueError:
        k = 0
    if k < 1:
        raise ScrewError(f"--dask {text}: expected local:N with N a whole number >= 1 (worker processes), e.g. "
                         f"local:2")
    return k


def _import():
    try:
        import distributed
    except ImportError:
        raise ScrewError(f"--dask needs Dask, which is not installed: {INSTALL}") from None
    return distributed


@contextmanager
def client(option: str | None):
    """A connected ``distributed.Client`` for ``--dask`` (closed, and a local cluster stopped, on exit), or None."""
    where = address(option)
    if where is None:
        yield None
        return
    if where.startswith("local"):
        n = _workers(where)
        distributed = _import()
        import logging

        with warnings.catch_warnings():  # "Port 8787 is already in use": the scheduler's routes take another
            warnings.simplefilter("ignore")
            cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                               host="127.0.0.1", dashboard_address=None,
                                               silence_logs=logging.ERROR)
        try:
            with distributed.Client(cluster) as c:
                yield c
        finally:
            cluster.close()
        return
    distributed = _import()
    try:
        c = distributed.Client(where, timeout=CONNECT_SECONDS)
    except (OSError, TimeoutError, ValueError) as e:
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ScrewError(f"--dask {where}: no Dask scheduler answered there ({reason}); start one with "
                         f"dask scheduler, or use local:N") from None
    with c:
        yield c
