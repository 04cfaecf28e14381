"""``screw``, the console script, and ``python -m screwcli``.

SIGINT is noted from the first line of our code on: the command line's own handlers come with
``screwcli.cli`` (click and the command group), and a Ctrl-C while those are imported must still end the run
with one line and exit code 130, not a traceback.

The garbage collector is off while the command line and the command's module are imported, and on again, with
everything imported so far frozen out of its passes (``gc.freeze``), once the command is about to run
(:meth:`screwcli.cli.ScrewGroup.get_command`): collections over numpy's and click's objects, during the imports
and again as the interpreter exits, were ~20 ms of a ``screw fk`` (#19; they hold no garbage to speak of: a few
hundred objects of the imports are frozen with the rest).
"""

from __future__ import annotations

import gc
import signal

_early: list[int] = []


def _note(signum, frame) -> None:
    _early.append(signum)


def main():
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _note)
    collecting = gc.isenabled()
    gc.disable()
    from .cli import main as run

    # the list itself: it is read after the command line's own handlers are installed
    return run(_early, collect_from_the_command=collecting)


if __name__ == "__main__":
    main()
