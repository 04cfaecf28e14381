"""Tests of screwcli.analysis.singularity (the analysis and its report), screwcli.kinematics.conditioning (rank,
manipulability)
and screwcli.analysis.cases (the four singularity cases of MLS sec. 3.4.3).

Expected values come from the robots' geometry (which axes are parallel, where they meet), from determinants
(np.linalg.det, eigenvalues of J^T J) and from scipy.linalg.svdvals, never from the module's own code paths.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg
from conftest import BUNDLED, erd

import screwcli
from screwcli import ScrewError
from screwcli.analysis import cases, singularity
from screwcli.analysis.cases import (
    CASES,
    Case,
    collinear_revolute,
    geometric_cases,
    intersecting_revolute,
    parallel_axes,
    parallel_coplanar_revolute,
)
from screwcli.analysis.singularity import analyze, case_counts
from screwcli.kinematics import conditioning
from screwcli.kinematics.conditioning import manipulability, rank, singular_values

RNG = np.random.default_rng(20240611)

UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
              "wrist_3_joint")
UR5_Q = np.array([0.3, -1.1, 1.3, 0.4, 0.7, 0.5])  # nothing special about it
PAN, LIFT, ELBOW, W1, W2, W3 = UR5_JOINTS


# ---------------------------------------------------------------------------------------------- helpers
def write_urdf(tmp_path, name: str, joints, tool=(0.0, 0.0, 0.0)) -> str:
    """A serial URDF: ``joints`` are ``(name, type, origin xyz, axis, extra xml)``; a fixed tool at the end."""
    links = [f'<link name="l{i}"/>' for i in range(len(joints) + 2)]
    body = []
    for i, (jn, kind, xyz, axis, extra) in enumerate(joints):
        body.append(
            f'<joint name="{jn}" type="{kind}"><parent link="l{i}"/><child link="l{i + 1}"/>'
            f'<origin xyz="{" ".join(map(str, xyz))}"/><axis xyz="{" ".join(map(str, axis))}"/>'
            f'<limit lower="-3" upper="3" effort="1" velocity="1"/>{extra}</joint>'
        )
    k = len(joints)
    body.append(f'<joint name="tool_mount" type="fixed"><parent link="l{k}"/><child link="l{k + 1}"/>'
                f'<origin xyz="{" ".join(map(str, tool))}"/></joint>')
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<robot name="{name}">' + "".join(links) + "".join(body) + "</robot>")
    return str(path)


def revolute_twist(axis, point) -> np.ndarray:
    w = np.asarray(axis, dtype=float)
    w = w / np.linalg.norm(w)
    return np.concatenate([-np.cross(w, point), w])


def random_jacobian(shape):
    return RNG.normal(size=shape)


def with_singular_values(s, n):
    """A 6 x n matrix with the given singular values (random orthogonal factors)."""
    import scipy.stats  # here, not at the top: its import is a second of each collection

    U = scipy.stats.ortho_group.rvs(6, random_state=RNG)
    V = scipy.stats.ortho_group.rvs(n, random_state=RNG)
    S = np.zeros((6, n))
    S[np.arange(len(s)), np.arange(len(s))] = s
    return U @ S @ V.T


@pytest.fixture(scope="module")
def ur5():
    return screwcli.load(erd("ur_description/urdf/ur5_robot.urdf"), tip="tool0")


@pytest.fixture(scope="module")
def elbow():
    return screwcli.load(str(BUNDLED / "elbow.urdf"), tip="tool")


# ---------------------------------------------------------------------------------------------- where things live
def test_singularity_keeps_the_names_it_had():
    # the split into conditioning and cases keeps every public name of screwcli.analysis.singularity where it was
    for name in ("singular_values", "rank", "manipulability", "conditioning", "default_tol", "Manipulability",
                 "Conditioning", "RTOL", "R_EXACT", "ROWS"):
        assert getattr(singularity, name) is getattr(conditioning, name), name
    for name in ("geometric_cases", "collinear_revolute", "parallel_coplanar_revolute", "intersecting_revolute",
                 "parallel_axes", "chain_cases", "Case", "CASES", "ANGLE_TOL", "LENGTH_TOL"):
        assert getattr(singularity, name) is getattr(cases, name), name
    assert set(singularity.__all__) <= set(dir(singularity))


# ---------------------------------------------------------------------------------------------- singular values, rank
@pytest.mark.parametrize("n", [7, 6, 3, 1])
def test_singular_values_match_scipy(n):
    J = random_jacobian((6, n))
    s = singular_values(J)
    assert s.shape == (min(6, n),)
    np.testing.assert_allclose(s, scipy.linalg.svdvals(J), rtol=1e-12)
    assert np.all(np.diff(s) <= 0)


def test_rank_default_tolerance_is_relative_and_tol_is_absolute():
    s = [3.0, 1.0, 1e-3, 1e-7, 1e-12, 0.0]
    J = with_singular_values(s, 6)
    assert rank(J) == 4  # 1e-12 and 0 are below 1e-9 * 3
    assert rank(J * 1e6) == 4  # scale-free
    assert rank(J, tol=1e-2) == 2
    assert rank(J, tol=1e-8) == 4
    assert rank(J, tol=1e-14) == 5
    assert rank(np.zeros((6, 4))) == 0
    assert rank(np.eye(6)[:, :3]) == 3


def test_rank_batch_with_array_tol():
    J = np.stack([with_singular_values([2, 1, 1e-4], 3), with_singular_values([2, 1, 1e-4], 3)])
    np.testing.assert_array_equal(rank(J, tol=np.array([1e-3, 1e-5])), [2, 3])


def test_bad_inputs_raise_screw_error():
    with pytest.raises(ScrewError, match="rows"):
        manipulability(np.eye(6), rows="translational")
    with pytest.raises(ScrewError, match="tol"):
        rank(np.eye(6), tol=-1.0)
    with pytest.raises(ScrewError, match="shape"):
        singular_values(np.ones(6))
    with pytest.raises(ScrewError, match="nan"):
        rank(np.full((6, 6), np.nan))


# ---------------------------------------------------------------------------------------------- manipulability
@pytest.mark.parametrize("n", [7, 6, 3])
def test_manipulability_by_definition(n):
    J = random_jacobian((6, n))
    m = manipulability(J)
    if n == 6:
        expected_yoshikawa = abs(np.linalg.det(J))
    elif n > 6:
        expected_yoshikawa = np.sqrt(np.linalg.det(J @ J.T))
    else:
        expected_yoshikawa = np.sqrt(np.linalg.det(J.T @ J))
    np.testing.assert_allclose(m.yoshikawa, expected_yoshikawa, rtol=1e-10)
    # the k = min(6, n) nonzero eigenvalues of the smaller Gram matrix are the squared singular values
    gram = J.T @ J if n <= 6 else J @ J.T
    eig = np.linalg.eigvalsh(gram)
    np.testing.assert_allclose(m.sigma_min, np.sqrt(eig.min()), rtol=1e-9)
    np.testing.assert_allclose(m.inverse_condition, np.sqrt(eig.min() / eig.max()), rtol=1e-9)
    np.testing.assert_allclose(m.inverse_condition, 1.0 / np.linalg.cond(J), rtol=1e-10)


@pytest.mark.parametrize("n", [7, 6, 3, 2])
@pytest.mark.parametrize("rows", ["linear", "angular"])
def test_manipulability_of_row_blocks(n, rows):
    J = random_jacobian((6, n))
    block = J[:3] if rows == "linear" else J[3:]
    m = manipulability(J, rows=rows)
    if n == 3:
        expected = abs(np.linalg.det(block))
    elif n > 3:
        expected = np.sqrt(np.linalg.det(block @ block.T))
    else:
        expected = np.sqrt(np.linalg.det(block.T @ block))
    np.testing.assert_allclose(m.yoshikawa, expected, rtol=1e-10)
    np.testing.assert_allclose(m.sigma_min, scipy.linalg.svdvals(block).min(), rtol=1e-10)


def test_manipulability_of_degenerate_jacobians():
    z = manipulability(np.zeros((6, 4)))
    assert (z.sigma_min, z.inverse_condition, z.yoshikawa) == (0.0, 0.0, 0.0)
    e = manipulability(np.zeros((6, 0)))
    assert (e.sigma_min, e.inverse_condition, e.yoshikawa) == (0.0, 0.0, 0.0)
    assert singular_values(np.zeros((2, 6, 0))).shape == (2, 0)
    # one unit column: sigma = 1, isotropic
    one = manipulability(np.eye(6)[:, :1])
    assert (one.sigma_min, one.inverse_condition, one.yoshikawa) == (1.0, 1.0, 1.0)


@pytest.mark.parametrize("batch", [(), (7,), (2, 3)])
def test_batch_equals_loop(batch):
    J = random_jacobian(batch + (6, 5))
    s, r, m = singular_values(J), rank(J), manipulability(J)
    lin = manipulability(J, rows="linear")
    assert s.shape == batch + (5,) and r.shape == batch and m.yoshikawa.shape == batch
    for idx in np.ndindex(*batch):
        np.testing.assert_allclose(s[idx], scipy.linalg.svdvals(J[idx]), rtol=1e-12)
        assert r[idx] == rank(J[idx])
        single = manipulability(J[idx])
        for got, want in zip(m, single, strict=True):
            np.testing.assert_allclose(got[idx], want, rtol=1e-12)
        np.testing.assert_allclose(lin.yoshikawa[idx], manipulability(J[idx], rows="linear").yoshikawa, rtol=1e-12)


def test_planar_2r_translational_yoshikawa(tmp_path):
    l1, l2 = 0.5, 0.3
    path = write_urdf(tmp_path, "planar2r", [("j1", "revolute", (0, 0, 0), (0, 0, 1), ""),
                                             ("j2", "revolute", (l1, 0, 0), (0, 0, 1), "")], tool=(l2, 0, 0))
    chain = screwcli.load(path)
    theta = RNG.uniform(-3, 3, size=(40, 2))
    theta[:3, 1] = [0.0, np.pi / 2, -np.pi / 2]
    J = chain.jacobian(theta, "hybrid")
    got = manipulability(J, rows="linear").yoshikawa
    np.testing.assert_allclose(got, l1 * l2 * np.abs(np.sin(theta[:, 1])), rtol=1e-10, atol=1e-15)
    # both rotations are about z: the angular rows have rank 1
    assert np.all(manipulability(J, rows="angular").sigma_min < 1e-12)
    # in 6D the two twists stay independent (distinct parallel axes): rank 2 = full rank, even stretched out
    report = analyze(chain, theta)
    assert report.full_rank == 2 and not report.singular.any()


# ---------------------------------------------------------------------------------------------- UR5
def ur5_q(**values):
    q = UR5_Q.copy()
    for name, v in values.items():
        q[UR5_JOINTS.index(name)] = v
    return q


def test_ur5_wrist_2_zero_has_four_parallel_axes(ur5):
    # wrist_2 = 0 turns wrist_3's axis back parallel to wrist_1's, so the y-axes of shoulder_lift, elbow,
    # wrist_1 and wrist_3 are parallel: four twists in a 3-dimensional space
    r = analyze(ur5, ur5_q(wrist_2_joint=0.0))
    assert r.singular and r.rank == 5 and r.full_rank == 6
    assert r.cases == (Case("parallel_axes", (LIFT, ELBOW, W1, W3)),)
    assert r.sigma_min < 1e-12


def test_ur5_elbow_zero_has_three_coplanar_axes(ur5):
    # a straight elbow puts the shoulder_lift, elbow and wrist_1 axes in one plane
    r = analyze(ur5, ur5_q(elbow_joint=0.0))
    assert r.singular and r.rank == 5
    assert r.cases == (Case("parallel_coplanar_revolute", (LIFT, ELBOW, W1)),)


def test_ur5_home_has_both(ur5):
    r = analyze(ur5, np.zeros(6))
    assert r.singular
    assert set(r.cases) == {Case("parallel_coplanar_revolute", (LIFT, ELBOW, W1)),
                            Case("parallel_axes", (LIFT, ELBOW, W1, W3))}


def test_ur5_generic_configuration_is_regular(ur5):
    # shoulder_lift, elbow and wrist_1 are always parallel, but three parallel axes out of one plane are no case
    r = analyze(ur5, UR5_Q)
    assert not r.singular and r.rank == 6
    assert r.cases == ()
    assert r.sigma_min > 1e-3 and 0 < r.inverse_condition < 1 and r.yoshikawa > 0


def test_ur5_near_a_singularity_is_regular_unless_tol_says_otherwise(ur5):
    q = ur5_q(wrist_2_joint=1e-6)
    assert not analyze(ur5, q).singular
    assert analyze(ur5, q).cases == ()  # 1e-6 rad is not parallel
    assert analyze(ur5, q, tol=1e-4).singular


def test_ur5_batch_equals_single(ur5):
    qs = np.array([UR5_Q, ur5_q(wrist_2_joint=0.0), ur5_q(elbow_joint=0.0), np.zeros(6),
                   ur5_q(wrist_2_joint=np.pi), ur5_q(elbow_joint=-0.4)]).reshape(2, 3, 6)
    r = analyze(ur5, qs)
    assert r.shape == (2, 3) and r.cases.shape == (2, 3) and r.singular_values.shape == (2, 3, 6)
    for idx in np.ndindex(2, 3):
        one = analyze(ur5, qs[idx])
        part = r[idx]
        assert part.shape == () and part.cases == one.cases == r.cases[idx]
        assert part.singular == one.singular and part.rank == one.rank
        np.testing.assert_allclose(part.singular_values, one.singular_values, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(part.yoshikawa, one.yoshikawa, rtol=1e-12, atol=1e-15)
    assert r.item(1, 1).cases == analyze(ur5, qs[1, 1]).cases
    assert [x.cases for x in r[0]] == list(r.cases[0])
    counts = case_counts(r)
    assert list(counts) == list(CASES)
    # wrist_2 at 0 or pi (3 of 6) -> parallel_axes; elbow at 0 (2 of 6) -> coplanar
    assert counts == {"collinear_revolute": 0, "parallel_coplanar_revolute": 2, "intersecting_revolute": 0,
                      "parallel_axes": 3}


def test_ur5_cases_are_sufficient_and_rank_does_not_depend_on_frame(ur5):
    q = RNG.uniform(-np.pi, np.pi, size=(300, 6))
    q[::3, 4] = 0.0
    q[1::4, 2] = np.pi
    q[2::5, 3] = 0.0
    r = analyze(ur5, q)
    has_case = np.array([len(c) > 0 for c in r.cases])
    assert has_case.sum() > 100
    assert np.all(r.singular[has_case])  # a case always means a singularity
    for frame in ("spatial", "body"):
        np.testing.assert_array_equal(analyze(ur5, q, frame=frame).rank, r.rank)


def test_report_to_dict_is_json(ur5):
    d = analyze(ur5, ur5_q(wrist_2_joint=0.0)).to_dict()
    assert set(d) == {"singular", "rank", "full_rank", "singular_values", "manipulability", "cases"}
    assert set(d["manipulability"]) == {"sigma_min", "inverse_condition", "yoshikawa"}
    assert d["cases"] == [{"case": "parallel_axes", "joints": [LIFT, ELBOW, W1, W3]}]
    assert d["singular"] is True and d["full_rank"] == 6
    json.dumps(d, allow_nan=False)
    with pytest.raises(ValueError):
        analyze(ur5, np.zeros((2, 6))).to_dict()


# ---------------------------------------------------------------------------------------------- MLS elbow manipulator
def test_elbow_wrist_singularity(elbow):
    # wrist2 at +-pi/2 turns wrist3's axis (y) onto wrist1's (z): both through the wrist centre
    for t5 in (np.pi / 2, -np.pi / 2):
        r = analyze(elbow, [0.2, 0.3, 0.9, 0.4, t5, 0.6])
        assert r.singular and r.rank == 5
        assert r.cases == (Case("collinear_revolute", ("wrist1", "wrist3")),)


def test_elbow_shoulder_singularity(elbow):
    # wrist centre on the waist axis: l1 cos(t2) + l2 cos(t2 + t3) = 0 (omega_2 = omega_3 = -x, arm along +y)
    l1, l2, t2 = 0.5, 0.3, np.pi / 3
    t3 = np.arccos(-l1 * np.cos(t2) / l2) - t2
    q = np.array([0.7, t2, t3, 0.4, 1.1, 0.6])
    np.testing.assert_allclose(elbow.fk(q)[:2, 3], 0.0, atol=1e-12)  # the tool sits at the wrist centre
    r = analyze(elbow, q)
    assert r.singular and r.rank == 5
    assert r.cases == (Case("intersecting_revolute", ("waist", "wrist1", "wrist2", "wrist3")),)


def test_elbow_stretched_out(elbow):
    # home: shoulder, elbow and wrist2 axes are parallel (-x) and in the plane z = l0
    r = analyze(elbow, np.zeros(6))
    assert r.singular and r.cases == (Case("parallel_coplanar_revolute", ("shoulder", "elbow", "wrist2")),)
    # elbow straight but the wrist turned: still singular (the wrist centre cannot move along the arm), yet no
    # case holds: the cases are sufficient, not necessary
    r = analyze(elbow, [0.2, 0.3, 0.0, 0.4, 0.5, 0.6])
    assert r.singular and r.rank == 5 and r.cases == ()


def test_elbow_generic_is_regular(elbow):
    r = analyze(elbow, [0.2, 0.3, 0.9, 0.4, 0.5, 0.6])
    assert not r.singular and r.rank == 6 and r.cases == ()


# ---------------------------------------------------------------------------------------------- small robots
def test_two_collinear_joints_are_singular_everywhere(tmp_path):
    path = write_urdf(tmp_path, "collinear", [("j1", "revolute", (0, 0, 0), (0, 0, 1), ""),
                                              ("j2", "revolute", (0, 0, 0.4), (0, 0, 1), ""),
                                              ("j3", "revolute", (0, 0.5, 0), (1, 0, 0), "")], tool=(0, 0.3, 0))
    chain = screwcli.load(path)
    q = RNG.uniform(-3, 3, size=(50, 3))
    r = analyze(chain, q)
    assert r.full_rank == 3
    assert np.all(r.singular) and np.all(r.rank == 2)
    assert all(c == (Case("collinear_revolute", ("j1", "j2")),) for c in r.cases)
    assert case_counts(r)["collinear_revolute"] == 50


def test_mimic_pair_on_one_axis_is_not_a_case(tmp_path):
    # j2 follows j1 on the same line: one variable, one Jacobian column (1 + 2) xi_1, not two collinear joints
    path = write_urdf(tmp_path, "mimic", [("j1", "revolute", (0, 0, 0), (0, 0, 1), ""),
                                          ("j2", "revolute", (0, 0, 0.4), (0, 0, 1),
                                           '<mimic joint="j1" multiplier="2"/>'),
                                          ("j3", "revolute", (0, 0.5, 0), (1, 0, 0), "")], tool=(0, 0.3, 0))
    chain = screwcli.load(path)
    assert chain.joint_names == ("j1", "j3")
    r = analyze(chain, RNG.uniform(-3, 3, size=(20, 2)))
    assert r.full_rank == 2 and not r.singular.any()
    assert all(c == () for c in r.cases)


def test_chain_without_variables(tmp_path):
    path = tmp_path / "fixed.urdf"
    path.write_text('<robot name="fixed"><link name="a"/><link name="b"/><joint name="f" type="fixed">'
                    '<parent link="a"/><child link="b"/><origin xyz="0 0 1"/></joint></robot>')
    chain = screwcli.load(str(path))
    r = analyze(chain, [])
    assert (r.rank, r.full_rank, bool(r.singular), r.cases) == (0, 0, False, ())
    assert r.singular_values.shape == (0,)
    rb = analyze(chain, np.zeros((3, 0)))
    assert rb.shape == (3,) and not rb.singular.any()


def test_scara_prismatic_along_parallel_axes_is_regular(tmp_path):
    # three parallel revolute axes and a prismatic joint along them: four "parallel" joints, but regular
    path = write_urdf(tmp_path, "scara", [("j1", "revolute", (0, 0, 0.4), (0, 0, 1), ""),
                                          ("j2", "revolute", (0.5, 0, 0), (0, 0, 1), ""),
                                          ("j3", "revolute", (0.3, 0, 0), (0, 0, 1), ""),
                                          ("j4", "prismatic", (0, 0, 0), (0, 0, 1), "")])
    chain = screwcli.load(path)
    r = analyze(chain, [0.3, 0.8, -0.5, 0.1])
    assert r.full_rank == 4 and not r.singular and r.cases == ()
    r = analyze(chain, [0.3, 0.0, -0.5, 0.1])  # stretched: j1, j2, j3 coplanar
    assert r.singular and r.cases == (Case("parallel_coplanar_revolute", ("j1", "j2", "j3")),)


# ---------------------------------------------------------------------------------------------- geometric cases
def dependent(twists, groups):
    """Every group's twists are linearly dependent (the cases are sufficient conditions)."""
    return all(np.linalg.matrix_rank(twists[list(g)], tol=1e-9) < len(g) for g in groups)


