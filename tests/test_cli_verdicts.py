"""Near-singular verdicts of ``screw singular`` (``--measure``, ``--threshold``, the flag without a threshold)
and small numbers shown with significant digits; the measure checked against scipy's singular values."""

from __future__ import annotations

import csv
import io
import json
import re

import numpy as np
import pytest
from helpers import run
from scipy.linalg import svdvals

import screwcli
from screwcli.analysis import scan as library
from screwcli.cli import cli
from screwcli.cli.options import MEASURE_NAMES, complete_joint, complete_measure

# The pose: the UR5 almost stretched (elbow 0.001 deg); sigma_min is 2.9e-6, full rank.
NEAR = ["ur5", "0", "-60", "0.001", "-90", "90", "0", "--deg"]



@pytest.fixture(scope="module")
def ur5():
    return screwcli.load("ur5")


def _hybrid_svd(chain, q_deg, rows=slice(0, 6)):
    q = np.radians(np.asarray(q_deg, dtype=float))
    return svdvals(chain.jacobian(q, "hybrid")[rows])


def test_the_near_pose_is_flagged_but_regular_without_a_threshold(ur5):
    r = run("singular", *NEAR)
    assert r.exit_code == 0, r.stderr
    assert "regular: full rank 6, close to singular" in r.stdout
    s = _hybrid_svd(ur5, [0, -60, 0.001, -90, 90, 0])
    assert 2e-6 < s[-1] < 4e-6
    assert f"sigma_min          {s[-1]:.4g}" in r.stdout  # 2.876e-06, never 0.0000
    assert "0.0000 " not in r.stdout.split("verdict", 1)[1]
    out = json.loads(run("singular", *NEAR, "--json").stdout)
    assert out["verdict"] == "regular" and out["near_singular"] is True and out["singular"] is False
    assert out["measure"] == "inverse_condition" and out["threshold"] == 1e-3
    assert out["measure_value"] == pytest.approx(s[-1] / s[0], rel=1e-6)


def test_a_threshold_makes_near_singular_a_verdict_and_exit_1():
    r = run("singular", *NEAR, "--threshold", "1e-3")
    assert r.exit_code == 1
    assert "near-singular: full rank 6" in r.stdout
    out = json.loads(run("singular", *NEAR, "--threshold", "1e-3", "--json").stdout)
    assert out["verdict"] == "near-singular" and out["threshold"] == 1e-3
    assert run("singular", *NEAR, "--threshold", "1e-7").exit_code == 0  # 1.5e-6 is not below 1e-7


def test_measure_of_some_rows_against_scipy(ur5):
    s = _hybrid_svd(ur5, [0, -60, 0.001, -90, 90, 0], slice(0, 3))
    out = json.loads(run("singular", *NEAR, "--measure", "sigma_min:linear", "--threshold", "0.05", "--json").stdout)
    assert out["measure"] == "sigma_min:linear"
    assert out["measure_value"] == pytest.approx(s[-1], rel=1e-9)
    assert out["near_singular"] is bool(s[-1] < 0.05)
    y = _hybrid_svd(ur5, [0, -60, 0.001, -90, 90, 0], slice(3, 6))
    out = json.loads(run("singular", *NEAR, "--measure", "yoshikawa:angular", "--json").stdout)
    assert out["measure_value"] == pytest.approx(np.prod(y), rel=1e-9)


def test_a_pasted_worst_line_of_scan_is_near_singular_with_the_scans_threshold():
    report = json.loads(run("scan", "ur5", "-n", "2000", "--json").stdout)
    worst = report["worst"][0]
    assert worst["value"] < report["threshold"]
    args = worst["command"].split()[2:]  # drop "screw singular"
    r = run("singular", *args, "--threshold", str(report["threshold"]), "--json")
    assert r.exit_code == 1
    assert json.loads(r.stdout)["near_singular"] is True


