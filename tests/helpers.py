"""What several test modules share: running ``screw`` as a user would, and golden files. Test modules import these
from here, never from one another (a test module is collected once, with its own tests, not as a library)."""

from __future__ import annotations

import os
import re
from pathlib import Path

from click.testing import CliRunner

from screwcli.cli import cli

GOLDEN = Path(__file__).parent / "golden"


def run(*args, input=None, env=None):
    """Invoke ``screw ARGS`` as a user would: through the group's own error handling."""
    runner = CliRunner()
    return runner.invoke(cli, [str(a) for a in args], input=input,
                         env={"NO_COLOR": "1", "COLUMNS": "100", **(env or {})}, catch_exceptions=False)


def fails(*args, match: str, code: int = 2, **kw) -> str:
    """A user error: exit code 2, one line on stderr starting 'screw: error:', no traceback, nothing on stdout."""
    r = run(*args, **kw)
    assert r.exit_code == code, (r.exit_code, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("screw: error: ")
    assert "Traceback" not in r.stderr
    assert match in lines[0], lines[0]
    assert r.stdout == ""
    return lines[0]


def golden(name: str, text: str) -> None:
    """``text`` is the golden file ``tests/golden/NAME`` (``SCREW_UPDATE_GOLDEN=1`` writes it, for review)."""
    path = GOLDEN / name
    if os.environ.get("SCREW_UPDATE_GOLDEN"):
        GOLDEN.mkdir(exist_ok=True)
        path.write_text(text)
    assert path.exists(), f"no golden file {path}: run with SCREW_UPDATE_GOLDEN=1 and review it"
    assert text == path.read_text(), f"output differs from {path}"


# A script that runs ``screw ARGS`` as if Dask were not installed: its import fails, as without screw[dask].
BLOCK_DASK = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("dask", "distributed"):
            raise ImportError(f"No module named {name!r} (blocked by the test)")
sys.meta_path.insert(0, Block())
from screwcli.__main__ import main
sys.argv = ["screw", *sys.argv[1:]]
main()
"""


def local_cluster(workers: int = 2):
    """A Dask ``LocalCluster`` of ``workers`` processes of one thread each (the machine has 2 cores), quiet: what a
    test module's one cluster is (a module-scoped fixture); skips the test where Dask is not installed."""
    import pytest

    distributed = pytest.importorskip("distributed", reason="the screw[dask] extra (installed with screw[test])")
    return distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                                    silence_logs=40)


def pin_fk(path, chain, Q):
    """Pinocchio's pose of the chain's tip (the link) for each row of ``Q`` (the chain's variables, by joint
    name): the independent forward kinematics the IK tests check solutions with."""
    import numpy as np
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    fid = model.getFrameId(chain.tip, pin.BODY)  # the link (so100 has a joint of the same name)
    out = []
    for q in np.reshape(Q, (-1, chain.n)):
        qp = pin.neutral(model)
        for name, value in zip(chain.joint_names, q, strict=True):
            jm = model.joints[model.getJointId(name)]
            if jm.nq == 1:
                qp[jm.idx_q] = value
            else:  # continuous: (cos, sin)
                qp[jm.idx_q : jm.idx_q + 2] = np.cos(value), np.sin(value)
        pin.framesForwardKinematics(model, data, qp)
        out.append(data.oMf[fid].homogeneous.copy())
    return np.array(out).reshape(np.shape(Q)[:-1] + (4, 4))


def first_fast(values):
    """``values`` for ``pytest.mark.parametrize``, all but the first marked slow: ``make test-fast`` runs the test
    on the first, the whole suite on every one (for a test whose every case is a long search)."""
    import pytest

    return [v if i == 0 else pytest.param(v, marks=pytest.mark.slow) for i, v in enumerate(values)]


def same_q(a, b, atol):
    """Whether the joint vectors ``a`` and ``b`` (the last axis, broadcast) agree within ``atol``, whole turns
    apart counting as the same: how the closed-form IK tests compare solution sets."""
    import numpy as np

    from screwcli.kinematics.subproblems import wrap_angle

    return np.all(np.abs(wrap_angle(a - b)) <= atol, axis=-1)


def eaik_robot(chain):
    """EAIK's robot of the chain's axes (H) and the offsets between its points (P), the last to the tool's
    origin; its tool frame has the base's orientation at home. Skips the test where EAIK is not installed."""
    import numpy as np
    import pytest

    eaik_hp = pytest.importorskip("eaik.IK_HP")
    H = np.array([j.axis for j in chain.joints])
    pts = np.array([j.point for j in chain.joints])
    return eaik_hp.HPRobot(H, np.vstack([pts[0], np.diff(pts, axis=0), chain.home[:3, 3] - pts[-1]]))


GITHUB = re.compile(r"^::(error|warning|notice)(?: ([^:]*))?::(.*)$")


def parse_github(line: str) -> dict:
    """A GitHub Actions workflow command line -> {level, file, line, title, message}, its properties split and
    unescaped as GitHub's runner reads them (the toolkit's escapes: %25 %0D %0A, and %3A %2C in properties)."""
    m = GITHUB.match(line)
    assert m, line

    def unescape(s):
        return s.replace("%0D", "\r").replace("%0A", "\n").replace("%3A", ":").replace("%2C", ",").replace("%25", "%")

    props = {}
    for part in (m.group(2) or "").split(","):
        if part:
            key, _, value = part.partition("=")
            assert key in ("file", "line", "endLine", "col", "endColumn", "title"), line
            props[key] = unescape(value)
    return {"level": m.group(1), **props, "message": unescape(m.group(3))}
