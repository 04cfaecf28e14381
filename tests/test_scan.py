"""Tests of screwcli.analysis.scan and of the fast paths it runs on (conditioning.conditioning, the case pre-filter).

Oracles: scipy.linalg.svdvals and np.linalg.svd for singular values; the full geometric-case search without
its pre-filter; the planar 2R arm's closed form l1 l2 |sin theta_2| and the analytic probability of
|sin theta_2| < c for theta_2 uniform on its limits; numpy's own generator for the samples.
"""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
import scipy.linalg
from conftest import BUNDLED, erd

import screwcli
from screwcli import ScrewError
from screwcli.analysis import singularity
from screwcli.analysis.cases import ANGLE_TOL, CASES, LENGTH_TOL, chain_cases, search
from screwcli.analysis.scan import PERCENTILES, THRESHOLD, Measure, plan, scan
from screwcli.kinematics.conditioning import R_EXACT, RTOL, conditioning, rank
from screwcli.kinematics.engine import reference_fk_jacobian

RNG = np.random.default_rng(20240612)
EPS = np.finfo(float).eps
L1, L2 = 0.5, 0.3  # robots/planar_2r.urdf


@pytest.fixture(scope="module")
def panda():
    return screwcli.load(erd("panda_description/urdf/panda.urdf"), tip="panda_hand")


@pytest.fixture(scope="module")
def ur5():
    return screwcli.load(erd("ur_description/urdf/ur5_robot.urdf"), tip="tool0")


@pytest.fixture(scope="module")
def planar():
    return screwcli.load(str(BUNDLED / "planar_2r.urdf"))


@pytest.fixture(scope="module")
def collinear():
    return screwcli.load(str(BUNDLED / "collinear_2r.urdf"))


def load(name: str, **kw):
    return screwcli.load(str(BUNDLED / f"{name}.urdf"), **kw)


def urdf(tmp_path, body: str) -> str:
    path = tmp_path / "r.urdf"
    links = "".join(f'<link name="{n}"/>' for n in "abcd")
    path.write_text(f'<robot name="r">{links}{body}</robot>')
    return str(path)


LIMITLESS = (
    '<joint name="spin" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>'
    '<joint name="slide" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0.3 0 0"/>'
    '<axis xyz="1 0 0"/></joint>'
    '<joint name="hinge" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0.2 0 0"/>'
    '<axis xyz="0 1 0"/></joint>'
)


# ---------------------------------------------------------------------------------------------- conditioning
def with_singular_values(s, r, n):
    import scipy.stats  # here, not at the top: its import is a second of each collection

    U = scipy.stats.ortho_group.rvs(r, random_state=RNG)
    V = scipy.stats.ortho_group.rvs(n, random_state=RNG)
    M = np.zeros((r, n))
    M[np.arange(len(s)), np.arange(len(s))] = s
    return U @ M @ V.T


def stress(shape, count=200):
    """Random, row-graded (metres and radians), log-uniformly conditioned, clustered and nearly singular."""
    r, n = shape
    k = min(r, n)
    out = []
    for t in range(count):
        kind = t % 5
        if kind == 0:
            J = RNG.normal(size=shape)
        elif kind == 1:
            J = RNG.normal(size=shape) * 10.0 ** RNG.uniform(-3, 1, size=(r, 1))
        elif kind == 2:
            s = np.sort(10.0 ** RNG.uniform(-4, 0, size=k))[::-1]
            s[0] = 1.0
            J = with_singular_values(s, r, n) * 10.0 ** RNG.uniform(-3, 3)
        elif kind == 3:
            s = np.full(k, 10.0 ** RNG.uniform(-2, 0)) * (1 + 1e-9 * RNG.normal(size=k))
            s[0] = 1.0
            J = with_singular_values(np.sort(s)[::-1], r, n)
        else:
            s = np.sort(RNG.uniform(0.1, 1, size=k))[::-1]
            s[-1] = 10.0 ** RNG.uniform(-12, -2)
            J = with_singular_values(s, r, n)
        out.append(J)
    return np.array(out)


