"""The package's public surface: every name in ``__all__`` is reachable from ``import screwcli``, lazily."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import screwcli

PACKAGE = Path(screwcli.__file__).resolve().parent
REPO = PACKAGE.parent


def _fresh(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout


@pytest.mark.slow  # a real process
def test_import_is_cheap_and_every_name_resolves():
    out = _fresh(
        "import sys, screwcli\n"
        "before = sorted(m for m in ('numpy', 'yourdfpy', 'lxml', 'screwcli.model.loader') if m in sys.modules)\n"
        "missing = [n for n in screwcli.__all__ if getattr(screwcli, n, None) is None]\n"
        "print(before, missing)\n"
    )
    assert out.split() == ["[]", "[]"]


@pytest.mark.slow  # a real process
def test_a_load_imports_only_lxml_of_the_deferred_modules():
    """load() parses with lxml and needs neither yourdfpy nor urllib nor a thread pool (screwcli/_deferred.py)."""
    heavy = ("lxml", "yourdfpy", "urllib.request", "importlib.resources", "concurrent.futures")
    code = f"import sys, screwcli; screwcli.load('ur5'); print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "['lxml']"


def test_every_top_level_module_is_ground_floor():
    """Top-level modules are the ground floor (errors, constants, private helpers); the library is in folders."""
    files = {p.stem for p in PACKAGE.glob("*.py") if not p.stem.startswith("_")}
    assert files == {"errors", "constants"}, files


def test_the_functions_are_the_library_s():
    from screwcli.analysis import diff, export, scan, singularity, validate
    from screwcli.kinematics import engine, ik
    from screwcli.model import chain, multichain

    assert screwcli.check is validate.check and screwcli.CheckReport is validate.CheckReport
    assert screwcli.analyze is singularity.analyze and screwcli.SingularityReport is singularity.SingularityReport
    assert screwcli.scan is scan.scan and screwcli.ScanReport is scan.ScanReport
    assert screwcli.diff is diff.diff and screwcli.DiffReport is diff.DiffReport
    assert screwcli.modern_robotics is export.modern_robotics and screwcli.ModernRobotics is export.ModernRobotics
    assert screwcli.IKResult is ik.IKResult
    assert screwcli.Kinematics is engine.Kinematics and screwcli.Rates is engine.Rates
    assert screwcli.Chain is chain.Chain and screwcli.MultiChain is multichain.MultiChain


@pytest.mark.slow  # real processes
def test_scan_is_the_function_whatever_was_imported_first():
    """``screwcli.scan`` stays the function after ``import screwcli.analysis.scan`` (the module is set on
    ``screwcli.analysis``, never on ``screwcli``), so ``screwcli.scan(chain, samples)`` always works."""
    code = ("import screwcli.analysis.scan, screwcli.analysis.diff, screwcli\n"
            "print(callable(screwcli.scan) and not hasattr(screwcli.scan, '__path__'), "
            "type(screwcli.scan).__name__, type(screwcli.diff).__name__)")
    assert _fresh(code).split() == ["True", "function", "function"]
    report = screwcli.scan(screwcli.load("planar_2r"), 64, seed=1)
    assert isinstance(report, screwcli.ScanReport) and report.samples == 64


@pytest.mark.slow  # a real process each
@pytest.mark.parametrize("name", ["so3", "se3", "euler", "quaternion", "screws", "velocity"])
def test_the_math_modules_by_their_short_names(name):
    """``screwcli.so3``, ``from screwcli import so3`` and ``import screwcli.so3`` are all screwcli.lie.so3, the
    one module object, and ``import screwcli`` alone still imports no numpy."""
    code = (f"import sys, screwcli\n"
            f"cheap = 'numpy' not in sys.modules\n"
            f"import screwcli.{name} as a\n"
            f"from screwcli import {name} as b\n"
            f"import screwcli.lie.{name} as c\n"
            f"print(cheap, a is b is c is screwcli.{name} is sys.modules['screwcli.{name}'], c.__name__, "
            f"c.__spec__.name)")
    assert _fresh(code).split() == ["True", "True", f"screwcli.lie.{name}", f"screwcli.lie.{name}"]


def test_only_the_six_short_names_are_aliases():
    code = ("import screwcli\n"
            "try:\n    import screwcli.loader\nexcept ImportError as e:\n    print(type(e).__name__)\n")
    assert _fresh(code).split() == ["ModuleNotFoundError"]
    with pytest.raises(AttributeError, match="internal, screwcli.model.loader"):
        screwcli.loader  # noqa: B018


def test_dir_lists_the_surface():
    assert set(screwcli.__all__) <= set(dir(screwcli))
    assert "load" in dir(screwcli) and "_PUBLIC" not in screwcli.__all__


def test_unknown_names_are_attribute_errors():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        screwcli.nope  # noqa: B018
    assert not hasattr(screwcli, "cli_") and getattr(screwcli, "nope", 1) == 1


def test_all_is_the_table_and_the_math():
    from screwcli import _MATH, _PUBLIC

    assert sorted(screwcli.__all__) == sorted(["ScrewError", "__version__", "load", *_PUBLIC, *_MATH])


def test_a_chain_prints_as_one_line():
    assert repr(screwcli.load("ur5")) == "Chain('ur5': world -> tool0, 6 joints RRRRRR)"
    assert repr(screwcli.load("planar_2r")) == "Chain('planar_2r': base_link -> tool, 2 joints RR)"
    scara = screwcli.load("scara")
    kinds = "".join("P" if k == "prismatic" else "R" for k in scara.variable_kinds)
    assert "P" in kinds and repr(scara) == f"Chain('scara': {scara.base} -> {scara.tip}, {scara.n} joints {kinds})"
    feet = screwcli.load("solo12", leaves=True)
    assert repr(feet).startswith("MultiChain('solo': base_link -> FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT, 12 joints ")
    assert "\n" not in repr(feet) and "array" not in repr(feet)


def test_the_methods_show_their_keywords_in_help():
    """help(chain.ik) lists what it takes (no **options): every keyword of screwcli.kinematics.ik.solve, and the
    closed form's method, lock, sweep and decomposition_tol."""
    import inspect
    import pydoc

    from screwcli.kinematics import ik

    chain = screwcli.load("ur5")
    for method in (chain.ik, chain.fk, chain.jacobian, chain.evaluate, chain.resolved_rates):
        kinds = {p.kind for p in inspect.signature(method).parameters.values()}
        assert inspect.Parameter.VAR_KEYWORD not in kinds, method
    solve = set(inspect.signature(ik.solve).parameters) - {"chain"}
    closed = {"method", "lock", "sweep", "decomposition_tol"}  # the closed form's (docs/ik.md)
    assert set(inspect.signature(chain.ik).parameters) == solve | closed
    text = pydoc.render_doc(chain.ik, renderer=pydoc.plaintext)
    signature = text.splitlines()[2]  # "ik(self, target, q0=None, *, seed: 'int' = 0, ...)"
    for k in ("seed", "restarts", "tol", "max_iter", "position_only", "limits"):
        assert re.search(rf"\b{k}\b[^,]*=", signature), (k, signature)


