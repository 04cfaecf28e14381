"""The POE engine against independent oracles: yourdfpy's transform graph, finite differences, MLS closed
forms, and Pinocchio, on every chain of every example-robot-data URDF."""

from __future__ import annotations

import functools
import zlib

import numpy as np
import pytest
import textbook
import yourdfpy
from conftest import BUNDLED, ERD, ERD_URDFS, erd

import screwcli
from screwcli.model import loader

PANDA_PATH = erd("panda_description/urdf/panda.urdf")

# Files that are refused on purpose (the file, or some of its leaves' chains), with the words the refusal must contain.
REFUSED = {
    "alex_psyonic_hands.urdf": "mimics 'index_q1', which is not a joint",  # a real bug in that file's fingers
    "ur3.urdf": "has no links",  # an empty <robot>: xacro output with nothing expanded
}


def _vee(M):
    return np.stack([M[..., 0, 3], M[..., 1, 3], M[..., 2, 3], M[..., 2, 1], M[..., 0, 2], M[..., 1, 0]], axis=-1)


def _adjoint(g):
    """Ad_g = [[R, hat(p) R], [0, R]], written out here so the test does not lean on screwcli.lie.se3."""
    R, p = g[:3, :3], g[:3, 3]
    P = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[:3, 3:] = P @ R
    A[3:, 3:] = R
    return A


@functools.cache
def _robot(path: str):
    """(tree, yourdfpy model with its scene graph, every leaf chain) for one URDF."""
    tree = loader.read_tree(loader.read_source(path))
    model = yourdfpy.URDF.load(path, build_scene_graph=True, load_meshes=False)
    chains = [loader.build_chain(tree, None, leaf, path) for leaf in loader.leaves(tree, tree.roots[0])]
    return tree, model, chains


def _ids(paths):
    return [str(p.relative_to(ERD)) for p in paths]


LOADABLE = [p for p in ERD_URDFS if p.name not in REFUSED]


def test_example_robot_data_is_all_there():
    assert len(ERD_URDFS) >= 60


@pytest.mark.parametrize("path", [p for p in ERD_URDFS if p.name in REFUSED], ids=lambda p: p.name)
def test_refused_on_purpose(path):
    with pytest.raises(screwcli.ScrewError, match=REFUSED[path.name].replace("(", r"\(")):
        tree = loader.read_tree(loader.read_source(str(path)))
        for leaf in loader.leaves(tree, tree.root):
            loader.build_chain(tree, None, leaf, str(path))


@pytest.mark.slow  # every leaf of every robot
@pytest.mark.parametrize("path", LOADABLE, ids=_ids(LOADABLE))
def test_every_leaf_matches_yourdfpy(path):
    """home and fk at random q equal yourdfpy's transform graph to 1e-12, for every leaf of the tree."""
    _, model, chains = _robot(str(path))
    assert chains
    rng = np.random.default_rng(zlib.crc32(path.name.encode()))  # per file, the same in every run
    for trial in range(3):
        cfg = {j: (0.0 if trial == 0 else rng.uniform(-1.5, 1.5)) for j in model.actuated_joint_names}
        model.update_cfg(cfg)
        for chain in chains:
            q = np.array([cfg[name] for name in chain.joint_names])
            expected = model.get_transform(chain.tip, chain.base)
            np.testing.assert_allclose(chain.fk(q), expected, atol=1e-12, rtol=0)
            if trial == 0:
                np.testing.assert_allclose(chain.home, expected, atol=1e-12, rtol=0)


@pytest.mark.slow  # every robot
@pytest.mark.parametrize("path", LOADABLE, ids=_ids(LOADABLE))
def test_variables_are_yourdfpys_actuated_joints_on_the_chain(path):
    tree, model, chains = _robot(str(path))
    actuated = set(model.actuated_joint_names)
    for chain in chains:
        on_chain = [j for j in chain.joints]
        expected = []
        for j in on_chain:
            name = j.name
            while tree.joints[name].mimic is not None:
                name = tree.joints[name].mimic[0]
            if name not in expected:
                expected.append(name)
        assert list(chain.joint_names) == expected
        assert set(chain.joint_names) <= actuated
        assert sum(1 for j in on_chain if j.mimic is None) == sum(1 for j in on_chain if j.name in actuated)


