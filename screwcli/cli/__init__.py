"""The ``screw`` command line: parse, call the library, render. No mathematics here.

Every failure reaches the user as one line on standard error, ``screw: error: ...``, and exit code 2 (bad
usage or bad input); exit code 1 is kept for a "no" answer (``check`` found errors, ``singular`` found a
singularity). ``--debug`` (or ``SCREW_DEBUG=1``) shows the traceback of an unexpected error.
"""

from __future__ import annotations

import errno
import gc
import importlib
import os
import signal
import sys
import threading

import click

from .. import __version__, _interrupts
from ..errors import ScrewError
from . import streams
from .messages import error, flag_words, warn
from .streams import BROKEN_PIPE

USAGE = 2  # exit code for bad usage or bad input
INTERRUPTED = 130  # 128 + SIGINT, as shells report it
_CANNOT_WRITE = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EBADF)  # output that cannot be written


class _BrokenPipe(Exception):
    """Standard output was closed by its reader; raised past click (which would exit 1)."""


def _debugging(args) -> bool:
    if os.environ.get("SCREW_DEBUG", "").strip().lower() not in ("", "0", "false", "no"):
        return True
    args = list(args)
    return "--debug" in (args[: args.index("--")] if "--" in args else args)


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


# The commands, in the order of docs/conventions.md: name -> (module of screwcli.cli, its one-line help).
#
# This is the one place where the CLI defers imports. A command's module imports what it needs (numpy, the
# library) at its top and is imported only when that command runs or shows its own --help, so `screw --help`
# and a warm `screw fk` import nothing they do not use. The one-line help is the first line of the command's
# docstring (tests/test_cli_help.py checks they agree), so the group lists the commands without importing them.
# A new command: a module in cli/commands/ defining a click command of the same name, and one line here.
COMMANDS: dict[str, tuple[str, str]] = {
    "robots": ("commands.robots", "List the robot names that ROBOT accepts."),
    "info": ("commands.info", "Show the chain: joints, twists, screws, limits, g_st(0), link tree."),
    "check": ("commands.check", "Validate URDF or xacro files for CI: exit 0 when clean, 1 on errors."),
    "fk": ("commands.fk", "Forward kinematics: the tool pose g_st(q)."),
    "jacobian": ("commands.jacobian", "The 6 x n manipulator Jacobian at Q."),
    "singular": ("commands.singular", "Is the chain singular at Q? Exit 0 if regular, 1 if singular or near-singular."),
    "scan": ("commands.scan", "Scan the workspace: how often and where the robot is singular or near it."),
    "diff": ("commands.diff", "Compare the kinematics of two URDFs: exit 0 if the same, 1 if they differ."),
    "ik": ("commands.ik", "Inverse kinematics: joint values that put the tool at a pose."),
    "draw": ("commands.draw", "Draw the chain at Q in 3-D: links, joint axes, base and tool frames."),
    "export": ("commands.export", "Slist, Blist and M for Modern Robotics (Lynch & Park)."),
}


