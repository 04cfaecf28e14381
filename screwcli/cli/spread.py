"""``--dask`` on the ``--input`` commands (fk, jacobian, singular, ik): the file in byte ranges on a cluster.

A file too large for one machine is cut into ranges of ``--dask-chunk`` bytes; a range holds the lines that
*start* in it (a line across a boundary belongs to the range where it starts), so the boundaries need no reading.
Every task opens the file itself, at the same path (the file must be reachable there by every worker: a shared
or copied file system), reads its own lines with the command's own reader and renders them with the command's
own renderer (a :class:`Job`, shipped once to every worker with the chain in its compact description). The
client writes the ranges' text in input order, each as soon as every earlier one is written, with at most a
window of ranges in flight (or, with ``--unordered``, as they complete), so the output is the local run's, byte
for byte, in bounded memory.

What the local run decides on its way through the file is decided once, by a first task (the *head*) that runs
the command on the file's first chunk (its text dropped): what the first row said (the separator, a header's
column order, where that row starts), the table's columns (laid out from the first chunk, as locally), the
header above the first row. Line numbers come from a count of the line ends before each range (small tasks that
run ahead of the others). Warnings are kept by the tasks and said by the client, range after range, as the
local run says them; a bad line ends the run at the first one in input order, after the lines before it.
"""

from __future__ import annotations

import io
import os
import stat
import sys
import uuid
from dataclasses import dataclass, field
from typing import Any, Literal, cast

from .._parallel import large_allocations, serial
from ..errors import ScrewError
from ..model.source import cannot_read
from .cluster import Job as Job  # noqa: F401  (the base of the commands' jobs; with the option, in cluster.py)
from .cluster import chunk_bytes as chunk_bytes
from .cluster import cluster_options as cluster_options
from .messages import note

# Bytes per range by default: an eighth of each thread's share of the file, so the last ranges end close together,
# within [CHUNK_LEAST, CHUNK_MOST]. 1 MiB is ~15,000 lines of 7 joint values, ~1 s of a core for fk --json, against
# the scheduler's 1-30 ms per task (docs/scale.md); 16 MiB keeps what a range's text holds on its worker bounded.
CHUNK_LEAST = 1024 * 1024
CHUNK_MOST = 16 * 1024 * 1024
COUNT_BYTES = 256 * 1024 * 1024  # bytes whose line ends one counting task counts (at ~1 GB/s: a quarter second)
_READ = 1024 * 1024