def test_five_parallel_axes_are_one_group():
    pts = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (2, 3, 1), (-1, 3, 5)]  # no three on one line in the xy-plane
    tw = np.array([revolute_twist((0, 0, 1 if i % 2 else -1), p) for i, p in enumerate(pts)])
    assert parallel_axes(tw) == ((0, 1, 2, 3, 4),)
    assert collinear_revolute(tw) == () and parallel_coplanar_revolute(tw) == ()
    assert intersecting_revolute(tw) == ()
    assert dependent(tw, parallel_axes(tw))


def test_coplanar_parallel_axes_and_one_off_the_plane():
    pts = [(0, 0, 0), (0, 1, 7), (0, -2.5, 3), (1, 0, 0)]  # three in the plane x = 0
    tw = np.array([revolute_twist((0, 0, 1), p) for p in pts])
    assert parallel_coplanar_revolute(tw) == ((0, 1, 2),)
    assert parallel_axes(tw) == ((0, 1, 2, 3),)
    assert geometric_cases(tw) == (("parallel_coplanar_revolute", (0, 1, 2)), ("parallel_axes", (0, 1, 2, 3)))
    assert dependent(tw, [(0, 1, 2)])


def test_axes_through_one_point():
    c = np.array([0.3, -0.2, 0.5])
    dirs = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1), (1, -2, 0.5)]
    tw = [revolute_twist(d, c) for d in dirs]
    tw.append(revolute_twist((1, 0, 0), c + [0, 0, 1]))  # parallel to the first, elsewhere
    tw = np.array(tw)
    assert intersecting_revolute(tw) == ((0, 1, 2, 3, 4),)
    assert dependent(tw, intersecting_revolute(tw))
    # two groups meeting at two points
    d = np.array([0.0, 0.0, 2.0])
    tw2 = np.array([revolute_twist(v, c) for v in dirs[:4]] + [revolute_twist(v, d) for v in dirs[1:]])
    assert intersecting_revolute(tw2) == ((0, 1, 2, 3), (4, 5, 6, 7))


