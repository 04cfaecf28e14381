"""Standard output and error as the command line writes them: a reader that goes away ends the run with 141.

Every byte screw prints passes through :class:`GuardedWriter`, the raw layer under ``sys.stdout`` and
``sys.stderr`` that :func:`guard` installs (click, rich, ``print``, ``sys.stdout.buffer`` and the JSON and
CSV writers all end there). When a write finds the pipe closed (``EPIPE``: ``| head -1``, ``| true``,
``grep -q``), it

1. points the descriptor at ``/dev/null``, so that nothing written later (a ``finally``, the interpreter's
   final flush) fails again or prints "Exception ignored";
2. notes it in :data:`state`, which :func:`screwcli.cli.main` reads last, whatever exit code the run chose;
3. raises :class:`ReaderGone`, a ``BaseException``: not an ``OSError``, so neither rich (whose
   ``Console.on_broken_pipe`` raises ``SystemExit(1)``) nor click (whose own handler for ``--help`` and
   ``--version`` exits 1) nor an ``except Exception`` on the way up takes it for something else.

So a closed pipe is exit 141, quietly, for every command, format and option, and never 1 (a "no") or 2.
A broken pipe is not an error of the run: the reader has what it wanted.
"""

from __future__ import annotations

import io
import os
import sys

BROKEN_PIPE = 141  # 128 + SIGPIPE: what a shell reports for a process killed by SIGPIPE (`... | head -1`)

state = {"broken": False}


class ReaderGone(BaseException):
    """Standard output (or error) lost its reader; :func:`screwcli.cli.main` turns it into exit 141, quietly."""


def reader_gone(fd: int | None = None) -> None:
    """Note a closed pipe on ``fd`` (and on standard output): point them at /dev/null so no later write fails."""
    state["broken"] = True
    for target in {1} if fd is None else {fd, 1}:
        _to_devnull(target)


def _to_devnull(fd: int) -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, fd)
        finally:
            os.close(devnull)
    except OSError:
        pass


class GuardedWriter(io.RawIOBase):
    """The raw layer of a standard stream: ``os.write`` on its descriptor, a closed pipe raising ReaderGone."""

    def __init__(self, fd: int):
        super().__init__()
        self._fd = fd

    def writable(self) -> bool:
        return True

    def fileno(self) -> int:
        return self._fd

    def isatty(self) -> bool:
        try:
            return os.isatty(self._fd)
        except OSError:
            return False

    def write(self, data) -> int:
        try:
            return os.write(self._fd, data)
        except BrokenPipeError:
            reader_gone(self._fd)
            raise ReaderGone() from None
        except OSError:  # not writable (read-only, a full disk): the caller says so in one line, exit 2;
            _to_devnull(self._fd)  # what is still buffered then goes nowhere instead of failing again at exit
            raise

    def close(self) -> None:  # the descriptor is the process's, not ours: never closed here
        super().close()


def _guarded(stream, fd: int):
    buffered = io.BufferedWriter(GuardedWriter(fd), buffer_size=io.DEFAULT_BUFFER_SIZE)
    return io.TextIOWrapper(buffered, encoding=stream.encoding, errors=stream.errors, newline=None,
                            line_buffering=stream.line_buffering, write_through=getattr(stream, "write_through", False))


def guard() -> None:
    """Put :class:`GuardedWriter` under ``sys.stdout`` and ``sys.stderr`` (for the console script only).

    Streams without a real descriptor (a test's captured output) are left as they are. The old stream objects
    stay referenced by ``sys.__stdout__``/``sys.__stderr__``, so they never close the descriptors.
    """
    for name, fd in (("stdout", 1), ("stderr", 2)):
        stream = getattr(sys, name)
        if stream is None or isinstance(getattr(stream, "buffer", None), io.BufferedWriter) and isinstance(
                getattr(stream.buffer, "raw", None), GuardedWriter):
            continue
        try:
            if stream.fileno() != fd:
                continue
            stream.flush()
        except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
            continue
        setattr(sys, name, _guarded(stream, fd))


def silence() -> None:
    """After a closed pipe: whatever is still buffered goes to /dev/null (the final flush stays quiet)."""
    reader_gone(None)