@pytest.mark.parametrize("shape", [(6, 7), (6, 6), (6, 3), (3, 7), (3, 3), (6, 2), (2, 6), (6, 1), (6, 9)])
def test_conditioning_against_svdvals(shape):
    J = stress(shape)
    c = conditioning(J)
    ref = np.array([scipy.linalg.svdvals(x) for x in J])
    smax, smin = ref[:, 0], ref[:, -1]
    inv = smin / smax
    expected_rank = np.sum(ref > RTOL * np.maximum(1, smax)[:, None], axis=1)
    np.testing.assert_array_equal(c.rank, expected_rank)
    # the documented bounds: sigma_max to a few eps relative, sigma_min to a few eps * sigma_max absolute ...
    assert np.all(np.abs(c.sigma_max - smax) <= 16 * EPS * smax)
    assert np.all(np.abs(c.sigma_min - smin) <= 16 * EPS * smax)
    # ... which is 1e-12 relative above the cut-off, for the product of all singular values too
    fast = inv >= R_EXACT
    assert fast.sum() > 0.3 * len(J)
    assert np.all(np.abs(c.sigma_min - smin)[fast] <= 1e-12 * smin[fast])
    assert np.all(np.abs(c.yoshikawa - ref.prod(axis=1))[fast] <= 1e-12 * ref.prod(axis=1)[fast])
    assert np.all(np.abs(c.inverse_condition - inv)[fast] <= 1e-12 * inv[fast])


def test_conditioning_takes_lapack_values_below_the_cut_off():
    J = stress((6, 7), 100)
    c = conditioning(J)
    s = np.linalg.svd(J, compute_uv=False)
    slow = s[:, -1] / s[:, 0] < R_EXACT * 0.99
    assert slow.sum() > 10
    np.testing.assert_array_equal(c.sigma_min[slow], s[slow, -1])
    np.testing.assert_array_equal(c.sigma_max[slow], s[slow, 0])
    np.testing.assert_array_equal(c.yoshikawa[slow], np.prod(s[slow], axis=1))


def test_conditioning_on_robot_jacobians_and_the_gram_matrix_bound(panda):
    q = RNG.uniform(panda.lower, panda.upper, (3000, panda.n))
    J = panda.jacobian(q, "hybrid")
    c = conditioning(J)
    s = np.linalg.svd(J, compute_uv=False)
    fast = s[:, -1] / s[:, 0] >= R_EXACT
    rel = np.abs(c.sigma_min - s[:, -1]) / s[:, -1]
    assert rel[fast].max() <= 1e-12
    # why not eigvalsh(J J^T): its error grows as eps (sigma_max / sigma_min)^2, 1e-10 at the same cut-off
    gram = np.sqrt(np.linalg.eigvalsh(J @ np.swapaxes(J, -1, -2))[:, 0].clip(0))
    assert (np.abs(gram - s[:, -1]) / s[:, -1])[fast].max() > 10 * rel[fast].max()


def test_conditioning_rank_tolerance_and_degenerate_matrices():
    s = [3.0, 1.0, 1e-3, 1e-7, 1e-12, 0.0]
    J = with_singular_values(s, 6, 6)
    assert conditioning(J).rank == rank(J) == 4
    assert conditioning(J, tol=1e-2).rank == 2
    assert conditioning(np.stack([J, J]), tol=np.array([1e-2, 1e-8])).rank.tolist() == [2, 4]
    assert conditioning(J, tol=1e-14).rank == 5
    z = conditioning(np.zeros((6, 4)))
    assert (z.rank, z.sigma_max, z.sigma_min, z.inverse_condition, z.yoshikawa) == (0, 0.0, 0.0, 0.0, 0.0)
    e = conditioning(np.zeros((5, 6, 0)))
    assert e.rank.shape == (5,) and not e.yoshikawa.any()
    one = conditioning(np.eye(6)[:, :1])
    assert (one.sigma_min, one.inverse_condition, one.yoshikawa) == (1.0, 1.0, 1.0)
    with pytest.raises(ScrewError, match="rows"):
        conditioning(np.eye(6), rows="translational")
    for bad in (-1, np.nan, "x", [1e-3, 1e-4]):
        with pytest.raises(ScrewError, match="tol"):
            conditioning(np.eye(6), tol=bad)


@pytest.mark.parametrize("batch", [(), (1,), (3, 1, 2)])
def test_conditioning_batches(batch):
    J = RNG.normal(size=batch + (6, 7))
    c = conditioning(J)
    assert c.rank.shape == c.sigma_min.shape == batch
    for idx in np.ndindex(*batch):
        one = conditioning(J[idx])
        assert one.rank == c.rank[idx]
        np.testing.assert_allclose(one.sigma_min, c.sigma_min[idx], rtol=1e-14)
        np.testing.assert_allclose(one.yoshikawa, c.yoshikawa[idx], rtol=1e-14)