def test_the_package_says_it_is_typed():
    assert (PACKAGE / "py.typed").is_file()


_OUTSIDE = [
    (re.compile(r"\.\./shared|/work/"), "a path outside the repository"),
    (re.compile(r"CONVENTIONS\.md"), "a file the repository does not have (docs/conventions.md is its own)"),
    (re.compile(r"\bthe seed\b|\bseed's\b|(?<=\s)\(seed[,;)]|\bSeed case"), "'the seed': cite MLS instead"),
]


def test_nothing_points_outside_the_repository():
    """The repository's documents and code cite MLS by section and docs/conventions.md, never texts it lacks."""
    files = [REPO / "README.md", REPO / "Makefile", REPO / "pyproject.toml", *sorted((REPO / "docs").rglob("*.md")),
             *sorted(PACKAGE.rglob("*.py")), *sorted((REPO / "tests").rglob("*.py"))]
    bad = []
    for path in files:
        if path == Path(__file__).resolve():
            continue
        text = path.read_text(encoding="utf-8")
        for pattern, why in _OUTSIDE:
            bad += [f"{path.relative_to(REPO)}: {m.group(0)!r}: {why}" for m in pattern.finditer(text)]
        # "the contract" must say which (docs/conventions.md, nearby), except in docs/conventions.md itself
        for m in re.finditer(r"\bcontract", text if path.name != "conventions.md" else ""):
            if "conventions.md" not in text[max(0, m.start() - 300) : m.end() + 300]:
                bad.append(f"{path.relative_to(REPO)}: 'contract' without saying where (docs/conventions.md)")
    assert not bad, "\n".join(bad)


# The two dotted names that are not paths: the old short name the moved-module error explains, a placeholder.
_NOT_PATHS = {("screwcli/__init__.py", "screwcli.loader"), ("screwcli/__init__.py", "screwcli.lie.NAME")}


def _resolves(name: str) -> bool:
    """``screwcli.a.b.c`` names something: each part an attribute (a public name, a method) or a module."""
    obj, parts = screwcli, name.split(".")
    for i, part in enumerate(parts[1:], 2):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            try:
                obj = importlib.import_module(".".join(parts[:i]))
            except ImportError:
                return False
    return True


def test_every_dotted_name_in_the_library_and_docs_resolves():
    """No docstring or page names a module path from before the move into folders (``screwcli.chain.Chain``,
    ``screwcli.scan.ScanReport``): a name is public (``screwcli.Chain``) or its module's (``screwcli.model.chain``)."""
    files = [*sorted(PACKAGE.rglob("*.py")), *sorted((REPO / "docs").rglob("*.md")), REPO / "README.md"]
    bad = []
    for path in files:
        for m in re.finditer(r"(?<![\w.])screwcli(?:\.[A-Za-z_]\w*)+", path.read_text(encoding="utf-8")):
            if (path.relative_to(REPO).as_posix(), m.group(0)) not in _NOT_PATHS and not _resolves(m.group(0)):
                bad.append(f"{path.relative_to(REPO)}: {m.group(0)}")
    assert not bad, "\n".join(bad)