@pytest.mark.slow  # every robot
@pytest.mark.parametrize("path", LOADABLE, ids=_ids(LOADABLE))
def test_jacobians_against_finite_differences(path):
    """J^s columns are (dg/dq_i g^-1)^vee; J^s = Ad_g J^b; hybrid linear rows are d p / d q."""
    _, _, chains = _robot(str(path))
    rng = np.random.default_rng(7)
    h = 1e-6
    for chain in chains:
        n = chain.n
        if n == 0:
            continue
        q = rng.uniform(-1.2, 1.2, n)
        g, Js = chain.fk_jacobian(q, "spatial")
        steps = np.eye(n) * h
        dg = (chain.fk(q + steps) - chain.fk(q - steps)) / (2 * h)  # (n, 4, 4)
        ginv = np.linalg.inv(g)
        np.testing.assert_allclose(Js, _vee(dg @ ginv).T, atol=1e-7, rtol=0)
        Jb = chain.jacobian(q, "body")
        np.testing.assert_allclose(Jb, _vee(ginv @ dg).T, atol=1e-7, rtol=0)
        np.testing.assert_allclose(Js, _adjoint(g) @ Jb, atol=1e-12, rtol=0)
        Jh = chain.jacobian(q, "hybrid")
        np.testing.assert_allclose(Jh[:3], dg[:, :3, 3].T, atol=1e-7, rtol=0)
        np.testing.assert_allclose(Jh[3:], Js[3:], atol=0, rtol=0)


# ---------------------------------------------------------------------------------------------- Pinocchio
@pytest.fixture(scope="module")
def pin():
    """Pinocchio, for the tests that compare with it (the others run without it)."""
    return pytest.importorskip("pinocchio")


def _pin_q(pin, model, chain, q):
    """Pinocchio's configuration for our variables q (mimic joints parsed as free joints; continuous as cos/sin)."""
    qp = pin.neutral(model)

    def put(name, value):
        jm = model.joints[model.getJointId(name)]
        if jm.nq == 1:
            qp[jm.idx_q] = value
        else:  # continuous joints: (cos, sin)
            qp[jm.idx_q : jm.idx_q + 2] = (np.cos(value), np.sin(value))

    for name, value in zip(chain.joint_names, q, strict=True):
        put(name, value)
    for j in chain.joints:
        if j.mimic is not None:
            put(j.name, j.multiplier * q[j.variable] + j.offset)
    return qp


def _pin_jacobian(model, chain, J):
    """Sum Pinocchio's columns into our variables, mimic columns scaled by their multipliers."""
    out = np.zeros((6, chain.n))
    for j in chain.joints:
        jm = model.joints[model.getJointId(j.name)]
        out[:, j.variable] += j.multiplier * J[:, jm.idx_v]
    return out


PIN_ROBOTS = [
    "panda_description/urdf/panda.urdf",
    "ur_description/urdf/ur5_robot.urdf",
    "ur_description/urdf/ur10_robot.urdf",
    "kinova_description/robots/kinova.urdf",
    "talos_data/robots/talos_left_arm.urdf",
    "talos_data/robots/talos_full_v2.urdf",
    "tiago_description/robots/tiago_dual.urdf",
    "pr2_description/urdf/pr2.urdf",
    "baxter_description/urdf/baxter.urdf",
    "xarm_description/urdf/xarm7.urdf",
    "z1_description/urdf/z1.urdf",
    "so_arm_description/urdf/so101.urdf",
    "icub_description/robots/icub.urdf",
    "romeo_description/urdf/romeo.urdf",
]


