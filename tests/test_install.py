"""A regular install works: the wheel is built, installed into a fresh venv and run outside the source tree.

The editable install of the test venv hides packaging mistakes (a subpackage missing from the wheel, robots
that are not package data). So the sources are copied to a temporary directory, a wheel is built there
without build isolation (offline), and installed with ``--no-deps`` into a new venv that sees the test venv's
dependencies through a ``.pth`` line (which does not run the editable finder of the test venv: ``.pth`` files
in an added directory are not processed). Then the console script and the library run from another directory.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _run(cmd, cwd, env, timeout=300) -> subprocess.CompletedProcess:
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{cmd}: exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    return r


pytestmark = pytest.mark.wheel


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    pytest.importorskip("setuptools", minversion="68")
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    src.mkdir()
    shutil.copytree(REPO / "screwcli", src / "screwcli", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    shutil.copytree(REPO / "robots", src / "robots", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(REPO / name, src / name)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env |= {"PIP_DISABLE_PIP_VERSION_CHECK": "1", "NO_COLOR": "1"}
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", tmp / "dist",
          src], cwd=tmp, env=env)
    (wheel,) = (tmp / "dist").glob("screw-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp, env=env)
    python = venv / "bin" / "python"
    purelib = _run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], tmp, env).stdout.strip()
    Path(purelib, "test-venv-dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    _run([sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps", "--no-index", wheel],
         cwd=tmp, env=env)
    work = tmp / "elsewhere"
    work.mkdir()
    return {"wheel": wheel, "venv": venv, "python": python, "screw": venv / "bin" / "screw", "cwd": work,
            "env": env}


def test_the_wheel_holds_every_module_and_the_bundled_robots(installed):
    names = set(zipfile.ZipFile(installed["wheel"]).namelist())
    sources = {p.relative_to(REPO).as_posix() for p in (REPO / "screwcli").rglob("*.py")}
    assert sources - names == set(), "modules missing from the wheel"
    data = {f"screwcli/robots_data/{p.name}" for p in (REPO / "robots").iterdir() if p.suffix in (".urdf", ".toml")}
    assert data and data - names == set(), "bundled robots missing from the wheel"
    assert "screwcli/py.typed" in names  # PEP 561: type checkers read the installed package's annotations


def test_the_version_has_one_source(installed):
    """pyproject.toml reads screwcli.__version__ (dynamic): the wheel's metadata and screw --version agree."""
    import screwcli

    wheel = zipfile.ZipFile(installed["wheel"])
    (metadata,) = [n for n in wheel.namelist() if n.endswith(".dist-info/METADATA")]
    assert f"Version: {screwcli.__version__}" in wheel.read(metadata).decode().splitlines()
    assert f"screw-{screwcli.__version__}-" in installed["wheel"].name
    out = _run([installed["screw"], "--version"], installed["cwd"], installed["env"]).stdout
    assert out.strip() == f"screw, version {screwcli.__version__}"


def test_the_installed_console_script_runs_outside_the_source_tree(installed):
    screw, cwd, env = installed["screw"], installed["cwd"], installed["env"]
    assert "Commands:" in _run([screw, "--help"], cwd, env).stdout
    fk = json.loads(_run([screw, "fk", "panda", "--home", "--json"], cwd, env).stdout)
    assert fk["robot"] == "panda" and len(fk["q"]) == 7
    info = json.loads(_run([screw, "info", "elbow", "--json"], cwd, env).stdout)  # a bundled robot: package data
    assert info["joints"] == ["waist", "shoulder", "elbow", "wrist1", "wrist2", "wrist3"]
    names = {r["name"] for r in json.loads(_run([screw, "robots", "--json"], cwd, env).stdout)["robots"]}
    assert {"scara", "elbow", "stanford", "planar_2r", "collinear_2r", "ur5", "panda"} <= names
    r = subprocess.run([str(screw), "singular", "collinear_2r", "0", "0"], cwd=cwd, env=env, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 1 and "singular" in r.stdout
    r = subprocess.run([str(screw), "fk", "no-such-robot"], cwd=cwd, env=env, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and r.stderr.startswith("screw: error: ") and "this is a bug" not in r.stderr


def test_the_installed_library_is_the_wheel_not_the_checkout(installed):
    code = """
import numpy as np, screwcli
from screwcli.analysis import singularity
chain = screwcli.load("scara")
print(screwcli.__file__)
print(chain.n, bool(singularity.analyze(chain, np.zeros(chain.n)).singular))
"""
    out = _run([installed["python"], "-c", code], installed["cwd"], installed["env"]).stdout.splitlines()
    assert Path(out[0]).is_relative_to(installed["venv"]), out[0]
    assert out[1] == "4 True"  # the SCARA at home: its axes are parallel
