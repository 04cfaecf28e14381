"""The start-up of the commands that evaluate one configuration (#19): what they do not import, and the plain
writer that lets them print rich's tables without rich.

The time itself is measured by tests/benchmarks/bench_startup.py (a program: tests never fail on time); these
tests keep the reasons for it from regressing silently. A module list is read from ``sys.modules`` at exit (not
from ``-X importtime``, which does not report modules imported through ``importlib.import_module``, as the
command modules and the deferred ones are).
"""

from __future__ import annotations

import io
import itertools
import os
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console

import screwcli
from screwcli.analysis.scan import Measure
from screwcli.cli import results
from screwcli.cli.render import plain, table
from screwcli.cli.render.table import TableRenderer
from screwcli.model import robots

# What a warm `screw fk` (and jacobian, singular) never imports: the table's rich (a pipe gets the plain writer),
# the inverse kinematics, xacro for a URDF without xacro, the meshes' yourdfpy and trimesh, the cluster's dask.
NEVER = ("rich", "yourdfpy", "trimesh", "dask", "distributed", "screwcli.kinematics.analytic",
         "screwcli.kinematics.families_small", "screwcli.kinematics.families6r", "screwcli.kinematics.ik",
         "screwcli.kinematics.subproblems", "screwcli.kinematics.search", "screwcli.model.xacro",
         "screwcli.model.packages", "screwcli.analysis.scan")
NOT_FOR_A_PATH = ("screwcli.model.robots", "tomllib")  # a URDF path needs no names table
Q = ["0", "-1.57", "1.2", "0", "0", "0"]

_RUN = """
import atexit, sys
listing = sys.argv.pop()
atexit.register(lambda: open(listing, "w").write("\\n".join(sorted(sys.modules))))
sys.argv = ["screw", *sys.argv[1:]]
from screwcli.__main__ import main
main()
"""


def _env(**set_) -> dict[str, str]:
    """This environment without the variables that ask for colour (or say that there is none), plus ``set_``."""
    env = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "FORCE_COLOR", "TTY_COMPATIBLE")}
    return {**env, "COLUMNS": "80", **set_}


def _modules(args, tmp_path, env) -> tuple[subprocess.CompletedProcess, set[str]]:
    """Run ``screw ARGS`` as the console script does, output to a pipe: its result and every module it imported."""
    listing = tmp_path / "modules.txt"
    r = subprocess.run([sys.executable, "-c", _RUN, *args, str(listing)], capture_output=True, text=True,
                       timeout=120, env=env, cwd=tmp_path, stdin=subprocess.DEVNULL)
    return r, set(listing.read_text().split())


def _ur5_copy(tmp_path) -> str:
    path = tmp_path / "arm.urdf"
    path.write_text(robots.resolve("ur5")[0].read_text())
    return str(path)


COMMANDS = [
    ["fk", "PATH", *Q],
    ["fk", "ur5", *Q],
    ["fk", "ur5", *Q, "--json"],
    ["jacobian", "PATH", *Q, "--frame", "body"],
    ["singular", "ur5", *Q],
]


@pytest.mark.parametrize("args", COMMANDS, ids=[" ".join(a[:1] + a[1:2] + a[8:]) for a in COMMANDS])
@pytest.mark.parametrize("colour", ["NO_COLOR", "piped"])
def test_one_configuration_imports_none_of_the_deferred_modules(args, colour, tmp_path):
    path = _ur5_copy(tmp_path)
    argv = [path if a == "PATH" else a for a in args]
    r, imported = _modules(argv, tmp_path, _env(**({"NO_COLOR": "1"} if colour == "NO_COLOR" else {})))
    assert r.returncode in (0, 1), r.stderr  # 1: singular's "singular"
    assert "screwcli.model.loader" in imported and "numpy" in imported  # the list is whole
    assert "g_st" in r.stdout or "vx" in r.stdout or "verdict" in r.stdout or r.stdout.startswith("{")
    unwanted = {m for m in imported if any(m == n or m.startswith(n + ".") for n in NEVER)}
    if "PATH" in args:
        unwanted |= {m for m in imported if m in NOT_FOR_A_PATH}
    assert unwanted == set()


