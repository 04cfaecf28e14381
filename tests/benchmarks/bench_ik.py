"""Benchmark: 10,000 reachable Panda targets solved by chain.ik (one batched call, and the first 1,000 of them in
another) and by per-target peers.

Run: ``.venv/bin/python tests/benchmarks/bench_ik.py [--n 10000] [--small 1000] [--pin-n 2000]``. The targets are
the poses of random configurations within the joint limits, so every one has a solution. A batch of 1,000 should
cost per target no more than about 1.5x a batch of 10,000 (the restarts of the targets still unsolved run
together, so the batch does not wait on its worst target). The peers, measured in the same run:

- a per-target Pinocchio loop of the same damped Newton method (error ``log6(oMf^-1 oMdes)``, the ``LOCAL``
  frame Jacobian, the same adaptive damping, limits, stopping rules, starts and tolerance), on the first
  ``--pin-n`` targets;
- the closed-loop IK of Pinocchio's documentation as written there (fixed damping 1e-12, step 0.1, at most
  1000 iterations, from the neutral configuration, its own tolerance ``|err| < 1e-4``), on ``--doc-n`` targets;
- the Robotics Toolbox's ``ik_LM`` (its C++ Levenberg-Marquardt) on its own Panda model (``models.ETS.Panda``),
  where ``roboticstoolbox-python`` is installed (it is not a test extra: it brings ~50 MB of meshes).

It also times the numeric solver seeded from closed forms of the chain with joint 7 locked (``Chain._seeded_ik``,
#17 item 4: what ``auto`` would do on a redundant arm if it paid) on the same targets.

Prints success rate, median and worst residual, solves per second and the ratio to the Pinocchio loop; never
fails on time (a program, not a test).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import cpu, erd_path, pinocchio_panda  # noqa: E402

import screwcli  # noqa: E402
from screwcli.kinematics import ik  # noqa: E402


class Row:
    def __init__(self, what, n, seconds, success, perr, rerr, cpu=None):
        self.what, self.n, self.seconds, self.cpu = what, n, seconds, cpu
        self.success = np.asarray(success, dtype=bool)
        self.perr, self.rerr = np.asarray(perr, dtype=float), np.asarray(rerr, dtype=float)

    @property
    def rate(self) -> float:
        return self.n / self.seconds

    @property
    def cpu_us(self) -> float:
        """CPU microseconds per target (this process's, which a shared machine's other jobs do not add to)."""
        return 1e6 * self.cpu / self.n if self.cpu is not None else float("nan")


def pinocchio_loop(path, chain, T, tol, restarts, seed):
    """The same damped Newton as chain.ik, one target at a time, on Pinocchio's model."""
    pin, model, data, fid, _ = pinocchio_panda(path, np.zeros((1, chain.n)))
    lo, hi, n = chain.lower, chain.upper, chain.n
    tol_p, tol_r = tol
    S = ik.starts(chain, restarts, seed=seed)
    qp = np.zeros(model.nq)

    def evaluate(q, oMdes):
        qp[:n] = q
        pin.framesForwardKinematics(model, data, qp)
        rel = data.oMf[fid].actInv(oMdes)
        e = pin.log6(rel).vector
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL)[:, :n]
        return e, J, float(np.linalg.norm(rel.translation)), float(np.linalg.norm(e[3:]))

    turn = 2 * np.pi

    def project(x):  # a joint past a limit comes back a turn where that is within its range, else is clipped
        down, up = x - turn * np.ceil((x - hi) / turn), x + turn * np.ceil((lo - x) / turn)
        x = np.where((x > hi) & (down >= lo), down, np.where((x < lo) & (up <= hi), up, x))
        return np.clip(x, lo, hi), (x > hi) | (x < lo)

    def step(J, e, lam):
        A = J @ J.T
        s = np.trace(A) / 6
        return J.T @ np.linalg.solve(A + lam * (s if s > 0 else 1.0) * np.eye(6), e)

    def descend(q, oMdes):
        q = project(q)[0]
        e, J, pe, re = evaluate(q, oMdes)
        cost, mark, lam = e @ e, e @ e, ik.LAMBDA0
        if pe <= tol_p and re <= tol_r:
            return q, True, pe, re
        for it in range(1, ik.MAX_ITER + 1):
            qn, clipped = project(q + step(J, e, lam))
            blocked = clipped & (qn == q)
            if blocked.any():  # freeze the joints pressed against a limit they sit on, and solve again
                qn = project(q + step(J * ~blocked, e, lam))[0]
            en, Jn, pn, rn = evaluate(qn, oMdes)
            if en @ en < cost:
                q, e, J, cost, pe, re = qn, en, Jn, en @ en, pn, rn
                lam = max(lam * ik.SHRINK, ik.LAMBDA_MIN)
                if pe <= tol_p and re <= tol_r:
                    return q, True, pe, re
            else:
                lam *= ik.GROW
                if lam > ik.LAMBDA_MAX:
                    break
            if it % ik.WINDOW == 0:
                if not cost < 0.5 * mark:
                    break
                mark = cost
        return q, False, pe, re

    success, perr, rerr = [], [], []
    for t in T:
        oMdes = pin.SE3(t[:3, :3].copy(), t[:3, 3].copy())
        best = None
        for s in S:
            q, ok, pe, re = descend(s, oMdes)
            if ok:
                best = (ok, pe, re)
                break
            if best is None or max(pe / tol_p, re / tol_r) < max(best[1] / tol_p, best[2] / tol_r):
                best = (ok, pe, re)
        success.append(best[0])
        perr.append(best[1])
        rerr.append(best[2])
    return success, perr, rerr