def test_input_summary_on_stderr_and_exit_codes(tmp_path):
    f = tmp_path / "q.txt"
    f.write_text("0 -1.0472 0.00001745 -1.5708 1.5708 0\n0.3 -1.2 1.4 -0.5 0.8 0.2\n")  # near, regular
    r = run("singular", "ur5", "--input", f)
    assert r.exit_code == 0  # a flag without --threshold
    assert "screw: 0 of 2 configurations singular, 1 near-singular (inverse_condition < 0.001, flagged only" in r.stderr
    assert "regular (close)" in r.stdout
    r = run("singular", "ur5", "--input", f, "--threshold", "1e-3", "--json")
    assert r.exit_code == 1
    assert "screw: 0 of 2 configurations singular, 1 near-singular (inverse_condition < 0.001)" in r.stderr
    assert [json.loads(ln)["verdict"] for ln in r.stdout.splitlines()] == ["near-singular", "regular"]
    f.write_text("0 -1.57 1.2 0 0 0\n0.3 -1.2 1.4 -0.5 0.8 0.2\n")  # singular, regular
    r = run("singular", "ur5", "--input", f, "--csv")
    assert r.exit_code == 1 and "screw: 1 of 2 configurations singular" in r.stderr
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert [row["verdict"] for row in rows] == ["singular", "regular"]
    assert rows[0]["measure"] == "inverse_condition" and rows[0]["threshold"] == "0.001"
    assert rows[0]["near_singular"] == "true" and rows[1]["near_singular"] == "false"


@pytest.mark.parametrize("precision, shown", [(2, "2.9e-06"), (4, "2.876e-06"), (6, "2.87579e-06")])
def test_precision_is_significant_digits_for_measures(precision, shown):
    out = run("singular", *NEAR, "--precision", precision).stdout
    assert f"sigma_min          {shown}" in out


def test_precision_is_digits_after_the_point_for_poses():
    out = run("fk", "ur5", "0", "-1.57", "1.2", "0", "0", "0", "--precision", "2").stdout
    assert re.search(r"^position \(m\) +0\.40 +0\.19 +0\.57 *$", out, re.M), out


def test_bad_measure_and_threshold_are_one_line_errors():
    for args, words in [(["--measure", "bogus"], "unknown measure 'bogus'"),
                        (["--measure", "sigma_min:sideways"], "unknown rows"),
                        (["--threshold", "-1"], "must be a number >= 0"),
                        (["--threshold", "nan"], "must be a number >= 0")]:
        r = run("singular", *NEAR, *args)
        assert r.exit_code == 2 and words in r.stderr and r.stderr.count("\n") == 1, (args, r.stderr)


def test_measure_names_agree_with_the_library_and_complete():
    assert MEASURE_NAMES == library.MEASURES
    assert complete_measure(None, None, "sigma") == ["sigma_min", "sigma_min:linear", "sigma_min:angular"]
    assert "yoshikawa:angular" in complete_measure(None, None, "")


def test_completion_of_set_names_and_vary():
    ctx = cli.make_context("screw", ["scan", "planar_2r"], resilient_parsing=True)
    sub = cli.get_command(ctx, "scan").make_context("scan", ["planar_2r"], parent=ctx, resilient_parsing=True)
    params = {p.name: p for p in sub.command.params}
    assert [c.value for c in complete_joint(sub, params["assignments"], "el")] == ["elbow="]
    assert complete_joint(sub, params["vary"], "shoulder,") == ["shoulder,elbow"]
    assert complete_joint(sub, params["vary"], "") == ["shoulder", "elbow"]
    fk = cli.get_command(ctx, "fk").make_context("fk", ["planar_2r"], parent=ctx, resilient_parsing=True)
    assert [c.value for c in complete_joint(fk, {p.name: p for p in fk.command.params}["assignments"], "")] == [
        "shoulder=", "elbow="]


def test_json_writes_0_not_minus_0_and_keeps_non_ascii_readable():
    from screwcli.cli.render.jsonout import dumps

    out = json.loads(run("fk", "planar_2r", "-0", "-0.0", "--json").stdout)
    assert all(str(x) != "-0.0" for x in out["q"]) and "-0.0" not in run("fk", "planar_2r", "-0", "0", "--json").stdout
    assert "-0.0" not in run("jacobian", "planar_2r", "-0", "0", "--json").stdout
    assert dumps({"joint": "épaule", "q": np.array([-0.0])}) == '{"joint": "épaule", "q": [0.0]}'