def test_conditioning_does_not_depend_on_threads(monkeypatch, panda):
    J = panda.jacobian(RNG.uniform(panda.lower, panda.upper, (20000, panda.n)), "hybrid")
    monkeypatch.setenv("SCREW_THREADS", "1")
    one = conditioning(J)
    monkeypatch.setenv("SCREW_THREADS", "2")
    two = conditioning(J)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------------------------------------- the case pre-filter
def same_cases(twists, revolute, **tol):
    args = (float(tol.get("angle_tol", ANGLE_TOL)), float(tol.get("length_tol", LENGTH_TOL)))
    a_ids, a_table = search(twists, revolute, *args, prefilter=True)
    b_ids, b_table = search(twists, revolute, *args, prefilter=False)
    got = [a_table[i] for i in a_ids]
    want = [b_table[i] for i in b_ids]
    assert got == want
    return want


def revolute_twist(axis, point):
    w = np.asarray(axis, dtype=float)
    w = w / np.linalg.norm(w)
    return np.concatenate([-np.cross(w, point), w])


@pytest.mark.parametrize("robot", ["ur5", "panda", "elbow", "stanford", "scara", "planar_2r", "collinear_2r"])
def test_prefilter_changes_no_answer_on_robots(robot, ur5, panda):
    chain = {"ur5": ur5, "panda": panda}.get(robot) or load(robot)
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    q = RNG.uniform(lo, hi, (3000, chain.n))
    # and special values, where axes line up: 0, +-pi/2, pi on a few joints at a time
    special = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi])
    for j in range(chain.n):
        q[j::7, j] = special[RNG.integers(0, 4, size=len(q[j::7]))]
        q[j::11, (j + 2) % chain.n] = 0.0
    if chain.variable_kinds[-1] == "prismatic":
        q[:, -1] = np.clip(q[:, -1], lo[-1], hi[-1])
    found = same_cases(chain.joint_twists(q), chain.revolute)
    if robot in ("ur5", "elbow", "collinear_2r"):
        assert sum(bool(c) for c in found) > 100  # the special values do produce cases


@pytest.mark.slow  # many configurations at the tolerances
def test_prefilter_changes_no_answer_near_the_tolerances():
    """Axes through one point, parallel families and nearly parallel crossing pairs, perturbed around the
    tolerances (1e-9) and well past them, at many scales and orientations."""
    batch = []
    for t in range(3000):
        scale = 10.0 ** RNG.uniform(-1, 1.5)
        c = RNG.normal(size=3) * scale
        kind = t % 4
        wobble = 10.0 ** RNG.uniform(-12, -2) * RNG.choice([0, 1], size=6)
        if kind == 0:  # concurrent
            dirs = RNG.normal(size=(6, 3))
            pts = [c + wobble[i] * scale * RNG.normal(size=3) for i in range(6)]
        elif kind == 1:  # parallel, some coplanar
            d = RNG.normal(size=3)
            dirs = np.array([d + wobble[i] * RNG.normal(size=3) for i in range(6)])
            u = np.cross(d, RNG.normal(size=3))
            pts = [c + RNG.normal() * u * scale + (wobble[i] * scale * RNG.normal(size=3)) for i in range(6)]
        elif kind == 2:  # nearly parallel pairs crossing far away
            d = RNG.normal(size=3)
            dirs = np.array([d + 10.0 ** RNG.uniform(-10, -2) * RNG.normal(size=3) for _ in range(6)])
            pts = [c + wobble[i] * RNG.normal(size=3) for i in range(6)]
        else:  # collinear pairs and a mixture
            d = RNG.normal(size=3)
            dirs = np.array([d, -d, RNG.normal(size=3), d + wobble[3] * RNG.normal(size=3), RNG.normal(size=3), d])
            pts = [c, c + 0.7 * d, c + wobble[2] * RNG.normal(size=3), c + 0.3 * d, RNG.normal(size=3),
                   c + wobble[5] * np.cross(d, RNG.normal(size=3))]
        perm = RNG.permutation(6)
        batch.append([revolute_twist(dirs[i], pts[i]) for i in perm])
    tw = np.array(batch)
    found = same_cases(tw, np.ones(6, dtype=bool))
    kinds = {case for res in found for case, _ in res}
    assert kinds == set(CASES)
    same_cases(tw, np.ones(6, dtype=bool), angle_tol=1e-6, length_tol=1e-6)
    same_cases(tw, np.ones(6, dtype=bool), angle_tol=1e-13, length_tol=1e-14)
    same_cases(tw, np.ones(6, dtype=bool), angle_tol=3e-3, length_tol=1e-3)  # coarser than the filter's cut-off
    same_cases(tw, np.array([True, True, False, True, True, True]))


