"""Critical sections: code that a signal must not cut, named where it runs.

The command line's handlers (screwcli/cli/__init__.py) end the run on SIGINT, SIGTERM or SIGHUP by raising
an exception in the main thread, wherever it is. A few stretches of code must not be cut that way; each is
wrapped in :func:`critical`. Today there is one kind: importing trimesh (screwcli/visual/, the meshes of
``screw check --meshes`` and ``screw draw --visual``), whose ``__init__`` runs ``try: from . import voxel``
``except BaseException``: an exception raised there is swallowed, and the run would go on as if no signal had
come. A signal that arrives inside a critical section is held and delivered again as the outermost section
ends, so it ends the run there. Kinematics has no critical section: it writes no file and imports nothing that
swallows exceptions.

Only the main thread's sections count (signal handlers run there). Without the command line's handlers (the
library used from Python), :func:`critical` changes nothing.
"""

from __future__ import annotations

import contextlib
import signal
import threading

_depth = 0
_held: list[int] = []


def holding(signum: int) -> bool:
    """Called by a signal handler: hold ``signum`` (and return True) when a critical section is running."""
    if _depth and threading.current_thread() is threading.main_thread():
        if signum not in _held:
            _held.append(signum)
        return True
    return False


@contextlib.contextmanager
def critical():
    """Run the block whole: a signal that arrives meanwhile is delivered again when the outermost block ends."""
    global _depth
    main = threading.current_thread() is threading.main_thread()
    if main:
        _depth += 1
    try:
        yield
    finally:
        if main:
            _depth -= 1
            if not _depth and _held:
                held = _held[0]
                _held.clear()
                signal.raise_signal(held)
