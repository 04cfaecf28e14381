"""The model cache never serves a wrong chain: entries are checked against the request and the chain's invariants,
anything odd is rebuilt (never an error), files are opened safely, and an unsafe directory is not used."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import screwcli
from screwcli.model import cache, source

ROOT = Path(__file__).resolve().parent.parent
HOSTILE_TIMEOUT = 60  # seconds; a regression (an endless read, a hang) fails here instead of stalling the suite


def _entries(d: Path | None = None):
    return sorted((d or cache.directory()).glob("*.json"))


def _one_entry() -> Path:
    (entry,) = _entries()
    return entry


def _fresh(name="planar_2r", **kw):
    return screwcli.load(name, cache=False, **kw)


def _same(a, b) -> bool:
    return (a.robot == b.robot and a.joints == b.joints and a.joint_names == b.joint_names
            and np.array_equal(a.home, b.home) and np.array_equal(a.link_homes, b.link_homes))


def _digest(chain: dict) -> str:
    """The payload digest as the README defines it, computed here independently of the code under test."""
    return hashlib.sha256(json.dumps(chain, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _forge(entry: Path, edit) -> None:
    """Edit an entry's chain and keep every header field consistent, as a careful forger (or a bug) would."""
    d = json.loads(entry.read_text())
    edit(d["chain"])
    if "payload" in d:
        d["payload"] = _digest(d["chain"])
    entry.write_text(json.dumps(d))


# ---------------------------------------------------------------------------------------------- content checks
def test_another_robots_entry_under_this_name_is_not_served():
    screwcli.load("collinear_2r")
    other = _one_entry()
    planar = cache.key(source.read_source("planar_2r").digest, None, None, None, "planar_2r")
    target = other.with_name(f"{planar.name}.json")
    # the old format carried its own key: a forger rewrites it too
    target.write_text(other.read_text().replace(other.stem, planar.name))
    other.unlink()
    chain = screwcli.load("planar_2r")
    assert chain.robot == "planar_2r" and _same(chain, _fresh())


def _set_variable(c):
    c["joints"][0][6] = -1


def _scale_axis(c):
    c["joints"][0][2] = [0.0, 0.0, 2.0]


def _to_prismatic(c):
    c["joints"][0][1] = "prismatic"
    c["variable_kinds"][0] = "prismatic"


def _shear_home(c):
    c["home"][0][1] = 0.5


def _unknown_kind(c):
    c["joints"][0][1] = "helical"
    c["variable_kinds"][0] = "helical"


def _drop_limit(c):
    c["limits"].pop()


def _extra_name(c):
    c["joint_names"].append("ghost")


def _bool_variable(c):
    c["joints"][1][6] = True


def _move_point(c):
    c["joints"][1][3] = [9.0, 0.0, 0.0]


def _wrong_tip(c):
    c["tip"] = "base"


def _huge_number(c):
    c["joints"][0][8] = 1e308 * 10


@pytest.mark.parametrize(
    "edit",
    [_set_variable, _scale_axis, _to_prismatic, _shear_home, _unknown_kind, _drop_limit, _extra_name,
     _bool_variable, _move_point, _wrong_tip],
    ids=lambda f: f.__name__.strip("_"),
)
@pytest.mark.parametrize("consistent", [False, True], ids=["edited", "forged"])
def test_tampered_entry_is_rebuilt(edit, consistent):
    good = screwcli.load("planar_2r")
    entry = _one_entry()
    if consistent:
        _forge(entry, edit)
    else:
        d = json.loads(entry.read_text())
        edit(d["chain"])
        entry.write_text(json.dumps(d))
    chain = screwcli.load("planar_2r")
    assert _same(chain, good) and _same(chain, _fresh())
    assert screwcli.load("planar_2r", cache=False).n == 2
    chain.check_q([0.1, 0.2])