def test_chain_cases_match_analyze(ur5):
    """Wiring, not an oracle: analyze reports what chain_cases finds (the cases' oracles are in test_singularity)."""
    q = RNG.uniform(-np.pi, np.pi, (500, 6))
    q[::3, 4] = 0.0
    q[1::4, 2] = 0.0
    ids, table = chain_cases(ur5, ur5.joint_twists(q))
    assert table[0] == ()
    assert [table[i] for i in ids] == list(singularity.analyze(ur5, q).cases)
    with pytest.raises(ScrewError, match="shape"):
        chain_cases(ur5, np.zeros((3, 5, 6)))


# ---------------------------------------------------------------------------------------------- sampling plans
def test_plan_uses_limits_and_pi_where_there_are_none(tmp_path, panda):
    p = plan(panda)
    assert p.varied == tuple(range(7))
    np.testing.assert_array_equal(p.lower, panda.lower)
    np.testing.assert_array_equal(p.upper, panda.upper)
    chain = screwcli.load(urdf(tmp_path, LIMITLESS))
    with pytest.raises(ScrewError, match=r"prismatic without limits.*--set slide=VALUE.*--vary"):
        plan(chain)
    p = plan(chain, fixed={"slide": 0.1})
    assert p.varied == (0, 2)
    np.testing.assert_array_equal(p.lower, [-np.pi, -np.pi])
    np.testing.assert_array_equal(p.upper, [np.pi, np.pi])
    assert p.fixed.tolist() == [0.0, 0.1, 0.0]
    assert plan(chain, vary=["hinge"]).varied == plan(chain, vary="hinge").varied == (2,)
    assert plan(chain, vary="hinge, spin").varied == (0, 2)
    q = p.sample(np.random.default_rng(0), 5000)
    assert np.all(q[:, 1] == 0.1) and q[:, 0].min() < -3.1 and q[:, 0].max() > 3.1


@pytest.mark.parametrize(("vary", "fixed", "match"), [
    (["shoulderr"], None, r"--vary: 'shoulderr' is not a joint.*did you mean shoulder"),
    (None, {"nope": 1.0}, r"--set: 'nope' is not a joint"),
    (["shoulder"], {"shoulder": 0.0}, "in --vary and in --set"),
    (["elbow", "elbow"], None, "listed twice"),
    ([], None, "names no joint"),
    (None, {"shoulder": 0.0, "elbow": 1.0}, "nothing to vary"),
    (None, {"elbow": float("nan")}, "not a finite number"),
    (None, {"elbow": "x"}, "not a number"),
])
def test_plan_refuses_bad_input(planar, vary, fixed, match):
    with pytest.raises(ScrewError, match=match):
        plan(planar, vary, fixed)


def test_bad_scan_arguments(planar):
    for kw, match in [({"samples": 0}, "samples"), ({"samples": -5}, "samples"), ({"samples": 2.5}, "samples"),
                      ({"seed": -1}, "seed"), ({"batch": 0}, "batch"), ({"threshold": -1}, "threshold"),
                      ({"threshold": float("inf")}, "threshold"), ({"tol": float("nan")}, "tol"),
                      ({"measure": "manipulability"}, "unknown measure"), ({"measure": "sigma_min:z"}, "rows")]:
        with pytest.raises(ScrewError, match=match):
            scan(planar, **{"samples": 10, **kw})


def test_measure_names():
    assert Measure.parse("yoshikawa:linear") == Measure("yoshikawa", "linear")
    assert str(Measure.parse(" sigma_min : angular ")) == "sigma_min:angular"
    assert str(Measure.parse("inverse_condition")) == "inverse_condition"