@pytest.mark.slow  # real robots, many configurations each
@pytest.mark.parametrize("rel", PIN_ROBOTS)
def test_agrees_with_pinocchio(pin, rel):
    """fk and the three Jacobians equal Pinocchio's (WORLD, LOCAL, LOCAL_WORLD_ALIGNED) to 1e-12."""
    path = erd(rel)
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    _, _, chains = _robot(path)
    rng = np.random.default_rng(3)
    frames = {"spatial": pin.WORLD, "body": pin.LOCAL, "hybrid": pin.LOCAL_WORLD_ALIGNED}
    checked = 0
    for chain in chains:
        if chain.n == 0 or chain.base != model.frames[0].name and not model.existFrame(chain.base):
            continue
        fid = model.getFrameId(chain.tip)
        if fid >= model.nframes:
            continue
        for _ in range(2):
            q = rng.uniform(-1.5, 1.5, chain.n)
            qp = _pin_q(pin, model, chain, q)
            pin.forwardKinematics(model, data, qp)
            pin.updateFramePlacements(model, data)
            np.testing.assert_allclose(chain.fk(q), data.oMf[fid].homogeneous, atol=1e-12, rtol=0)
            for frame, ref in frames.items():
                Jp = pin.computeFrameJacobian(model, data, qp, fid, ref)
                expected = _pin_jacobian(model, chain, Jp)
                np.testing.assert_allclose(chain.jacobian(q, frame), expected, atol=1e-12, rtol=0)
            checked += 1
    assert checked


# ---------------------------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("name", sorted(textbook.ROBOTS))
def test_textbook_closed_forms(name):
    """The bundled MLS robots: twists, g_st(0), fk and J^s equal the book's closed forms."""
    book = textbook.ROBOTS[name]
    chain = screwcli.load(str(BUNDLED / book.urdf), base=book.base, tip=book.tip)
    assert chain.joint_names == book.joints
    np.testing.assert_allclose(chain.twists, book.twists, atol=1e-15)
    np.testing.assert_allclose(chain.home, book.home, atol=1e-15)
    rng = np.random.default_rng(11)
    q = rng.uniform(np.array(book.lower), np.array(book.upper), (50, book.n))
    g, J = chain.fk_jacobian(q)
    np.testing.assert_allclose(g, book.fk(q), atol=1e-12, rtol=0)
    np.testing.assert_allclose(J, book.spatial_jacobian(q), atol=1e-12, rtol=0)


# ---------------------------------------------------------------------------------------------- shapes
@pytest.fixture(scope="module")
def panda():
    return screwcli.load(erd("panda_description/urdf/panda.urdf"), tip="panda_hand")


@pytest.mark.parametrize("shape", [(), (7,), (2, 3), (1,), (3, 1, 2)])
@pytest.mark.parametrize("frame", ["spatial", "body", "hybrid"])
def test_batch_equals_loop(panda, shape, frame):
    rng = np.random.default_rng(5)
    q = rng.uniform(-2, 2, shape + (panda.n,))
    g, J = panda.fk_jacobian(q, frame)
    assert g.shape == shape + (4, 4) and J.shape == shape + (6, panda.n)
    flat_q = q.reshape(-1, panda.n)
    for k, idx in enumerate(np.ndindex(*shape)):
        np.testing.assert_array_equal(g[idx], panda.fk(flat_q[k]))
        np.testing.assert_array_equal(J[idx], panda.jacobian(flat_q[k], frame))


def test_batch_larger_than_a_chunk(panda):
    from screwcli.kinematics import engine as kinematics

    q = np.random.default_rng(2).uniform(-2, 2, (kinematics.CHUNK + 17, panda.n))
    g = panda.fk(q)
    np.testing.assert_array_equal(g[-1], panda.fk(q[-1]))
    np.testing.assert_array_equal(g[kinematics.CHUNK], panda.fk(q[kinematics.CHUNK]))


def test_link_poses_are_each_links_transform(panda):
    model = yourdfpy.URDF.load(erd("panda_description/urdf/panda.urdf"), build_scene_graph=True, load_meshes=False)
    q = np.random.default_rng(9).uniform(-1, 1, (4, panda.n))
    P = panda.link_poses(q)
    assert P.shape == (4, len(panda.links), 4, 4)
    for k in range(4):
        model.update_cfg(dict(zip(panda.joint_names, q[k], strict=True)))
        for li, link in enumerate(panda.links):
            np.testing.assert_allclose(P[k, li], model.get_transform(link, panda.base), atol=1e-12)
    np.testing.assert_allclose(P[:, -1], panda.fk(q), atol=1e-15)