def test_the_output_is_the_same_with_rich(tmp_path):
    """The plain writer's text is rich's, byte for byte, through the whole command (rich forced where the plain
    writer would write): the golden files check the same on tests/golden/cli_*."""
    path = _ur5_copy(tmp_path)
    for args in (["fk", path, *Q], ["jacobian", path, *Q], ["singular", "elbow", "0", "0", "0", "0", "0", "0"]):
        r, imported = _modules(args, tmp_path, _env())
        assert "rich" not in imported
        code = ("import sys; from screwcli.cli.render import table; table.plain_width = lambda file: None; "
                "sys.argv = ['screw', *sys.argv[1:]]; from screwcli.__main__ import main; main()")
        rich = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120,
                              env=_env(), stdin=subprocess.DEVNULL)
        assert rich.returncode == r.returncode
        assert r.stdout == rich.stdout and r.stdout.count("\n") > 10


# ---------------------------------------------------------------------------------------------- rich as the oracle
@pytest.fixture(scope="module")
def chains():
    return [screwcli.load(name) for name in ("ur5", "scara", "elbow", "planar_2r", "stanford", "collinear_2r")]


WORDS = ["a", "ee", "tool0", "base_link", "shoulder_pan_joint", "x" * 25, "j-1", "two words", "[bold]markup[/]",
         ":thumbs_up:"]
ODD = ["very_long_joint_name_" * 3, "é", "関節", "tab\there", "".join(map(chr, range(33, 127)))]


def _name(rng) -> str:
    """Mostly names the plain writer lays out; some it leaves to rich (too long, not ASCII, not printable)."""
    return rng.choice(WORDS) if rng.random() < 0.93 else rng.choice(ODD)


def _results(rng, chain):
    """An fk, jacobian or singular result of ``chain`` at a random configuration, under random names."""
    n = chain.n
    q = rng.choice([0.0, 1e-9, 1.0, 1e3]) * np.array([rng.uniform(-4, 4) for _ in range(n)])
    names = tuple(_name(rng) for _ in range(n)) if rng.random() < 0.6 else tuple(chain.joint_names)
    several = rng.random() < 0.2
    header = results.Header(_name(rng), _name(rng), _name(rng), names, tuple(chain.variable_kinds), several)
    batch = results.Batch(header, q[None], (), 0, True)
    out = []
    for _ in range(2 if several else 1):
        kind = rng.choice(["fk", "jacobian", "singular"])
        if kind == "fk":
            out.append(results.fk(chain, batch))
        elif kind == "jacobian":
            out.append(results.jacobian(chain, batch, rng.choice(["spatial", "body", "hybrid"])))
        else:
            measure = Measure.parse(rng.choice(["inverse_condition", "sigma_min:linear", "yoshikawa"]))
            out.append(results.singular(chain, batch, None, measure, rng.choice([None, 1e-3, 0.5])))
    return out


def _render(res, width: int, precision: int, deg: bool, monkeypatch, rich: bool) -> tuple[str, int]:
    """The renderer's text for ``res``, and how many times it printed with rich."""
    out = io.StringIO()
    printed = []
    with monkeypatch.context() as m:
        m.setenv("COLUMNS", str(width))
        m.delenv("FORCE_COLOR", raising=False)
        m.delenv("TTY_COMPATIBLE", raising=False)
        if rich:
            m.setattr(table, "plain_width", lambda file: None)
        m.setattr(TableRenderer, "print", lambda self, *t: printed.append(1) or real_print(self, *t))
        r = TableRenderer(out, precision=precision, deg=deg)
        for x in res:
            r.render(x)
        r.close()
    return out.getvalue(), len(printed)


real_print = TableRenderer.print


@pytest.mark.parametrize("seed", range(100))
def test_the_plain_writer_prints_what_rich_prints(seed, chains, monkeypatch):
    rng = random.Random(seed)
    chain = rng.choice(chains)
    res = _results(rng, chain)
    width, precision, deg = rng.choice([8, 40, 80, 100, 120, 200, 300]), rng.randrange(0, 9), rng.random() < 0.3
    text, fallbacks = _render(res, width, precision, deg, monkeypatch, rich=False)
    expected, _ = _render(res, width, precision, deg, monkeypatch, rich=True)
    assert text == expected


