"""The strict loader alone builds the chain (issue #19): its origins and link poses against yourdfpy's transform
graph, an independent reading of the same files, on every bundled robot name and on pybullet_data; and the
kinematic commands, run as a user runs them, never import yourdfpy or trimesh.

Before #19 the loader handed yourdfpy a stripped copy of each file and took every joint's origin from it; the
strict parse composed the same origins, and over the 1,954 chains of the bundled robots, example-robot-data and
pybullet_data 1,934 were bit-equal and the others within 1.2e-16 (one rounding of a product). The tolerance
here is that of test_kinematics (1e-12), far below any length a URDF writes.
"""

from __future__ import annotations

import io
import os
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from conftest import BUNDLED

from screwcli.model import loader, robots

pytestmark = pytest.mark.slow  # yourdfpy's answers over every robot (make test-fast leaves it out)


def _pybullet_files() -> list[Path]:
    """pybullet_data's URDFs, the thousand generated objects (random_urdfs) as a seeded sample of 20."""
    try:
        import pybullet_data
    except ImportError:
        return []
    files = sorted(Path(pybullet_data.getDataPath()).rglob("*.urdf"))
    generated = [p for p in files if "random_urdfs" in p.parts]
    rest = [p for p in files if "random_urdfs" not in p.parts]
    return rest + random.Random(19).sample(generated, min(20, len(generated)))


NAMES = sorted(e.name for e in robots.entries())
PYBULLET = _pybullet_files()
# path -> test id: the robot name, else the file's name
_BY_PATH = {str(robots.resolve(n)[0]): n for n in NAMES}
for _p in [*sorted(BUNDLED.glob("*.urdf")), *PYBULLET]:
    _BY_PATH.setdefault(str(_p), str(_p.relative_to(_p.parents[1])))
FILES, IDS = list(_BY_PATH), list(_BY_PATH.values())


def test_every_kind_of_file_is_here():
    assert len(NAMES) >= 60 and len(PYBULLET) >= 80, (len(NAMES), len(PYBULLET))


def _yourdfpy(path: str):
    """yourdfpy's model of the file; of the file without its geometry when yourdfpy cannot read that (pybullet's
    <plane> and <cdf> shapes), since kinematics reads none of it."""
    kw = dict(build_scene_graph=True, load_meshes=False, build_collision_scene_graph=False,
              load_collision_meshes=False)
    try:
        return yourdfpy.URDF.load(path, **kw)
    except ValueError as e:
        if "Unknown tag" not in str(e):
            raise
    from lxml import etree

    root = etree.parse(path).getroot()
    for el in root.findall("link/visual") + root.findall("link/collision"):
        el.getparent().remove(el)
    return yourdfpy.URDF.load(io.BytesIO(etree.tostring(root)), **kw)


def _tree(path: str):
    try:
        return loader.read_tree(loader.read_source(path))
    except loader.URDFError as e:
        return e


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_origins_and_link_poses_are_yourdfpys(path):
    tree = _tree(path)
    if isinstance(tree, loader.URDFError):
        # refused by the strict reading (test_real_world and test_kinematics say which files, and why)
        pytest.skip(f"refused: {tree.code}")
    try:
        model = _yourdfpy(path)
    except Exception as e:  # noqa: BLE001 - yourdfpy has no exception type of its own
        # yourdfpy cannot read the file (bike.urdf's xyz="0.07, 0 0"): the strict reading found the defect too
        assert tree.defects, f"yourdfpy refuses {path} ({type(e).__name__}: {e}) and screw finds nothing wrong"
        return
    compared = 0
    for name, rj in tree.joints.items():
        if name in tree.defects or name not in model.joint_map:
            continue
        theirs = model.joint_map[name].origin
        np.testing.assert_allclose(rj.origin, np.eye(4) if theirs is None else theirs, atol=1e-12, rtol=0,
                                   err_msg=name)
        compared += 1
    assert compared or not tree.joints
    # every link's home pose under yourdfpy's root, composed from the strict loader's origins
    base = model.base_link
    below = loader.walk(tree, base) if base in tree.children else {}
    for link, (_, block) in below.items():
        if block is not None:
            continue
        pose, cur = np.eye(4), link
        while cur != base:
            rj = tree.parent_joint[cur]
            pose = rj.origin @ pose
            cur = rj.parent
        np.testing.assert_allclose(pose, model.get_transform(link, base), atol=1e-12, rtol=0, err_msg=link)


@pytest.mark.parametrize("name", NAMES)
def test_default_chain_is_yourdfpys(name):
    """The chain a robot name loads: every link's home pose, and the tip at a random q, as yourdfpy's graph."""
    try:
        chain = loader.load(name)
    except loader.URDFError as e:  # a name without a default tip (a drone's rotors): its best candidate
        assert e.code == "several_tips"
        chain = loader.load(name, tip=e.candidates[0][0])
    model = _yourdfpy(str(robots.resolve(name)[0]))
    for link, pose in zip(chain.links, chain.link_homes, strict=True):
        np.testing.assert_allclose(pose, model.get_transform(link, chain.base), atol=1e-12, rtol=0, err_msg=link)
    rng = np.random.default_rng(len(name))
    cfg = {j: rng.uniform(-1.0, 1.0) for j in model.actuated_joint_names}
    model.update_cfg(cfg)
    q = np.array([cfg[j] for j in chain.joint_names])
    np.testing.assert_allclose(chain.fk(q), model.get_transform(chain.tip, chain.base), atol=1e-12, rtol=0)


# Every kinematic command, as a user types it, each in a fresh interpreter whose sys.modules at exit must hold
# neither yourdfpy nor trimesh. (Not -X importtime's report: it leaves out modules imported through
# importlib.import_module, as the command modules and the deferred imports are.)
KINEMATIC = [
    ["fk", "panda", "0", "-0.785", "0", "-2.356", "0", "1.571", "0.785"],
    ["jacobian", "ur5", "0", "-1.57", "1.2", "0", "0", "0"],
    ["singular", "ur5", "0", "-1.57", "1.2", "0", "0", "0"],
    ["info", "talos"],
    ["scan", "ur5", "-n", "200"],
    ["ik", "ur5", "--position", "0.3", "0.2", "0.4", "--position-only"],
    ["diff", "ur5", "panda"],
    ["export", "panda", "--format", "json"],
]


_LIST_MODULES = """
import atexit, sys
listing = sys.argv.pop()
atexit.register(lambda: open(listing, "w").write("\\n".join(sorted(sys.modules))))
sys.argv = ["screw", *sys.argv[1:]]
from screwcli.__main__ import main
main()
"""


@pytest.mark.parametrize("args", KINEMATIC, ids=[a[0] for a in KINEMATIC])
def test_kinematic_commands_never_import_yourdfpy_or_trimesh(args, tmp_path):
    env = {**os.environ, "NO_COLOR": "1", "COLUMNS": "80"}
    listing = tmp_path / "modules.txt"
    r = subprocess.run([sys.executable, "-c", _LIST_MODULES, *args, str(listing)], capture_output=True,
                       text=True, timeout=120, env=env, cwd=tmp_path, stdin=subprocess.DEVNULL)
    assert r.returncode in (0, 1), r.stderr[-2000:]
    imported = listing.read_text().split()
    assert "screwcli.model.loader" in imported and "numpy" in imported  # the list is whole: it saw the loader
    heavy = [m for m in imported if m.split(".")[0] in ("yourdfpy", "trimesh")]
    assert heavy == []
