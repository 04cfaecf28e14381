"""screw ik's closed form from the command line, in a real subprocess at 80 columns: --all with branch labels,
--lock on the Panda, the bad --lock values refused with exit 2; screw info's IK family, in the table and JSON."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import screwcli

pytestmark = pytest.mark.slow  # every case is a real process (make test-fast leaves it out)


def screw(*args, columns=80):
    env = {**os.environ, "COLUMNS": str(columns)}
    return subprocess.run([sys.executable, "-m", "screwcli", *map(str, args)], capture_output=True, text=True,
                          env=env, check=False, timeout=120)


def numbers(a):
    return [repr(float(x)) for x in np.ravel(a)]


def test_all_lists_the_closed_form_branches_within_80_columns():
    ur5 = screwcli.load("ur5_limited")
    q = np.array([0.3, -1.2, 1.4, -0.5, 0.8, 0.2])
    r = screw("ik", "ur5_limited", "--matrix", *numbers(ur5.fk(q)), "--all", "--unique")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert max(len(x) for x in lines) <= 80
    assert "8 closed-form solutions within the limits" in r.stdout
    for label in ("shoulder+ wrist+ elbow+", "shoulder- wrist- elbow-"):
        assert label in r.stdout
    js = screw("ik", "ur5_limited", "--matrix", *numbers(ur5.fk(q)), "--all", "--unique", "--json")
    rows = [json.loads(x) for x in js.stdout.splitlines()]
    assert len(rows) == 8 and {o["method"] for o in rows} == {"analytic"}
    assert any(np.allclose(o["q"], q, atol=1e-9) for o in rows)
    for o in rows:
        np.testing.assert_allclose(ur5.fk(o["q"]), ur5.fk(q), atol=1e-9)


def test_lock_on_the_panda_and_bad_locks():
    panda = screwcli.load("panda")
    q = np.array([0.1, 0.2, 0.0, -1.5, 0.0, 1.6, 0.3])
    r = screw("ik", "panda", "--matrix", *numbers(panda.fk(q)), "--lock", "panda_joint7=0.3", "--json")
    assert r.returncode == 0, r.stderr
    (o,) = [json.loads(x) for x in r.stdout.splitlines()]
    assert o["method"] == "analytic" and o["q"][6] == 0.3
    np.testing.assert_allclose(panda.fk(o["q"]), panda.fk(q), atol=1e-9)
    for bad, message in ((["--lock", "panda_joint7"], "NAME=VALUE"), (["--lock", "panda_joint9=0.1"], "did you mean"),
                         (["--lock", "panda_joint7=9"], "outside the joint's range"),
                         (["--lock", "panda_joint7=0.3", "--method", "numeric"], "--method numeric")):
        r = screw("ik", "panda", "--matrix", *numbers(panda.fk(q)), *bad)
        assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, (bad, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1


def test_info_says_the_family_or_why_not():
    r = screw("info", "ur5")
    assert "IK: 6R, three parallel axes (joints 2-4), axes 5 and 6 meeting, closed-form IK: up to 8" in \
        " ".join(r.stdout.split())
    o = json.loads(screw("info", "elbow", "--json").stdout)
    assert o["ik_family"].startswith("6R, spherical wrist (joints 4-6)") and o["ik_family_reason"] is None
    o = json.loads(screw("info", "stanford", "--json").stdout)
    assert o["ik_family"].startswith("RRPRRR, spherical wrist (joints 4-6), axes 1 and 2 meeting, prismatic 3")
    o = json.loads(screw("info", "xarm7", "--json").stdout)
    assert o["ik_family"] is None and "redundant" in o["ik_family_reason"]