def test_tolerances():
    c = np.zeros(3)
    dirs = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]
    tw = np.array([revolute_twist(d, c) for d in dirs])
    off = tw.copy()
    off[3] = revolute_twist(dirs[3], (0, 0, 1e-6))  # 1 micrometre off the common point
    assert intersecting_revolute(off) == ()
    assert intersecting_revolute(off, length_tol=1e-5) == ((0, 1, 2, 3),)
    near = tw.copy()
    near[3] = revolute_twist(dirs[3], (0, 0, 1e-12))  # rounding-sized
    assert intersecting_revolute(near) == ((0, 1, 2, 3),)
    a = np.array([revolute_twist((0, 0, 1), (0, 0, 0)), revolute_twist((1e-7, 0, 1), (0, 0, 0))])  # 1e-7 rad
    assert collinear_revolute(a) == ()
    assert collinear_revolute(a, angle_tol=1e-6) == ((0, 1),)
    b = np.array([revolute_twist((0, 0, 1), (0, 0, 0)), revolute_twist((0, 0, 1), (2e-9, 0, 0))])  # 2 nm apart
    assert collinear_revolute(b) == ()
    assert parallel_axes(np.concatenate([b, b])) == ((0, 1, 2, 3),)


def test_prismatic_joints_take_part_in_no_case():
    z = revolute_twist((0, 0, 1), (0, 0, 0))
    prism = np.array([0, 0, 1.0, 0, 0, 0])
    tw = np.array([z, revolute_twist((0, 0, 1), (1, 0, 0)), revolute_twist((0, 0, 1), (0, 1, 0)), prism])
    assert geometric_cases(tw, revolute=[True, True, True, False]) == ()
    with pytest.raises(ScrewError, match="revolute"):
        geometric_cases(tw)  # omega = 0 needs the prismatic flag


