"""The bounds on values and counts (issue #22 items 2 and 3, docs/limits.md): joint values and target positions
within ±1e100, FK and Jacobians finite everywhere within them, quaternions of any finite scale, and the strict
parser of counts and lists that the command line's options use."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import examples

import screwcli
from screwcli import ScrewError
from screwcli.constants import MAX_MAGNITUDE
from screwcli.kinematics import ik
from screwcli.model.parse import fields, whole

SLIDES = """<robot name="slides"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="x" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="1e100 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-1e100" upper="1e100" effort="1" velocity="1"/></joint>
  <joint name="y" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0 -1e100 0"/>
    <axis xyz="0 1 0"/></joint>
  <joint name="spin" type="continuous"><parent link="c"/><child link="d"/><origin xyz="1e100 1e100 1e100"/>
    <axis xyz="0 0 1"/></joint>
</robot>"""


@pytest.fixture(scope="module")
def slides(tmp_path_factory):
    path = tmp_path_factory.mktemp("limits") / "slides.urdf"
    path.write_text(SLIDES)
    return screwcli.load(str(path))


big = st.floats(min_value=-MAX_MAGNITUDE, max_value=MAX_MAGNITUDE, allow_nan=False)


@settings(max_examples=examples(60), deadline=None)
@given(st.tuples(big, big, big))
def test_within_the_bounds_every_answer_is_finite(slides, q):
    with np.errstate(over="raise", invalid="raise", divide="raise"):  # no overflow, even one hidden later
        g, J = slides.fk_jacobian(np.array(q), "hybrid")
        Jb = slides.jacobian(np.array(q), "body")
    assert np.all(np.isfinite(g)) and np.all(np.isfinite(J)) and np.all(np.isfinite(Jb))
    np.testing.assert_allclose(g[:3, 3], [2e100 + q[0], q[1], 1e100], rtol=1e-12, atol=1e88)


@settings(max_examples=examples(40), deadline=None)
@given(st.integers(0, 2), st.one_of(st.floats(min_value=1.0000001e100, max_value=1.7e308),
                                    st.sampled_from([math.inf, -math.inf, math.nan, -1e101, 1e300])))
def test_beyond_the_bounds_the_joint_and_value_are_named(slides, j, x):
    q = np.zeros(3)
    q[j] = x
    name = slides.joint_names[j]
    with pytest.raises(ScrewError, match=rf"joint '{name}' = "):
        slides.fk(q)
    batch = np.zeros((4, 3))
    batch[2, j] = x
    with pytest.raises(ScrewError, match=rf"configuration \[2\]: joint '{name}'"):
        slides.fk(batch)


def test_the_bound_is_the_loaders_for_urdf_origins():
    from screwcli.model import loader

    assert loader.MAX_MAGNITUDE == MAX_MAGNITUDE == 1e100


def test_target_positions_are_bounded():
    chain = screwcli.load("elbow")
    T = np.repeat(np.eye(4)[None], 3, 0)
    T[1, :3, 3] = [0.0, -1e300, 0.0]
    with pytest.raises(ScrewError, match=r"target position \[1\]: y = -1e\+300 m is beyond ±1e\+100 m"):
        chain.ik(T)
    with pytest.raises(ScrewError, match=r"position: x = 1e\+300 m"):
        ik.pose([1e300, 0, 0], rpy=[0, 0, 0])
    with pytest.raises(ScrewError, match=r"target position: z = 1e\+101 m"):
        chain.ik([0, 0, 1e101], position_only=True)
    far = chain.ik(ik.pose([0, 0, 1e50], rpy=[0, 0, 0]), restarts=1)  # unreachable but finite: a clean failure
    assert not far.success and np.isfinite(far.position_error) and far.position_error > 9e49


scales = st.integers(-307, 307).map(lambda k: 10.0**k)
unit = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(lambda v: np.linalg.norm(v) > 1e-3)


@settings(max_examples=examples(200), deadline=None)
@given(unit, scales)
def test_a_quaternion_of_any_scale_is_its_rotation(v, scale):
    """Scaled before squaring: 1e300 and 1e-300 give the rotation of the unit quaternion (scipy's, as x y z w)."""
    Q = np.array(v) * scale
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        R = ik.pose([0, 0, 0], quaternion_wxyz=Q)[:3, :3]
    want = Rotation.from_quat([v[1], v[2], v[3], v[0]]).as_matrix()
    np.testing.assert_allclose(R, want, atol=1e-12)


@pytest.mark.parametrize("Q", [[1e300, 1e300, 0, 0], [1e-300, 0, 0, 0], [5e-324, 0, 0, 5e-324],
                               [1.7e308, -1.7e308, 1.7e308, 1.7e308]])
def test_the_quaternions_of_the_issue(Q):
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        R = ik.pose([0, 0, 0], quaternion_wxyz=Q)[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)


def test_only_a_zero_quaternion_is_refused():
    with pytest.raises(ScrewError, match="zero norm"):
        ik.pose([0, 0, 0], quaternion_wxyz=[0, 0, 0, -0.0])


# ---------------------------------------------------------------------------------------------- the parser
@given(st.integers(0, 10**6))
def test_whole_reads_every_count_in_range(n):
    assert whole(str(n), "--restarts", most=10**6) == n
    assert whole(f"+{n}", "--restarts", most=10**6) == n


@given(st.integers(1, 6))
def test_whole_reads_exponents_that_are_whole(k):
    assert whole(f"1e{k}", "--samples", least=1) == 10**k


@given(st.integers(10**6 + 1, 10**40))
def test_whole_refuses_counts_above_the_bound_naming_it(n):
    with pytest.raises(ScrewError, match=r"--restarts: .* expected a whole number >= 0 and <= 1,000,000"):
        whole(str(n), "--restarts", most=10**6)


@pytest.mark.parametrize("text", ["1.5", "-1", "1_0", "\u0663", "\uff18\uff10\uff10", " 5", "5 ", "0x10", "nan",
                                  "inf", "1e400", "", "9" * 5000, "1e6.5", "--1"])
def test_whole_refuses_what_is_not_a_count(text):
    with pytest.raises(ScrewError, match="--samples"):
        whole(text, "--samples", least=1, most=10**9)


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=6),
       st.sampled_from([",", ", ", " ", "  ", "\t", " ,"]))
def test_fields_split_by_commas_or_white_space(values, sep):
    text = sep.join(repr(v) for v in values)
    assert fields(text, "--q0") == [repr(v) for v in values]


@pytest.mark.parametrize("text", ["1,,2", ",1", "1,", "1, ,2"])
def test_fields_refuse_an_empty_field(text):
    with pytest.raises(ScrewError, match="empty field"):
        fields(text, "--view")


def test_fields_count():
    with pytest.raises(ScrewError, match=r"--view: '1,2,3' must have 2 numbers, has 3"):
        fields("1,2,3", "--view", count=2)