# ---------------------------------------------------------------------------------------------- the scan
def summary(r):
    """Everything a report says except the wall time, as comparable values."""
    return (r.samples, r.singular, r.near_singular, r.singular_without_case, r.subsample,
            {k: (d.min, d.max, d.mean, d.percentiles) for k, d in r.distributions.items()},
            r.histogram.edges.tolist(), r.histogram.counts.tolist(), r.case_counts, r.cases,
            [(w.sample, w.q.tolist(), w.value) for w in r.worst])


def test_reproducible_for_a_seed_whatever_the_batch_and_threads(monkeypatch, ur5):
    a = scan(ur5, 3000, seed=7)
    assert summary(scan(ur5, 3000, seed=7)) == summary(a)
    assert summary(scan(ur5, 3000, seed=7, batch=256)) == summary(a)
    monkeypatch.setenv("SCREW_THREADS", "1")
    assert summary(scan(ur5, 3000, seed=7, batch=1000)) == summary(a)
    assert summary(scan(ur5, 3000, seed=8)) != summary(a)


def test_samples_are_numpys_uniform_draws(ur5):
    r = scan(ur5, 2000, seed=3, worst=20, batch=300)
    p = plan(ur5)
    q = np.random.default_rng(3).uniform(p.lower, p.upper, (2000, ur5.n))
    for w in r.worst:
        np.testing.assert_array_equal(w.q, q[w.sample])
    # The worst are the lowest inverse_condition of all samples. Independently of the code under test: the
    # Jacobian from the plain reference POE (not the engine), its singular values by scipy's gesvd driver
    # (scan itself hands values this low to numpy's gesdd).
    g, Js = reference_fk_jacobian(ur5.twists, ur5.home, ur5.expand(q))
    Jh = Js.copy()
    Jh[:, :3] += np.cross(Js[:, 3:], g[:, :3, 3, None], axis=1)  # hybrid: v + omega x p, the tool origin's velocity
    s = np.array([scipy.linalg.svd(x, compute_uv=False, lapack_driver="gesvd") for x in Jh])
    exact = s[:, -1] / s[:, 0]
    assert [w.sample for w in r.worst] == np.lexsort((np.arange(2000), exact))[:20].tolist()
    np.testing.assert_allclose([w.value for w in r.worst], np.sort(exact)[:20], rtol=1e-9, atol=1e-18)


def test_collinear_robot_scans_as_always_singular(collinear):
    r = scan(collinear, 5000)
    assert r.full_rank == 2 and r.singular == 5000 and r.near_singular == 5000
    assert r.case_counts == {"collinear_revolute": 5000, "parallel_coplanar_revolute": 0,
                             "intersecting_revolute": 0, "parallel_axes": 0}
    assert [(c.case, c.joints, c.count) for c in r.cases] == [("collinear_revolute", ("joint1", "joint2"), 5000)]
    assert r.singular_without_case == 0
    assert all(int(w.report.rank) == 1 and w.report.singular for w in r.worst)


def test_planar_2r_stretched_has_no_translational_manipulability_but_full_rank(planar):
    r = scan(planar, 4000, vary=["shoulder"], measure="yoshikawa:linear")
    assert r.varied == ("shoulder",) and r.plan.fixed.tolist() == [0.0, 0.0]
    assert r.singular == 0 and r.full_rank == 2  # the 6 x 2 twist Jacobian keeps rank 2 ...
    assert r.near_singular == 4000  # ... but the tool cannot move along the arm: l1 l2 |sin 0| = 0
    assert r.distributions["yoshikawa:linear"].max < 1e-15
    assert r.distributions["sigma_min"].min > 0.1
    for w in r.worst:
        assert w.q[1] == 0.0 and not w.report.singular and int(w.report.rank) == 2


def test_planar_2r_near_singular_fraction_matches_the_analytic_one(planar):
    threshold, n = 0.02, 40000
    r = scan(planar, n, seed=11, measure="yoshikawa:linear", threshold=threshold)
    # l1 l2 |sin t2| < threshold with t2 uniform on [-a, a]: |t2| < asin(c) or pi - asin(c) < |t2| <= a
    a = planar.upper[1]
    assert planar.lower[1] == -a and a < np.pi
    c = math.asin(threshold / (L1 * L2))
    p = (2 * c + 2 * max(0.0, a - (np.pi - c))) / (2 * a)
    assert abs(r.near_singular / n - p) <= 4 * math.sqrt(p * (1 - p) / n)
    assert r.singular == 0
    # the measure itself is the closed form, at the worst samples
    for w in r.worst:
        np.testing.assert_allclose(w.value, L1 * L2 * abs(math.sin(w.q[1])), rtol=1e-9, atol=1e-16)