def pinocchio_documentation(path, chain, T):
    """The closed-loop inverse kinematics example of Pinocchio's documentation, as written there."""
    pin, model, data, fid, _ = pinocchio_panda(path, np.zeros((1, chain.n)))
    eps, it_max, dt, damp = 1e-4, 1000, 1e-1, 1e-12
    success, perr, rerr = [], [], []
    for t in T:
        oMdes = pin.SE3(t[:3, :3].copy(), t[:3, 3].copy())
        q = pin.neutral(model)
        ok = False
        for _ in range(it_max):
            pin.framesForwardKinematics(model, data, q)
            iMd = data.oMf[fid].actInv(oMdes)
            err = pin.log(iMd).vector
            if np.linalg.norm(err) < eps:
                ok = True
                break
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            J = -np.dot(pin.Jlog6(iMd.inverse()), J)
            v = -J.T.dot(np.linalg.solve(J.dot(J.T) + damp * np.eye(6), err))
            q = pin.integrate(model, q, v * dt)
        pin.framesForwardKinematics(model, data, q)
        rel = data.oMf[fid].actInv(oMdes)
        success.append(ok)
        perr.append(np.linalg.norm(rel.translation))
        rerr.append(np.linalg.norm(pin.log(rel.rotation)))
    return success, perr, rerr