def test_the_plain_writer_is_used_where_it_can_be(chains, monkeypatch):
    """An ASCII chain that fits: no rich at all (the other test shows the text is rich's)."""
    for chain in chains:
        batch = results.Batch(results.Header.of(chain), np.full((1, chain.n), 0.3), (), 0, True)
        for res in (results.fk(chain, batch), results.jacobian(chain, batch, "spatial"),
                    results.singular(chain, batch, None, Measure())):
            text, fallbacks = _render([res], 100, 4, False, monkeypatch, rich=False)
            assert fallbacks == 0 and text.startswith(f"{chain.robot}: ")


@pytest.mark.parametrize("text", ["", "x", "a b", "x" * 80, "x" * 81, "é", "a\tb"])
def test_a_line_is_laid_out_as_rich_prints_it(text):
    console = Console(file=io.StringIO(), width=80, color_system=None, highlight=False, soft_wrap=False,
                      markup=False, emoji=False)
    laid = plain.lay_out([text], 80)
    with console.capture() as cap:
        console.print(text, crop=False)
    assert laid is None or laid == cap.get()
    assert (laid is None) == (len(text) > 80 or not (text.isascii() and text.isprintable()))


# ---------------------------------------------------------------------------------------------- the console's width
VARIABLES = {
    "COLUMNS": (None, "57", "0", "wide"),
    "LINES": (None, "20"),
    "TERM": (None, "xterm-256color", "dumb"),
    "FORCE_COLOR": (None, "", "1"),
    "TTY_COMPATIBLE": (None, "0", "1"),
    "NO_COLOR": (None, "1"),
}


def _streams():
    leader, follower = os.openpty()
    os.close(leader)
    latin = io.TextIOWrapper(io.BytesIO(), encoding="latin-1")
    return {"StringIO": io.StringIO(), "a terminal": open(follower, "w", encoding="utf-8"), "latin-1": latin}  # noqa: SIM115


def test_the_plain_width_is_the_width_of_richs_console(monkeypatch):
    """plain_width says rich's console would print no escapes (None otherwise) and how wide it would be."""
    streams = _streams()
    try:
        for values in itertools.product(*VARIABLES.values()):
            for name, value in zip(VARIABLES, values, strict=True):
                if value is None:
                    monkeypatch.delenv(name, raising=False)
                else:
                    monkeypatch.setenv(name, value)
            for kind, f in streams.items():
                # the table renderer's console (screwcli/cli/render/table.py)
                console = Console(file=f, highlight=False, soft_wrap=False, markup=False, emoji=False,
                                  color_system=None if os.environ.get("NO_COLOR") else "auto")
                plain_text = console.color_system is None and console.encoding.startswith("utf")
                expected = console.width if plain_text else None
                assert plain.plain_width(f) == expected, (kind, dict(zip(VARIABLES, values, strict=True)))
    finally:
        for f in streams.values():
            f.close()


def test_the_checkout_has_no_module_named_like_a_deferred_one():
    """NEVER names real modules (a renamed module would make the first test pass for nothing)."""
    package = Path(screwcli.__file__).parent
    for name in NEVER:
        if name.startswith("screwcli."):
            assert (package / (name.removeprefix("screwcli.").replace(".", "/") + ".py")).is_file(), name


# ---------------------------------------------------------------------------------------------- the collector
def test_the_console_script_collects_garbage_while_the_command_runs(tmp_path):
    """Off for the start-up only (screwcli/__main__.py): on, with the imports frozen, when the command runs."""
    code = ("import atexit, gc, sys\n"
            "from screwcli.cli.commands import fk\n"
            "run = fk.run\n"
            "def seen(*a, **k):\n"
            "    print('COLLECTING', gc.isenabled(), gc.get_freeze_count() > 1000, file=sys.stderr)\n"
            "    return run(*a, **k)\n"
            "fk.run = seen\n"
            "sys.argv = ['screw', 'fk', 'planar_2r', '0.1', '0.2', '--json']\n"
            "from screwcli.__main__ import main\n"
            "main()\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=_env(),
                       cwd=tmp_path, stdin=subprocess.DEVNULL)
    assert r.returncode == 0, r.stderr
    assert "COLLECTING True True" in r.stderr


def test_the_library_and_the_cli_in_a_process_leave_the_collector_alone():
    import gc

    from click.testing import CliRunner

    from screwcli.cli import cli

    frozen = gc.get_freeze_count()
    r = CliRunner().invoke(cli, ["fk", "planar_2r", "0.1", "0.2", "--json"])
    assert r.exit_code == 0 and gc.isenabled() and gc.get_freeze_count() == frozen