@pytest.mark.parametrize(
    "garbage",
    [
        b"[" * 100_000 + b"]" * 100_000,  # deeper than the JSON parser recurses
        b'{"format": 2, "chain": {"home": [[Infinity]]}}',
        b'{"format": 2, "chain": NaN}',
        b'{"a": ' + b"9" * 100_000 + b"}",  # more digits than int() takes
        b"\xff\xfe not utf-8",
        b'{"format": 2, "version": "0.1.0", "chain": []}',
    ],
    ids=["deep", "infinity", "nan", "long-int", "not-utf8", "wrong-types"],
)
def test_corrupt_entry_is_rebuilt_not_an_error(garbage):
    screwcli.load("planar_2r")
    entry = _one_entry()
    good = entry.read_bytes()
    entry.write_bytes(garbage)
    assert _same(screwcli.load("planar_2r"), _fresh())
    assert entry.read_bytes() == good


def test_entry_records_what_it_was_built_from():
    screwcli.load("planar_2r", tip="link2")
    d = json.loads(_one_entry().read_text())
    urdf = (ROOT / "robots" / "planar_2r.urdf").read_bytes()
    assert d["urdf"] == hashlib.sha256(urdf).hexdigest()
    assert d["request"][:2] == [None, "link2"]
    assert d["payload"] == _digest(d["chain"])
    assert len(d["code"]) == 64


def test_non_finite_chain_is_never_written(monkeypatch):
    monkeypatch.setattr(screwcli.model.chain.Chain, "to_dict", lambda self: {"home": [[float("inf")]]})
    screwcli.load("planar_2r")
    assert _entries() == []


# ---------------------------------------------------------------------------------------------- files
def _run(code: str, cache_dir: Path, timeout=HOSTILE_TIMEOUT, memory=3 << 30):
    """Run ``code`` in a fresh interpreter with an address-space limit, so an endless read fails fast."""
    def limit():
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

    env = dict(os.environ, SCREW_CACHE_DIR=str(cache_dir))
    env.pop("SCREW_NO_CACHE", None)
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=timeout,
                          preexec_fn=limit)


LOAD = "import screwcli; c = screwcli.load('planar_2r'); print(c.robot, c.n)"


def _entry_path(tmp_path) -> Path:
    r = _run(LOAD, tmp_path)
    assert r.returncode == 0, r.stderr
    (entry,) = _entries(tmp_path)
    return entry


def test_entry_symlinked_to_dev_zero_is_rebuilt(tmp_path):
    entry = _entry_path(tmp_path)
    entry.unlink()
    entry.symlink_to("/dev/zero")
    r = _run(LOAD, tmp_path)
    assert (r.returncode, r.stdout.strip(), r.stderr) == (0, "planar_2r 2", "")
    assert entry.is_file() and not entry.is_symlink()  # replaced by a real entry, /dev/zero untouched


def test_entry_symlinked_to_a_good_entry_is_not_followed(tmp_path):
    entry = _entry_path(tmp_path)
    real = tmp_path / "elsewhere.json"
    entry.rename(real)
    entry.symlink_to(real)
    r = _run("import screwcli.model.source as s, screwcli.model.cache as c; "
             "k = c.key(s.read_source('planar_2r').digest, "
             "None, None, None, 'planar_2r'); print(c.get(k))", tmp_path)
    assert r.stdout.strip() == "None", r.stderr


def test_entry_that_is_a_fifo_never_hangs(tmp_path):
    entry = _entry_path(tmp_path)
    entry.unlink()
    os.mkfifo(entry)
    r = _run(LOAD, tmp_path, timeout=HOSTILE_TIMEOUT)
    assert (r.returncode, r.stdout.strip()) == (0, "planar_2r 2"), r.stderr


def test_huge_entry_is_not_read(tmp_path, monkeypatch):
    screwcli.load("planar_2r")
    entry = _one_entry()
    with open(entry, "r+b") as f:
        f.truncate(cache.MAX_ENTRY + 1)  # sparse: no disk is filled
    assert _same(screwcli.load("planar_2r"), _fresh())


# ---------------------------------------------------------------------------------------------- the directory
def _load_warns(n_warnings: int) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(2):
            assert _same(screwcli.load("planar_2r"), _fresh())
    got = [w for w in caught if issubclass(w.category, cache.CacheWarning)]
    assert len(got) == n_warnings, [str(w.message) for w in got]