def default_chunk(size: int, threads: int) -> int:
    """Bytes per range for a file of ``size`` bytes on ``threads`` threads (see :data:`CHUNK_LEAST`)."""
    return max(CHUNK_LEAST, min(CHUNK_MOST, size // (8 * max(1, threads))))


# ---------------------------------------------------------------------------------------------- what tasks share
@dataclass(frozen=True)
class Look:
    """What the client's standard output looks like, for a task's renderer to write the same text."""

    encoding: str
    width: int | None = None  # a table's console: columns, colour, terminal
    color_system: str | None = None
    no_color: bool = False
    terminal: bool = False

    @classmethod
    def of(cls, renderer) -> Look:
        encoding = getattr(sys.stdout, "encoding", None) or "utf-8"
        c = getattr(renderer, "console", None)
        if c is None:
            return cls(encoding)
        return cls(encoding, c.width, c.color_system, bool(c.no_color), bool(c.is_terminal))

    def console(self, out):
        """A rich console on ``out`` that writes what the client's would (None when there is no table)."""
        if self.width is None:
            return None
        from rich.console import Console

        # the name rich's own Console.color_system gave (one of these, typed str there)
        system = cast(Literal["standard", "256", "truecolor", "windows"] | None, self.color_system)
        return Console(file=out, width=self.width, color_system=system, no_color=self.no_color,
                       force_terminal=self.terminal, force_jupyter=False, force_interactive=False, highlight=False,
                       soft_wrap=False, markup=False, emoji=False)


class Text(io.StringIO):
    """A task's output: text, with the encoding of the client's standard output (JSON's escapes depend on it)."""

    def __init__(self, encoding: str):
        super().__init__()
        self._encoding = encoding

    # typeshed declares TextIOBase.encoding a plain (writable) attribute; on io.StringIO it is a read-only
    # property, as here
    @property
    def encoding(self):  # type: ignore[override]
        return self._encoding


@dataclass
class Part:
    """What a task answers for its range: the text, what it would have said, its tallies, and for the head what
    the first chunk decided. ``error``: the bad line that ended it (the text holds the lines before it)."""

    text: str = ""
    error: str | None = None
    param: str | None = None
    said: list = field(default_factory=list)  # the Limits' events (screwcli.cli.driver.Limits.say)
    tally: object = None
    rows: int = 0  # rows answered
    notes: list = field(default_factory=list)  # the renderer's notes (columns left out)
    state: object = None  # the renderer's (head)
    heading: str = ""  # (head)
    reading: tuple | None = None  # (separator, header order, offset of the first row) (head)
    size: int = 0  # the file's size (head)


# ---------------------------------------------------------------------------------------------- in the tasks
def _open(path: str, label: str, size: int | None):
    """The file as the local run opens it (the same messages), checked to be the file the head saw."""
    try:
        f = open(path, "rb")  # noqa: SIM115 - the caller closes it
        mode = os.fstat(f.fileno()).st_mode
    except OSError as e:
        raise cannot_read(f"--input {label}", e, "a file of joint values") from None
    if stat.S_ISDIR(mode):
        f.close()
        raise ScrewError(f"--input {label} is a directory, not a file of joint values")
    if not stat.S_ISREG(mode):
        f.close()
        raise ScrewError(f"--input {label}: --dask reads a file in ranges, and this is not a regular file (a pipe or "
                         "a device): save it to a file first, or leave out --dask")
    there = os.fstat(f.fileno()).st_size
    if size is not None and there != size:
        f.close()
        raise ScrewError(f"--input {label} is {there:,} bytes on a worker and {size:,} on another: --dask needs the "
                         "same file at the same path on every worker")
    return f


class Lines:
    """The lines of a binary file that start in ``[start, stop)``, read with ``readline`` as a file's.

    ``skipped`` is 1 when the range starts inside a line (the line before it, read by the range before).
    """

    def __init__(self, f, start: int, stop: int):
        self.f, self.stop = f, stop
        self.skipped = 0
        f.seek(max(0, start - 1))
        self.pos = start
        if start > 0 and f.read(1) != b"\n":
            while True:
                piece = f.readline(_READ)
                self.pos += len(piece)
                if not piece or piece.endswith(b"\n"):
                    self.skipped = 1 if piece else 0
                    break
        self.at_line = True

    def readline(self, limit: int = -1) -> bytes:
        if self.at_line and self.pos >= self.stop:
            return b""
        line = self.f.readline(limit)
        self.pos += len(line)
        self.at_line = line.endswith(b"\n")
        return line


def _count(path: str, label: str, size: int, bounds) -> list[int]:
    """The line ends in each range ``[a, b)`` of ``bounds`` (consecutive)."""
    with _open(path, label, size) as f:
        f.seek(bounds[0][0])
        counts = []
        for a, b in bounds:
            n, left = 0, b - a
            while left > 0:
                block = f.read(min(_READ, left))
                if not block:
                    break
                n += block.count(b"\n")
                left -= len(block)
            counts.append(n)
    return counts


def _task(job: Job, path: str, label: str, size: int | None, start: int, stop: int | None, first_line: int,
          reading, state, look: Look) -> Part:
    """One range of the file (the head: ``stop`` None, the first chunk), answered by ``job``."""
    part = Part()
    out = Text(look.encoding)
    try:  # the worker's threads are the parallelism (no pool inside a task), and its malloc keeps big buffers
        with serial(), large_allocations(), _open(path, label, size) as f:
            head = stop is None
            part.size = os.fstat(f.fileno()).st_size
            lines = Lines(f, start, part.size if stop is None else stop)
            job.answer(lines, out, look, part, label=label, first_line=first_line + lines.skipped, reading=reading,
                       state=state, head=head)
    except ScrewError as e:
        part.error, part.param = str(e), getattr(e, "param", None)
    part.text = out.getvalue()
    return part


# ---------------------------------------------------------------------------------------------- the client
def run(client, job: Job, name: str, look: Look, *, chunk: int | None = None, ordered: bool = True,
        on_part=None, progress=None) -> None:
    """Run ``job`` on the ``--input`` file ``name`` in ranges of ``chunk`` bytes (default :func:`default_chunk`);
    write the text on standard output as the client's renderer would (``look``: :meth:`Look.of` it).

    ``on_part(part)`` is called for each range as it is written (in input order unless ``ordered`` is False);
    ``progress(bytes, size)`` with the bytes of the file written so far. A bad line raises its error once the lines
    before it are written; Ctrl-C or a closed pipe cancel the tasks in flight.
    """
    from distributed import as_completed  # the screw[dask] extra: imported by --dask alone

    if name == "-":
        raise ScrewError("--input - (standard input) cannot be cut into ranges for --dask: save it to a file, or "
                         "leave out --dask")
    path = os.path.abspath(name)  # the workers' working directory is not ours
    threads = max(1, sum(client.nthreads().values()))
    window = max(4, 2 * threads)
    token = uuid.uuid4().hex[:12]
    shared = client.scatter(job, broadcast=True, hash=False)
    live: dict = {}
    ready = as_completed()

    def submit(kind, k, fn, *args):
        f = client.submit(fn, *args, key=f"screw-input-{kind}-{token}-{k}", pure=False)
        live[f.key] = (kind, k, f)
        ready.add(f)

    try:
        submit("head", 0, _task, shared, path, name, None, 0, None, 0, None, None, look)
        f = next(iter(ready))
        live.pop(f.key)
        head = f.result()
        if head.error is not None and not head.rows:  # a bad line before any row, or no rows at all
            raise ScrewError(head.error, param=head.param)
        if head.heading:
            _write(head.heading)
        # the head's rows are answered again, by their range: what it said and tallied is dropped
        chunk = default_chunk(head.size, threads) if chunk is None else chunk
        _ranges(client, submit, live, ready, shared, path, name, head, look, chunk, window, ordered, on_part,
                progress)
    finally:
        if live:
            client.cancel([f for *_, f in live.values()])


def _write(text: str) -> None:
    if text:
        sys.stdout.write(text)
        sys.stdout.flush()


def _ranges(client, submit, live, ready, shared, path, name, head, look, chunk, window, ordered, on_part,
            progress) -> None:
    size = head.size
    bounds = [(a, min(a + chunk, size)) for a in range(0, size, chunk)]
    sep, order, first = head.reading
    group = max(1, min(4096, COUNT_BYTES // chunk))
    counts: list[int | None] = [None] * len(bounds)
    known, before = 0, 0  # counts[:known] are in; `before` is their sum (line ends before range `known`)
    lines_before: dict[int, int] = {}
    next_count = next_part = 0
    held: dict[int, Any] = {}  # ordered: ranges done, not yet written (their text stays on the workers)
    written = 0  # ranges written (ordered: in order)
    done_bytes = 0
    failed: tuple[int, Part] | None = None  # the first bad line found so far (unordered)
    counting = 0

    def pump():
        nonlocal next_count, next_part, counting
        while counting < window and next_count * group < len(bounds) and (failed is None):
            g = bounds[next_count * group:(next_count + 1) * group]
            submit("count", next_count, _count, path, name, size, g)
            next_count += 1
            counting += 1
        while (failed is None and next_part < len(bounds) and next_part <= known
               and next_part - written < window):
            a, b = bounds[next_part]
            reading = (sep, order) if a > first else None  # the range holding the first row decides afresh
            submit("part", next_part, _task, shared, path, name, size, a, b, lines_before.pop(next_part), reading,
                   head.state, look)
            next_part += 1

    notes = list(head.notes)  # said where the local run says them: after what the first chunk's rows call for
    seen = 0

    def emit(part: Part, k: int) -> None:
        nonlocal done_bytes, seen
        _write(part.text)
        if on_part is not None:
            on_part(part)
        seen += part.rows
        if notes and seen >= head.rows:
            for text in notes:
                note(text)
            notes.clear()
        if part.error is not None:
            raise ScrewError(part.error, param=part.param)
        done_bytes += bounds[k][1] - bounds[k][0]
        if progress is not None:
            progress(done_bytes, size)

    lines_before[0] = 0
    pump()
    for f in ready:
        entry = live.pop(f.key, None)
        if entry is None:  # cancelled after a bad line before it (unordered), done meanwhile
            continue
        kind, k, _ = entry
        if kind == "count":
            counting -= 1
            for i, n in enumerate(f.result()):
                counts[k * group + i] = n
            while known < len(bounds) and (n := counts[known]) is not None:
                before += n
                known += 1
                lines_before[known] = before
        elif ordered:
            held[k] = f
            while written in held:
                part = held.pop(written).result()
                emit(part, written)
                written += 1
        else:
            part = f.result()
            if part.error is not None:
                if failed is None or k < failed[0]:
                    failed = (k, part)
                    client.cancel([g for kind_, j, g in list(live.values()) if kind_ == "part" and j > k])
                    for key in [key for key, (kind_, j, _) in live.items() if kind_ == "part" and j > k]:
                        del live[key]
            else:
                emit(part, k)
            written += 1
            if failed is not None and not any(kind_ == "part" and j < failed[0] for kind_, j, _ in live.values()):
                emit(failed[1], failed[0])
        pump()
    if failed is not None:
        emit(failed[1], failed[0])
