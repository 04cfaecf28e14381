"""``--dask ADDRESS|local:N`` (and ``SCREW_DASK``): a ``dask.distributed`` client for a command, or None.

Dask is the optional extra ``screw[dask]``: this module imports it only when the option (or the variable) asks
for a cluster, and without it says how to install it (exit 2). ``ADDRESS`` is a scheduler's address
(``tcp://host:8786``, ``host:8786``); ``local:N`` starts a ``LocalCluster`` of ``N`` worker processes of one
thread each on this machine, listening on loopback only, for the length of the command; ``off`` (or an empty
``SCREW_DASK``) runs here, as without the option.

The options themselves (:func:`cluster_options`) and the base of the jobs a cluster runs (:class:`Job`) are here
too, so that a command that runs here imports nothing of :mod:`.spread`, which runs a file on a cluster.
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


UNITS = {"": 1, "k": 1024, "m": 1024**2, "g": 1024**3}


def chunk_bytes(text: str | None) -> int | None:
    """``--dask-chunk BYTES``: a whole number of bytes >= 1, or with k, M or G (1024, 1024^2, 1024^3); None
    (the default, :func:`.spread.default_chunk`) without it."""
    if text is None:
        return None
    t = text.strip().lower().removesuffix("b").removesuffix("i")
    unit = t[-1:] if t[-1:] in UNITS else ""
    try:
        n = int(t[: len(t) - len(unit)]) * UNITS[unit]
    except ValueError:
        n = 0
    if n < 1:
        raise ScrewError(f"--dask-chunk {text}: expected a number of bytes >= 1, e.g. 4194304 or 4M")
    return n


def cluster_options(f):
    """``--dask``, ``--dask-chunk`` and ``--unordered`` of the ``--input`` commands."""
    f = click.option("--unordered", is_flag=True,
                     help="With --dask: write each range of the file as it is done, not in input order.")(f)
    f = click.option("--dask-chunk", metavar="BYTES",
                     help="With --dask: bytes of the --input file per task (k, M, G allowed; default: from the "
                          "file's size and the cluster's threads, 1M to 16M).")(f)
    return dask_option(f, "Run an --input file on a Dask cluster, in ranges of the file: a scheduler's address, or "
                          "local:N for N worker processes here (default $SCREW_DASK; 'off' runs here). The file "
                          "must be at the same path on every worker. The same output as without it.")


class Job:
    """A command's work on lines of an ``--input`` file, the same in a task as in a local run (subclasses:
    :class:`screwcli.cli.driver.Evaluation`, :class:`screwcli.cli.commands.ik.Solving`)."""

    head_rows: int = 1  # rows the head answers: what the command's output decides from its first chunk

    def answer(self, stream, out, look, part, *, label: str, first_line: int, reading, state, head: bool) -> None:
        """Answer the lines of ``stream`` (of the file ``label``; ``first_line``: the number of the line before its
        first) onto ``out``, as ``look`` (a :class:`.spread.Look`) shows, after the first chunk's ``state`` (the
        renderer's) and ``reading`` (the first row's ``(separator, order)``, None where the stream holds that row);
        filling in ``part`` (a :class:`.spread.Part`) as it goes (also when it raises). ``head``: the first chunk
        only (:attr:`head_rows` rows)."""
        raise NotImplementedError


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