def _serial_urdf(n: int) -> str:
    joints = []
    for i in range(n):
        axis = ["1 0 0", "0 1 0", "0 0 1", "0.6 0.8 0"][i % 4]
        kind = "prismatic" if i % 7 == 3 else "revolute"
        joints.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{i + 1}"/>'
            f'<origin xyz="0.01 0.02 0.1" rpy="0.1 -0.2 0.3"/><axis xyz="{axis}"/>'
            '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        )
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    return f'<robot name="long">{links}{"".join(joints)}</robot>'


@pytest.mark.slow  # yourdfpy's scene graph of a 120-joint chain
@pytest.mark.parametrize("n", [0, 1, 120])
def test_zero_one_and_many_joints(tmp_path, n):
    path = tmp_path / "long.urdf"
    path.write_text(_serial_urdf(n))
    chain = screwcli.load(str(path))
    assert chain.n == n
    model = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    q = np.random.default_rng(n).uniform(-0.5, 0.5, (3, n))
    g, J = chain.fk_jacobian(q)
    assert J.shape == (3, 6, n)
    for k in range(3):
        model.update_cfg(dict(zip(chain.joint_names, q[k], strict=True)))
        np.testing.assert_allclose(g[k], model.get_transform(chain.tip, chain.base), atol=1e-12)


def test_mimic_master_off_the_chain():
    """panda_finger_joint2 mimics joint1, which is not on the right finger's chain: joint1 is still the variable."""
    chain = screwcli.load(erd("panda_description/urdf/panda.urdf"), tip="panda_rightfinger")
    assert chain.joint_names[-1] == "panda_finger_joint1"
    assert [j.name for j in chain.joints][-1] == "panda_finger_joint2"
    assert chain.joints[-1].kind == "prismatic" and chain.joints[-1].mimic == "panda_finger_joint1"


def test_mimic_column_is_scaled_by_the_multiplier(tmp_path):
    urdf = """<robot name="m"><link name="a"/><link name="b"/><link name="c"/>
    <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
      <mimic joint="j1" multiplier="-2" offset="0.5"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    </robot>"""
    path = tmp_path / "m.urdf"
    path.write_text(urdf)
    chain = screwcli.load(str(path))
    assert chain.joint_names == ("j1",)
    t = 0.3
    # planar: tool at (cos t, sin t), rotated by t + (-2 t + 0.5) = 0.5 - t
    g = chain.fk([t])
    np.testing.assert_allclose(g[:3, 3], [np.cos(t), np.sin(t), 0], atol=1e-15)
    np.testing.assert_allclose(np.arctan2(g[1, 0], g[0, 0]), 0.5 - t, atol=1e-15)
    J = chain.jacobian([t])
    # omega_z = 1 + (-2); the point moves as d/dt (cos t, sin t)
    np.testing.assert_allclose(J[5, 0], -1.0)
    np.testing.assert_allclose(chain.jacobian([t], "hybrid")[:2, 0], [-np.sin(t), np.cos(t)], atol=1e-15)


def test_continuous_joints_take_one_angle():
    chain = screwcli.load(erd("kinova_description/robots/kinova.urdf"), tip="j2s6s200_end_effector")
    assert "continuous" in chain.variable_kinds
    k = chain.variable_kinds.index("continuous")
    assert chain.limits[k].lower is None and chain.limits[k].upper is None


def test_bad_configurations(panda):
    with pytest.raises(screwcli.ScrewError, match="expected 7 joint values"):
        panda.fk([0.0] * 6)
    with pytest.raises(screwcli.ScrewError, match="finite"):
        panda.fk([0.0] * 6 + [np.nan])
    with pytest.raises(screwcli.ScrewError, match="unknown frame"):
        panda.jacobian([0.0] * 7, frame="world")


# ---------------------------------------------------------------------------------------------- resolved rates
def test_resolved_rates_square_is_the_exact_inverse():
    chain = screwcli.load(str(BUNDLED / "elbow.urdf"))
    q = np.array([0.3, -0.5, 0.8, 0.2, 0.7, -0.4])
    V = np.array([0.1, -0.2, 0.05, 0.3, 0.1, -0.2])
    r = chain.resolved_rates(q, V)
    assert r.method == "inverse"
    np.testing.assert_allclose(r.theta_dot, np.linalg.solve(chain.jacobian(q), V), atol=1e-12)
    assert r.residual < 1e-12