class ScrewGroup(click.Group):
    """A click group that loads its commands lazily (:data:`COMMANDS`) and turns every error into one line on
    stderr and an exit code of docs/conventions.md."""

    def __init__(self, *args, lazy: dict[str, tuple[str, str]] | None = None, **kw):
        super().__init__(*args, **kw)
        self.lazy = dict(lazy or {})

    def list_commands(self, ctx):
        return [*self.lazy, *(name for name in self.commands if name not in self.lazy)]  # docs/conventions.md's order

    def get_command(self, ctx, name):
        if name not in self.commands and name in self.lazy:
            module = importlib.import_module(f".{self.lazy[name][0]}", __name__)
            self.add_command(getattr(module, name), name)
            if _state["collect"]:  # the console script's start-up is over (screwcli/__main__.py)
                _state["collect"] = False
                gc.freeze()
                gc.enable()
        return super().get_command(ctx, name)

    def invoke(self, ctx):
        try:
            rv = super().invoke(ctx)
            sys.stdout.flush()  # a broken pipe shows here, not at exit
            return rv
        except BrokenPipeError:
            raise _BrokenPipe() from None

    def format_commands(self, ctx, formatter):
        """The command list of ``screw --help``, from :data:`COMMANDS` (no command module is imported)."""
        rows = [(name, help_) for name, (_, help_) in self.lazy.items()]
        rows += [(name, cmd.get_short_help_str(80)) for name, cmd in self.commands.items() if name not in self.lazy]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        args = sys.argv[1:] if args is None else list(args)
        args = args or ["--help"]  # a bare `screw` prints the help, exit 0
        if args[0] == "help":  # `screw help [CMD]`: the group's help or CMD's (not a command: no ROBOT, no options)
            args = [*args[1:2], "--help"]
        try:
            rv = super().main(args, prog_name or "screw", complete_var, standalone_mode=False, **extra)
            code = rv if isinstance(rv, int) else 0
        except click.UsageError as e:
            hint = f"; see '{e.ctx.command_path} --help'" if e.ctx is not None else ""
            code = _fail(f"{_one_line(e.format_message()).rstrip('.')}{hint}", USAGE)
        except click.ClickException as e:
            code = _fail(_one_line(e.format_message()), USAGE)
        except ScrewError as e:
            if _debugging(args):
                _traceback()
            code = _fail(_one_line(flag_words(str(e), getattr(e, "param", None))), USAGE)
        except click.Abort:
            code = _fail("interrupted", INTERRUPTED)
        except _BrokenPipe:
            code = _quiet_broken_pipe()
        except Exception as e:
            if isinstance(e, OSError) and e.errno in _CANNOT_WRITE:  # a full disk, /dev/full: not a bug of ours
                _quiet_broken_pipe()  # what is still buffered must not fail again in the final flush
                why = ("standard output is not open for writing (closed, or opened read-only): redirect it "
                       "(> /dev/null) instead" if e.errno == errno.EBADF else e.strerror or e)
                code = _fail(f"cannot write the output: {why}", USAGE)
            elif _debugging(args):
                _traceback()
                code = _fail(f"unexpected {type(e).__name__}: {_one_line(e)} (this is a bug)", USAGE)
            else:
                code = _fail(f"unexpected {type(e).__name__}: {_one_line(e)} (this is a bug; re-run with --debug "
                             "for the traceback)", USAGE)
        if standalone_mode:
            sys.exit(code)
        return code


def _quiet_broken_pipe() -> int:
    """Exit as ``yes | head -1`` does: no message, 141; stdout goes to /dev/null so the final flush is silent."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # no file descriptor (a test's captured stream)
        pass
    return BROKEN_PIPE


def _traceback() -> None:
    import traceback  # only for a bug: every command's start-up goes without it

    traceback.print_exc()


def _fail(message: str, code: int) -> int:
    error(message)
    return code


@click.group("screw", cls=ScrewGroup, lazy=COMMANDS, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="screw")
@click.option("--debug", is_flag=True, help="Show a traceback on errors (as every command's --debug).")
def cli(debug):
    """Kinematics of a URDF robot by the product of exponentials (Murray, Li & Sastry).

    ROBOT is a URDF path, - for standard input, or a name from `screw robots`. Exit codes: 0 success,
    1 the answer is "no" (check found errors, singular found a singular or near-singular configuration,
    scan --fail-above exceeded, ik left a target unsolved, diff found a difference), 2 bad usage or bad input,
    130 interrupted, 141 standard output closed by its reader (| head). Test for 1, not with ||, which fires on
    2 too.
    `screw help CMD` (or `screw CMD --help`) shows a command's options and examples.

    \b
    Example:
      screw fk panda 0 -0.785 0 -2.356 0 1.571 0.785
      screw singular ur5 0 -1.57 1.2 0 0 0; [ $? -eq 1 ] && echo singular
    """


# ---------------------------------------------------------------------------------------------- signals
class Interrupted(BaseException):
    """SIGINT, SIGTERM or SIGHUP, raised by :func:`main`'s handlers in the main thread where the signal arrives.

    Not a KeyboardInterrupt: click would print a blank line for that, and it is not an Exception, so no
    ``except Exception`` on the way up swallows it. ``finally`` blocks run as it passes. Inside a critical
    section (:func:`screwcli._interrupts.critical`: importing trimesh, whose import swallows any exception) the
    signal is held and raised as the section ends.
    """

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


_CAUGHT = tuple(getattr(signal, s) for s in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, s))
# pending: the signal raised and not yet ended the run; collect: turn the garbage collector on as the command runs
_state: dict = {"raised": False, "pending": None, "collect": False}


def _on_signal(signum, frame) -> None:
    if _state["raised"] or _interrupts.holding(signum):  # on the way out already, or in a critical section
        return
    _state["raised"] = True
    _state["pending"] = signum
    raise Interrupted(signum)


def _on_unraisable(unraisable) -> None:
    """An :class:`Interrupted` raised where Python cannot pass it on (a ``__del__``, a weakref callback, a
    garbage collection that runs as the signal arrives) is printed as "Exception ignored" and dropped, and the
    run would go on to exit 0. It is raised again instead, a moment later, by a timer whose handler runs once
    the finalizer's caller resumes (again, should that land in a finalizer too). Anything else goes to
    Python's own hook."""
    if not isinstance(unraisable.exc_value, Interrupted):
        sys.__unraisablehook__(unraisable)
        return
    _state["raised"] = False
    if hasattr(signal, "setitimer"):
        signal.signal(signal.SIGALRM, _on_alarm)
        signal.setitimer(signal.ITIMER_REAL, 0.001)