def test_collinear_groups_and_batches():
    a = revolute_twist((0, 0, 1), (0, 0, 0))
    b = revolute_twist((0, 0, -1), (0, 0, 3))  # same line, opposite direction
    c = revolute_twist((1, 0, 0), (0, 1, 0))
    d = revolute_twist((1, 0, 0), (5, 1, 0))
    tw = np.array([a, c, b, d])
    assert collinear_revolute(tw) == ((0, 2), (1, 3))
    batch = np.stack([tw, np.array([a, c, revolute_twist((0, 1, 0), (0, 0, 0)), d])])
    out = collinear_revolute(batch)
    assert out.shape == (2,) and out[0] == ((0, 2), (1, 3)) and out[1] == ((1, 3),)
    big = np.broadcast_to(tw, (3, 4) + tw.shape)
    all_cases = geometric_cases(big)
    assert all_cases.shape == (3, 4)
    assert all(x == (("collinear_revolute", (0, 2)), ("collinear_revolute", (1, 3))) for x in all_cases.flat)


def test_many_joints_stay_bounded():
    # a 30-joint planar snake: every axis parallel and in one plane; one group each, not C(30, 4) sets
    m = 30
    tw = np.array([revolute_twist((0, 0, 1), (0.1 * i, 0, 0)) for i in range(m)])
    out = geometric_cases(np.broadcast_to(tw, (50, m, 6)))
    expected = (("parallel_coplanar_revolute", tuple(range(m))), ("parallel_axes", tuple(range(m))))
    assert all(x == expected for x in out)