def test_resolved_rates_redundant_is_minimum_norm(panda):
    q = np.array([0.1, -0.7, 0.2, -2.0, 0.3, 1.5, 0.6])
    V = np.array([0.1, 0.0, -0.1, 0.0, 0.2, 0.1])
    r = panda.resolved_rates(q, V, frame="body")
    assert r.method == "least_squares"
    np.testing.assert_allclose(r.theta_dot, np.linalg.pinv(panda.jacobian(q, "body")) @ V, atol=1e-12)
    assert r.residual < 1e-12


def test_resolved_rates_underactuated_is_least_squares():
    chain = screwcli.load(str(BUNDLED / "scara.urdf"))
    q = np.array([0.3, 0.9, -0.2, -0.1])
    V = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    J = chain.jacobian(q)
    r = chain.resolved_rates(q, V)
    assert r.method == "least_squares"
    np.testing.assert_allclose(r.theta_dot, np.linalg.lstsq(J, V, rcond=None)[0], atol=1e-12)


def test_resolved_rates_damped_at_a_singularity():
    chain = screwcli.load(erd("ur_description/urdf/ur5_robot.urdf"), tip="tool0")
    q = np.array([0.2, -1.0, 1.2, -0.3, 0.0, 0.4])  # wrist_2 = 0: four parallel axes
    V = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    r = chain.resolved_rates(q, V)
    assert r.method == "damped"
    assert np.all(np.isfinite(r.theta_dot)) and np.linalg.norm(r.theta_dot) < 1e4
    # batched: a regular and a singular configuration side by side
    qs = np.stack([q + np.array([0, 0, 0, 0, 0.5, 0]), q])
    rb = chain.resolved_rates(qs, V)
    assert list(rb.method) == ["inverse", "damped"]
    np.testing.assert_allclose(rb.theta_dot[1], r.theta_dot)


@pytest.mark.parametrize("frame", ["spatial", "body", "hybrid"])
def test_one_sweep_gives_the_same_as_three(frame):
    chain = screwcli.load(PANDA_PATH, tip="panda_rightfinger")
    q = np.random.default_rng(4).uniform(-1, 1, (5, chain.n))
    g, J, tw = chain.fk_jacobian_twists(q, frame)
    np.testing.assert_allclose(g, chain.fk(q), atol=1e-15)
    np.testing.assert_allclose(J, chain.jacobian(q, frame), atol=1e-14)
    np.testing.assert_allclose(tw, chain.joint_twists(q), atol=0)
    assert tw.shape == (5, len(chain.joints), 6)


@pytest.mark.parametrize("threads", ["1", "2", "3"])
def test_threads_never_change_the_answer(panda, monkeypatch, threads):
    from screwcli.kinematics import engine as kinematics

    q = np.random.default_rng(8).uniform(-2, 2, (3 * kinematics.CHUNK + 5, panda.n))
    monkeypatch.setenv("SCREW_THREADS", "1")
    g1, J1 = panda.fk_jacobian(q, "body")
    monkeypatch.setenv("SCREW_THREADS", threads)
    g2, J2 = panda.fk_jacobian(q, "body")
    np.testing.assert_array_equal(g1, g2)
    np.testing.assert_array_equal(J1, J2)


@pytest.mark.parametrize("shape", [(), (3,), (2, 2)])
@pytest.mark.parametrize("frame", ["body", "hybrid"])
def test_change_frame_matches_the_engine(panda, shape, frame):
    from screwcli.kinematics import engine as kinematics

    q = np.random.default_rng(12).uniform(-2, 2, shape + (panda.n,))
    g, Js = panda.fk_jacobian(q, "spatial")
    out = kinematics.change_frame(g, Js, frame)
    assert out.shape == shape + (6, panda.n)
    np.testing.assert_allclose(out, panda.jacobian(q, frame), atol=1e-15)
