"""``screw``, the console script, and ``python -m screwcli``.

SIGINT is noted from the first line of our code on: the command line's own handlers come with
``screwcli.cli`` (click and the command group), and a Ctrl-C while those are imported must still end the run
with one line and exit code 130, not a traceback.
"""

from __future__ import annotations

import signal

_early: list[int] = []


def _note(signum, frame) -> None:
    _early.append(signum)


def main():
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _note)
    from .cli import main as run

    return run(_early)  # the list itself: it is read after the command line's own handlers are installed


if __name__ == "__main__":
    main()
