"""The package's public surface: every name in ``__all__`` is reachable from ``import screwcli``, lazily."""

from __future__ import annotations

import os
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


def test_import_is_cheap_and_every_name_resolves():
    out = _fresh(
        "import sys, screwcli\n"
        "before = sorted(m for m in ('numpy', 'yourdfpy', 'lxml', 'screwcli.model.loader') if m in sys.modules)\n"
        "missing = [n for n in screwcli.__all__ if getattr(screwcli, n, None) is None]\n"
        "print(before, missing)\n"
    )
    assert out.split() == ["[]", "[]"]


def test_a_warm_load_imports_none_of_the_deferred_modules(tmp_path):
    """Served by the model cache, load() needs neither lxml nor yourdfpy nor urllib (screwcli/_deferred.py)."""
    env = {**os.environ, "SCREW_CACHE_DIR": str(tmp_path)}
    heavy = ("lxml", "yourdfpy", "urllib.request", "importlib.resources", "concurrent.futures")
    code = f"import sys, screwcli; screwcli.load('ur5'); print(sorted(m for m in {heavy} if m in sys.modules))"
    cold = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True).stdout
    warm = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True).stdout
    assert "lxml" in cold and "yourdfpy" not in cold and warm.strip() == "[]"


def test_every_public_module_is_listed():
    """A new module of the library is part of the surface: add it to _MODULES in screwcli/__init__.py."""
    files = {p.stem for p in PACKAGE.glob("*.py") if not p.stem.startswith("_")}
    assert files <= set(screwcli.__all__), sorted(files - set(screwcli.__all__))


def test_the_functions_are_the_library_s():
    from screwcli import scan, singularity, validate

    assert screwcli.check is validate.check
    assert screwcli.analyze is singularity.analyze
    assert callable(scan.scan) and screwcli.analysis.scan is scan  # a module: its function is scan.scan
    assert screwcli.model.robots.entries()
    assert screwcli.Chain is screwcli.model.chain.Chain


def test_dir_lists_the_surface():
    assert set(screwcli.__all__) <= set(dir(screwcli))
    assert "load" in dir(screwcli) and "_FUNCTIONS" not in screwcli.__all__


def test_unknown_names_are_attribute_errors():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        screwcli.nope  # noqa: B018
    assert not hasattr(screwcli, "cli_") and getattr(screwcli, "nope", 1) == 1


def test_all_is_the_two_tables():
    from screwcli import _FUNCTIONS, _MODULES

    # "kinematics" is the folder of that name (its engine was the module "kinematics" before the layers were folders)
    expected = ["ScrewError", "__version__", "load", "kinematics", *_FUNCTIONS, *_MODULES]
    assert sorted(screwcli.__all__) == sorted(expected)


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
