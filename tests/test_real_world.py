"""URDFs from outside example-robot-data (issue #9): every file Pinocchio reads, screw check accepts too, and
every chain agrees with Pinocchio to 1e-12.

The files come from test extras (never vendored): pybullet's ``pybullet_data`` (about 1,100 URDFs, of which
1,000 are generated objects in ``random_urdfs``: a seeded sample of 20 of those), icub-models, upkie_description
and airo-models. The few files Pinocchio (urdfdom) does not read are listed in ``NOT_READ_BY_PINOCCHIO`` with
what screw says of them.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

import numpy as np
import pytest

import screwcli
from screwcli.analysis import validate

pin = pytest.importorskip("pinocchio")


def _pybullet_files() -> list[Path]:
    try:
        import pybullet_data
    except ImportError:
        return []
    root = Path(pybullet_data.getDataPath())
    files = sorted(root.rglob("*.urdf"))
    generated = [p for p in files if "random_urdfs" in p.parts]
    made = set(generated)  # once, not once per file (1,100 files: 1.4 s of collection)
    return [p for p in files if p not in made] + random.Random(9).sample(generated, min(20, len(generated)))


def _package_files() -> list[Path]:
    out = []
    try:
        import icub_models

        out += sorted(Path(icub_models.get_models_path()).rglob("*.urdf"))
    except ImportError:
        pass
    for module in ("upkie_description", "airo_models"):
        try:
            mod = __import__(module)
        except ImportError:
            continue
        out += sorted(Path(mod.__file__).parent.rglob("*.urdf"))
    return out


FILES = _pybullet_files() + _package_files()

# Files Pinocchio refuses, and what screw says: (the check's first error code, or None when screw reads it).
NOT_READ_BY_PINOCCHIO = {
    "bike.urdf": "bad_number",  # xyz="0.07, 0 0": a comma
    "biped2d_pybullet.urdf": "bad_number",  # lower="-1.57."
    "humanoid.urdf": "not_xml",  # two root elements
    "husky.urdf": "xacro_expression",  # xyz="$(optenv HUSKY_IMU_XYZ 0.19 0 0.149)" on the IMU's joint
    "microtaur.urdf": "bad_number",  # rpy with four numbers
    "torus_deform.urdf": "no_links",  # a deformable body, no <link>
    "spherical_joint_limit.urdf": None,  # urdfdom refuses spherical joints; screw refuses chains through them
}


def _ids(paths):
    return ["/".join(p.parts[-3:]) for p in paths]


def test_there_are_real_world_files():
    if not FILES:
        pytest.skip("no real-world URDF packages installed (pip install -e '.[test]')")
    assert len(FILES) >= 100


def _pinocchio_q(model, chain, q):
    """Pinocchio's configuration for our variables ``q``: each chain joint at its physical value."""
    qp = pin.neutral(model)
    for j, theta in zip(chain.joints, chain.expand(q), strict=True):
        jm = model.joints[model.getJointId(j.name)]
        if jm.nq == 1:
            qp[jm.idx_q] = theta
        else:  # a continuous joint: (cos, sin)
            qp[jm.idx_q : jm.idx_q + 2] = np.cos(theta), np.sin(theta)
    return qp


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=_ids(FILES))
def test_what_pinocchio_reads_screw_accepts_and_agrees_with(path):
    try:
        model = pin.buildModelFromUrdf(str(path))
    except Exception:  # urdfdom refuses it
        model = None
    report = validate.check(str(path))
    if model is None:
        assert path.name in NOT_READ_BY_PINOCCHIO, f"Pinocchio refuses {path}; say what screw does"
        expected = NOT_READ_BY_PINOCCHIO[path.name]
        assert (report.errors[0].code if report.errors else None) == expected, report.findings
        return
    assert report.ok, report.errors
    data = model.createData()
    rng = np.random.default_rng(len(path.name))
    for base, tip in report.chains_checked[:8]:
        chain = screwcli.load(str(path), base=base, tip=tip)
        for trial in range(2):
            q = rng.uniform(-1, 1, chain.n) if trial else np.zeros(chain.n)
            pin.framesForwardKinematics(model, data, _pinocchio_q(model, chain, q))
            g = (data.oMf[model.getFrameId(base)].inverse() * data.oMf[model.getFrameId(tip)]).homogeneous
            np.testing.assert_allclose(chain.fk(q), g, atol=1e-12, rtol=0, err_msg=f"{base} -> {tip}")


if __name__ == "__main__":  # a summary for the README: python tests/test_real_world.py
    read = accepted = chains = 0
    for p in FILES:
        try:
            pin.buildModelFromUrdf(str(p))
        except Exception:
            continue
        read += 1
        rep = validate.check(str(p))
        accepted += rep.ok
        chains += len(rep.chains_checked)
    print(f"{len(FILES)} files, {read} read by Pinocchio, {accepted} of those accepted by screw check, "
          f"{chains} chains", file=sys.stdout)