def _on_alarm(signum, frame) -> None:
    if _state["pending"] is not None:
        _on_signal(_state["pending"], frame)


def install_signal_handlers() -> None:
    """SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (see there); main thread only."""
    if threading.current_thread() is not threading.main_thread():
        return
    sys.unraisablehook = _on_unraisable
    for s in _CAUGHT:
        if signal.getsignal(s) is not signal.SIG_IGN:  # nohup's SIGHUP stays ignored
            signal.signal(s, _on_signal)


def _exit_for(signum: int):
    """Leave as the signal asks: SIGINT with one line and exit code 130, SIGTERM and SIGHUP by the signal itself
    (a shell reports 143 and 129), as any process that cleans up and then lets the signal kill it."""
    if signum == signal.SIGINT:
        error("interrupted")
        sys.exit(INTERRUPTED)
    _flush()
    signal.signal(signum, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signum})
    os.kill(os.getpid(), signum)
    sys.exit(128 + signum)  # not reached where the signal kills


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A library warning as one line, like every other message."""
    warn(_one_line(message))


def escape_unencodable(stream) -> None:
    """Characters that ``stream``'s encoding lacks (CJK names under ``PYTHONIOENCODING=latin-1``) are written as
    ``\\uXXXX`` escapes instead of failing the run; JSON switches to its own ``\\u`` escapes there
    (:func:`screwcli.cli.render.jsonout.dumps`), so it stays the same data."""
    if stream is not None and getattr(stream, "errors", None) == "strict" and hasattr(stream, "reconfigure"):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (OSError, ValueError):
            pass


def main(pending=None, *, collect_from_the_command: bool = False):
    """The console script. ``pending``: the signals that arrived before our handlers were installed, a signal
    number or the list that the early handler of screwcli/__main__.py appends to; the list is read once ours
    are installed, so that a signal arriving in between is not lost. ``collect_from_the_command``: the garbage
    collector, off for the start-up, is turned on once the command's module is imported (screwcli/__main__.py)."""
    import warnings

    _state["collect"] = collect_from_the_command

    warnings.showwarning = _show_warning
    escape_unencodable(sys.stdout)  # standard error escapes already (Python's default for it)
    early = pending if isinstance(pending, list) else [] if pending is None else [pending]
    try:
        try:
            install_signal_handlers()  # (inside: a signal taken as they are installed is handled below)
            if early:
                raise Interrupted(early[0])
            if sys.stdout is None:  # started with >&-: every answer would vanish with exit code 0
                sys.exit(_fail("standard output is closed; redirect it (> /dev/null) instead of closing it", USAGE))
            streams.guard()  # every byte printed passes here: a reader that goes away is exit 141 (streams.py)
            try:
                cli()
            finally:
                _flush()  # what is still buffered meets a closed pipe here, not in the interpreter's exit
        finally:
            _state["raised"] = True  # a signal during the interpreter's exit changes nothing any more
            if _state["pending"] is not None:  # raised, and swallowed on the way (an ``except BaseException``)
                raise Interrupted(_state["pending"])
    except Interrupted as e:
        _exit_for(e.signum)
    except (streams.ReaderGone, SystemExit):
        if not streams.state["broken"]:
            raise
    if streams.state["broken"]:  # whatever exit code the run chose: a closed pipe is not a "no"
        sys.exit(BROKEN_PIPE)


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError, streams.ReaderGone):
            pass
