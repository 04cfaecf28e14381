"""Scans on a Dask cluster (``screwcli.scan(..., client=...)``): the report is the local one, bit for bit.

The oracle is the local scan, itself tested against scipy, numpy's generator and closed forms in test_scan.py:
the two share the per-batch evaluation, and what these tests check is everything around it (where each task's
samples come from, how the partial tallies merge). Reports are compared as the JSON text ``screw scan --json``
prints. One LocalCluster of 2 worker processes serves the module (the machine has 2 cores); clusters of 1 and 3
in-process workers vary the worker count cheaply.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from conftest import REPO, erd
from helpers import BLOCK_DASK, local_cluster

import screwcli
from screwcli.analysis import scan as module
from screwcli.analysis.scan import scan, scan_many
from screwcli.cli.render.jsonout import dumps
from screwcli.cli.render.scan_data import to_json
from screwcli.cli.results import Invocation

distributed = pytest.importorskip("distributed", reason="the screw[dask] extra (installed with screw[test])")
# A scheduler's HTTP routes take port 8787 on loopback, or another one when a cluster already has it (and says so).
pytestmark = [pytest.mark.slow,  # local clusters, a worker killed
              pytest.mark.filterwarnings("ignore:Port 8787 is already in use:UserWarning")]


def text(report) -> str:
    return dumps(to_json(report, Invocation("robot")))


@pytest.fixture(scope="module")
def cluster():
    with local_cluster(2) as c:
        yield c


@pytest.fixture(scope="module")
def client(cluster):
    with distributed.Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def ur5():
    return screwcli.load("ur5")


@pytest.fixture(scope="module")
def panda():
    return screwcli.load(erd("panda_description/urdf/panda.urdf"), tip="panda_hand")


CASES = [  # (samples, options, task sizes)
    (5000, {"seed": 7}, (1024, 2000, 5000)),
    (3000, {"seed": 3, "batch": 300, "worst": 9}, (1024, 3000)),
    (4000, {"seed": 1, "vary": ["shoulder_lift_joint", "elbow_joint"], "fixed": {"wrist_2_joint": 0.0},
            "measure": "yoshikawa:linear", "threshold": 0.05, "worst": 2}, (1024,)),
    (6000, {"seed": 11, "measure": "sigma_min:angular", "threshold": 0.2, "worst": 0, "batch": 1000}, (2048,)),
    (20000, {"seed": 2, "reservoir": 3000, "batch": 4096}, (1024, 4096)),  # the subsample, beyond the reservoir
]


@pytest.mark.parametrize(("samples", "options", "tasks"), CASES, ids=range(len(CASES)))
def test_the_cluster_report_is_the_local_report(client, ur5, samples, options, tasks):
    local = text(scan(ur5, samples, **options))
    for task in tasks:
        seen: list = []
        r = scan(ur5, samples, client=client, task=task, progress=lambda d, n, seen=seen: seen.append((d, n)),
                 **options)
        assert text(r) == local, task
        assert seen[-1] == (samples, samples) and len(seen) == -(-samples // (-(-task // 1024) * 1024))
        assert [d for d, _ in seen] == sorted(d for d, _ in seen)


@pytest.mark.parametrize("workers", [1, 3])
def test_any_number_of_workers(panda, workers):
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=False, dashboard_address=None,
                                  silence_logs=40) as c, distributed.Client(c) as client:
        for seed, task in ((0, 1024), (5, 3072)):
            assert text(scan(panda, 8000, seed=seed, client=client, task=task, worst=3)) == \
                text(scan(panda, 8000, seed=seed, worst=3))


def test_too_few_keys_below_the_cutoff_runs_the_subsample_again(client, ur5, monkeypatch):
    monkeypatch.setattr(module, "_cutoff", lambda samples, reservoir: 1e-3)  # about 5 of 5000 keys below it
    seen = []
    r = scan(ur5, 5000, reservoir=1000, seed=4, client=client, task=1024, progress=lambda d, n: seen.append((d, n)))
    assert text(r) == text(scan(ur5, 5000, reservoir=1000, seed=4)) and r.subsample == 1000
    assert seen[-1] == (10000, 10000)  # every sample twice: the second pass keeps every key


def test_a_worker_killed_mid_scan_is_replaced_and_the_report_is_the_same(client, ur5):
    pids = client.run(os.getpid)
    killed = []

    def kill_one(done, total):
        if not killed:  # the first task is back, the others are queued or running on both workers
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    r = scan(ur5, 60_000, seed=9, client=client, task=1024, batch=512, progress=kill_one)
    assert killed
    assert text(r) == text(scan(ur5, 60_000, seed=9, batch=512))
    client.wait_for_workers(2, timeout=60)
    assert killed[0] not in client.run(os.getpid).values()  # the nanny started a new worker process


def test_scan_many_is_each_robots_scan(client, ur5, panda):
    options = {"seed": 3, "worst": 2, "batch": 2048}
    planar = str(REPO / "robots" / "planar_2r.urdf")
    alone = [text(scan(c, 3000, **options)) for c in (ur5, panda, screwcli.load(planar))]
    assert [text(r) for r in scan_many([ur5, panda, planar], 3000, **options)] == alone
    assert [text(r) for r in scan_many([ur5, panda, planar], 3000, client=client, task=1024, **options)] == alone


def test_a_local_scan_imports_no_dask():
    code = ("import sys, screwcli\n"
            "from screwcli.analysis.scan import scan, scan_many\n"
            "c = screwcli.load('planar_2r')\n"
            "scan(c, 100); scan_many([c, c], 100)\n"
            "from screwcli.cli import cli\n"
            "from click.testing import CliRunner\n"
            "assert CliRunner().invoke(cli, ['scan', 'planar_2r', '-n', '100', '--json']).exit_code == 0\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env=os.environ)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"



# ---------------------------------------------------------------------------------------------- the command line
def cli(*args, env=None):
    from click.testing import CliRunner

    from screwcli.cli import cli as screw

    return CliRunner().invoke(screw, [str(a) for a in args], env={"NO_COLOR": "1", "COLUMNS": "100", **(env or {})},
                              catch_exceptions=False)


def test_screw_scan_dask_prints_the_local_json(cluster, monkeypatch):
    monkeypatch.delenv("SCREW_DASK", raising=False)
    args = ["scan", "ur5", "-n", "6000", "--seed", "5", "--worst", "4", "--vary",
            "shoulder_lift_joint,elbow_joint,wrist_2_joint", "--measure", "yoshikawa:linear", "--threshold", "0.05",
            "--batch", "1500", "--json"]
    local = cli(*args)
    assert local.exit_code == 0, local.stderr
    for run in (cli(*args, "--dask", cluster.scheduler_address),
                cli(*args, env={"SCREW_DASK": cluster.scheduler_address}),
                cli(*args, "--dask", "off", env={"SCREW_DASK": "tcp://127.0.0.1:9"})):  # off: run here
        assert run.exit_code == 0, run.stderr
        assert run.stdout == local.stdout


def test_screw_scan_summary_rows_are_each_robots_scan(cluster):
    planar = str(REPO / "robots" / "planar_2r.urdf")
    args = ["-n", "3000", "--seed", "2", "--json"]
    rows = cli("scan", "ur5", "panda", planar, *args)
    assert rows.exit_code == 0, rows.stderr
    assert cli("scan", "ur5", "panda", planar, *args, "--summary", "--dask", cluster.scheduler_address).stdout == \
        rows.stdout
    import json

    for line, robot in zip(rows.stdout.splitlines(), ("ur5", "panda", planar), strict=True):
        row = json.loads(line)
        alone = json.loads(cli("scan", robot, *args).stdout)
        assert row["source"] == robot and row["robot"] == alone["robot"] and row["tip"] == alone["tip"]
        for key in ("samples", "seed", "measure", "threshold", "singular", "near_singular"):
            assert row[key] == alone[key], key
        m = alone["measures"][alone["measure"]]
        assert (row["min"], row["mean"], row["max"], row["percentiles"]) == (m["min"], m["mean"], m["max"],
                                                                             m["percentiles"])
    assert cli("scan", "ur5", "panda", "-n", "500", "--fail-above", "0.1").exit_code == 1  # ur5: 0.19 near
    table = cli("scan", "ur5", "panda", "-n", "500")
    assert table.exit_code == 0
    assert [line.split()[0] for line in table.stdout.splitlines() if line.startswith(("ur5", "panda"))] == \
        ["ur5", "panda"]


@pytest.mark.parametrize("args", [["scan", "planar_2r", "-n", "100", "--dask", "local:2"],
                                  ["scan", "planar_2r", "ur5", "-n", "100", "--dask", "127.0.0.1:8786"]])
def test_without_dask_the_option_says_how_to_install_it(args):
    r = subprocess.run([sys.executable, "-c", BLOCK_DASK, *args], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "SCREW_NO_CACHE": "1"})
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.splitlines() == ["screw: error: --dask needs Dask, which is not installed: "
                                     "pip install 'screw[dask]' (or pip install 'dask[distributed]')"]
    env = {**os.environ, "SCREW_NO_CACHE": "1", "SCREW_DASK": "local:2"}
    r = subprocess.run([sys.executable, "-c", BLOCK_DASK, *args[: args.index("--dask")]], capture_output=True,
                       text=True, timeout=120, env=env)
    assert r.returncode == 2 and "pip install 'screw[dask]'" in r.stderr