def test_percentiles_histogram_and_means_are_exact_for_small_scans(ur5):
    n = 3000
    r = scan(ur5, n, seed=5, bins=15)
    assert r.subsample == n and r.exact_percentiles
    p = plan(ur5)
    q = np.random.default_rng(5).uniform(p.lower, p.upper, (n, ur5.n))
    s = np.linalg.svd(ur5.jacobian(q, "hybrid"), compute_uv=False)
    exact = {"sigma_min": s[:, -1], "inverse_condition": s[:, -1] / s[:, 0], "yoshikawa": s.prod(axis=1)}
    for name, x in exact.items():
        d = r.distributions[name]
        np.testing.assert_allclose([d.percentiles[k] for k in PERCENTILES], np.percentile(x, PERCENTILES),
                                   rtol=1e-11)
        np.testing.assert_allclose([d.min, d.max, d.mean], [x.min(), x.max(), x.mean()], rtol=1e-11, atol=1e-18)
    h = r.histogram
    assert len(h.counts) <= 15 and h.counts.sum() == n and h.edges[0] == 0
    assert h.edges[-2] <= exact["inverse_condition"].max() < h.edges[-1]
    np.testing.assert_array_equal(np.histogram(exact["inverse_condition"], h.edges)[0], h.counts)
    assert r.near_singular == np.count_nonzero(exact["inverse_condition"] < THRESHOLD)
    assert r.singular == np.count_nonzero(s[:, -1] <= 1e-9 * np.maximum(1, s[:, 0]))


def test_percentiles_from_a_subsample_beyond_the_reservoir(planar):
    r = scan(planar, 20000, reservoir=4000, measure="yoshikawa:linear")
    assert r.subsample == 4000 and not r.exact_percentiles
    d = r.distributions["yoshikawa:linear"]
    # median of L1 L2 |sin t2| for t2 uniform on (about) [-pi, pi]: L1 L2 sin(pi / 4), within sampling error
    assert abs(d.percentiles[50] - L1 * L2 * math.sin(math.pi / 4)) < 0.01
    assert d.min <= d.percentiles[1] and d.percentiles[99] <= d.max


def test_case_counts_and_joint_sets(ur5):
    r = scan(ur5, 4000, vary=["shoulder_lift_joint", "elbow_joint"], fixed={"wrist_2_joint": 0.0})
    # wrist_2 at 0: the four parallel axes hold in every sample; a straight elbow almost never
    assert r.case_counts["parallel_axes"] == 4000 and r.singular == 4000
    assert r.cases[0].joints == ("shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_3_joint")
    assert r.cases[0].count == 4000 and r.singular_without_case == 0


@pytest.mark.slow  # a long scan
def test_progress_and_memory_bounded_by_the_batch(monkeypatch, planar):
    from screwcli.analysis import scan as module

    sizes = []
    sample = module.Plan.sample

    def spy(self, rng, size):
        sizes.append(size)
        return sample(self, rng, size)

    monkeypatch.setattr(module.Plan, "sample", spy)
    seen = []
    n, batch = 400_000, 1000
    scan(planar, 2000)  # warm: the engine, the thread pool, numpy's caches

    def peak(samples, **kw):
        tracemalloc.start()
        r = scan(planar, samples, batch=batch, reservoir=1000, **kw)
        top = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return r, top

    sizes.clear()
    r, big = peak(n, progress=lambda done, total: seen.append((done, total)))
    assert r.samples == n and sum(sizes) == n and max(sizes) == batch
    assert seen[-1] == (n, n) and [d for d, _ in seen] == sorted(d for d, _ in seen)
    _, small = peak(n // 20)
    assert big < 1.25 * small  # twenty times the samples, the same memory
    assert big < n * 8  # and less than one float per sample


def test_worst_ties_go_to_the_earliest_samples(collinear):
    r = scan(collinear, 1000, worst=4, batch=64)
    values = [w.value for w in r.worst]
    assert values == sorted(values)
    assert len(r.worst) == 4
    assert scan(collinear, 1000, worst=0).worst == ()