@pytest.fixture
def fresh_trust(monkeypatch):
    monkeypatch.setattr(cache, "_warned", set())
    monkeypatch.setattr(cache, "_trusted", set())


def test_cache_directory_that_is_a_symlink_is_not_followed(tmp_path, monkeypatch, fresh_trust):
    target = tmp_path / "etc"
    target.mkdir(mode=0o700)
    link = tmp_path / "cache"
    link.symlink_to(target)
    monkeypatch.setenv("SCREW_CACHE_DIR", str(link))
    _load_warns(1)
    assert list(target.iterdir()) == []


def test_cache_directory_writable_by_others_is_not_used(tmp_path, monkeypatch, fresh_trust):
    d = tmp_path / "cache"
    d.mkdir()
    d.chmod(0o777)
    monkeypatch.setenv("SCREW_CACHE_DIR", str(d))
    _load_warns(1)
    assert list(d.iterdir()) == []
    d.chmod(0o775)
    monkeypatch.setattr(cache, "_warned", set())
    _load_warns(1)
    assert list(d.iterdir()) == []


def test_cache_directory_below_a_world_writable_one_is_not_used(tmp_path, monkeypatch, fresh_trust):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)  # anyone could rename our directory away and put their own in its place
    monkeypatch.setenv("SCREW_CACHE_DIR", str(shared / "cache"))
    (shared / "cache").mkdir(mode=0o700)
    _load_warns(1)
    assert _entries(shared / "cache") == []
    shared.chmod(0o1777)  # sticky, as /tmp: only the owner may rename it
    monkeypatch.setattr(cache, "_warned", set())
    _load_warns(0)
    assert len(_entries(shared / "cache")) == 1


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="needs root to give a directory away")
def test_cache_directory_of_another_user_is_not_used(tmp_path, monkeypatch, fresh_trust):
    d = tmp_path / "cache"
    d.mkdir(mode=0o700)
    os.chown(d, 65534, 65534)
    monkeypatch.setenv("SCREW_CACHE_DIR", str(d))
    _load_warns(1)
    assert list(d.iterdir()) == []


def test_new_cache_directory_is_private(tmp_path, monkeypatch, fresh_trust):
    d = tmp_path / "new" / "screw"
    monkeypatch.setenv("SCREW_CACHE_DIR", str(d))
    _load_warns(0)
    assert stat.S_IMODE(d.stat().st_mode) == 0o700 and len(_entries(d)) == 1
    assert stat.S_IMODE(_entries(d)[0].stat().st_mode) == 0o600


def test_cli_warns_once_in_one_line(tmp_path):
    d = tmp_path / "cache"
    d.mkdir()
    d.chmod(0o777)
    env = dict(os.environ, SCREW_CACHE_DIR=str(d), NO_COLOR="1")
    env.pop("SCREW_NO_CACHE", None)
    r = subprocess.run([str(Path(sys.executable).parent / "screw"), "fk", "planar_2r", "0", "0", "--json"],
                       env=env, capture_output=True, text=True, timeout=HOSTILE_TIMEOUT)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("screw: warning: model cache ") and "writable" in lines[0]


# ---------------------------------------------------------------------------------------------- the code digest
def test_editing_the_loader_misses_every_old_entry(tmp_path):
    pkg = tmp_path / "src" / "screwcli"
    shutil.copytree(ROOT / "screwcli", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(tmp_path / "src"), SCREW_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("SCREW_NO_CACHE", None)
    code = f"import screwcli; assert screwcli.__file__.startswith({str(pkg)!r}); screwcli.load('planar_2r')"

    def run():
        subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=HOSTILE_TIMEOUT, cwd=tmp_path)
        return {p.name for p in (tmp_path / "cache").glob("*.json")}

    first = run()
    assert run() == first and len(first) == 1
    with open(pkg / "model" / "loader.py", "a") as f:
        f.write("\n# an edit\n")
    second = run()
    assert len(second) == 2 and first < second