def robotics_toolbox(n, seed):
    """``ik_LM`` of the Robotics Toolbox on its own Panda model, for ``n`` targets of its own FK."""
    import roboticstoolbox as rtb

    panda = rtb.models.ETS.Panda()
    rng = np.random.default_rng(seed)
    lo, hi = panda.qlim
    Q = rng.uniform(lo, hi, (n, panda.n))
    T = [panda.fkine(q).A for q in Q]
    t = time.perf_counter()
    # its tol bounds E = e^T e / 2 over the error e = (position, angle-axis): 1e-19 is |e| below ~4.5e-10
    sols = [panda.ik_LM(Tep, tol=1e-19, joint_limits=True) for Tep in T]
    seconds = time.perf_counter() - t
    success, perr, rerr = [], [], []
    for s, Tep in zip(sols, T, strict=True):
        q = np.asarray(s.q)
        g = panda.fkine(q).A
        success.append(bool(s.success) and bool(np.all((q >= lo) & (q <= hi))))
        perr.append(np.linalg.norm(g[:3, 3] - Tep[:3, 3]))
        c = np.clip((np.trace(g[:3, :3].T @ Tep[:3, :3]) - 1) / 2, -1, 1)
        rerr.append(np.arccos(c))
    return Row(f"roboticstoolbox {rtb.__version__} ik_LM on its ETS Panda (per target)", n, seconds, success, perr,
               rerr)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000, help="targets for chain.ik (default 10000)")
    ap.add_argument("--small", type=int, default=1_000, help="the first of them, as a small batch (default 1000)")
    ap.add_argument("--repeat", type=int, default=3, help="chain.ik calls timed, the fastest kept (default 3)")
    ap.add_argument("--pin-n", type=int, default=2_000, help="of them, for the Pinocchio loop (default 2000)")
    ap.add_argument("--doc-n", type=int, default=200, help="of them, for Pinocchio's documented loop (default 200)")
    ap.add_argument("--rtb-n", type=int, default=1_000, help="targets for the Robotics Toolbox (default 1000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-seeded", dest="seeded", action="store_false",
                    help="leave out the numeric solver seeded from closed forms with joint 7 locked")
    args = ap.parse_args(argv)
    path = erd_path("panda_description/urdf/panda.urdf")
    chain = screwcli.load(path, tip="panda_hand")
    rng = np.random.default_rng(args.seed)
    Q = rng.uniform(chain.lower, chain.upper, (args.n, chain.n))
    T = chain.fk(Q)
    tol = ik.tolerances(chain)

    from screwcli import _parallel

    threads = _parallel.workers()
    rows = []

    def timed(targets, method="numeric"):  # the fastest of --repeat calls (the answers are the same each time)
        best, cpu = float("inf"), float("inf")
        for _ in range(args.repeat):
            t, c = time.perf_counter(), time.process_time()
            r = chain.ik(targets, seed=args.seed, method=method)
            best, cpu = min(best, time.perf_counter() - t), min(cpu, time.process_time() - c)
        return r, best, cpu

    r, seconds, cpu_s = timed(T)
    rows.append(Row(f"screw  chain.ik(T, method='numeric'), {args.n:,} targets", args.n, seconds, r.success,
                    r.position_error, r.rotation_error, cpu_s))
    big = rows[-1]
    s = min(args.small, args.n)
    small_r, seconds, cpu_s = timed(T[:s])
    rows.append(Row(f"screw  chain.ik(T[:{s:,}], method='numeric'), {s:,} targets", s, seconds, small_r.success,
                    small_r.position_error, small_r.rotation_error, cpu_s))
    small = rows[-1]
    same_small = np.array_equal(small_r.q, r.q[:s])
    if args.seeded:  # #17 item 4: the same solver, the targets its first start misses seeded from locked closed forms
        for targets in (T, T[:s]):
            best, cpu_best = float("inf"), float("inf")
            for _ in range(args.repeat):
                t, c = time.perf_counter(), time.process_time()
                sr = chain._seeded_ik(targets, seed=args.seed)
                best, cpu_best = min(best, time.perf_counter() - t), min(cpu_best, time.process_time() - c)
            rows.append(Row(f"screw  seeded from joint 7 locked (Chain._seeded_ik), {len(targets):,} targets",
                            len(targets), best, sr.success, sr.position_error, sr.rotation_error, cpu_best))
    iterations = r.iterations
    os.environ["SCREW_THREADS"] = "1"
    r1 = chain.ik(T[: args.n // 2], seed=args.seed, method="numeric")  # half the batch, 1 thread: the same answers
    same = np.array_equal(r.q[: args.n // 2], r1.q)
    os.environ.pop("SCREW_THREADS")
    m = min(args.pin_n, args.n)
    t, c = time.perf_counter(), time.process_time()
    pin_row = Row(f"pinocchio loop: the same damped Newton, per target ({m:,})", m, 0.0,
                  *pinocchio_loop(path, chain, T[:m], tol, ik.RESTARTS, args.seed))
    pin_row.seconds, pin_row.cpu = time.perf_counter() - t, time.process_time() - c
    rows.append(pin_row)
    d = min(args.doc_n, args.n)
    if d:
        t = time.perf_counter()
        doc = Row(f"pinocchio documentation's CLIK loop (dt 0.1, eps 1e-4) ({d:,})", d, 0.0,
                  *pinocchio_documentation(path, chain, T[:d]))
        doc.seconds = time.perf_counter() - t
        rows.append(doc)
    try:
        rows.append(robotics_toolbox(args.rtb_n, args.seed))
    except ImportError:
        print("roboticstoolbox-python is not installed here: its ik_LM is not measured")

    tracemalloc.start()
    chain.ik(T[:2000], seed=args.seed, method="numeric")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()

    print(f"Panda (tip panda_hand, 7 joints), {args.n:,} reachable targets (FK of random q within limits); "
          f"{cpu()}; load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"success: position error <= {tol[0]:.3g} m and rotation error <= {tol[1]:.3g} rad, within the limits")
    print(f"{'what':<66} {'success':>8} {'median m':>9} {'worst m':>9} {'worst rad':>9} {'solves/s':>9} "
          f"{'us each':>8} {'vs pin':>7} {'CPU us':>8} {'vs pin':>7}")
    base = pin_row.rate
    for row in rows:
        ok = row.success
        print(f"{row.what:<66} {100 * ok.mean():7.2f}% {np.median(row.perr):9.1e} {np.max(row.perr):9.1e} "
              f"{np.max(row.rerr):9.1e} {row.rate:9,.0f} {1e6 / row.rate:8.1f} {row.rate / base:6.2f}x "
              f"{row.cpu_us:8.1f} {pin_row.cpu_us / row.cpu_us:6.2f}x")
    print(f"chain.ik per target, {small.n:,} targets against {big.n:,}: {big.rate / small.rate:.2f}x by wall time, "
          f"{small.cpu_us / big.cpu_us:.2f}x by CPU time (goal <= about 1.5x); the same answers for the first "
          f"{small.n:,} in both calls: {same_small}")
    print(f"chain.ik: iterations per target median {np.median(iterations):.0f}, mean {np.mean(iterations):.1f}, "
          f"max {np.max(iterations)}; the same answers for half the batch on 1 thread: {same}")
    print(f"peak traced memory of chain.ik on 2,000 targets: {peak / 1e6:.1f} MB (a pool of at most {ik.CHUNK:,} "
          "(target, start) pairs)")
    print(f"SCREW_THREADS={threads}: chain.ik runs on one thread (its many small numpy calls hold the GIL)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
