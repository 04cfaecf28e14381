"""Benchmark: ``screw scan`` of Panda configurations against a per-configuration Pinocchio loop plus
``numpy.linalg.svd`` doing the same work (pose, spatial Jacobian, singular values), in the same run.

Run: ``make bench`` (or ``.venv/bin/python tests/benchmarks/bench_scan.py [--n 100000] [--million]``).
Prints a table of per-configuration times and ratios; never fails on time (it is a program, not a test).

What is timed:

- ``scan``: the whole of :func:`screwcli.analysis.scan.scan` (sampling, fk + spatial Jacobian + joint twists in one
  sweep, the hybrid Jacobian, rank and the three manipulability measures, the four geometric cases, every
  statistic, the worst configurations' full reports), with the default threads and with one;
- its parts, one thread: the engine's sweep, ``conditioning.conditioning`` (extreme singular values, exact), the
  case search with its pre-filter, and numpy's batched SVD for comparison;
- the peer: for each configuration ``pinocchio.computeFrameJacobian(model, data, q, fid, pinocchio.WORLD)`` and
  ``np.linalg.svd(J, compute_uv=False)`` (what a user would write), and, as a stronger peer, the same loop
  collecting the Jacobians followed by one batched ``np.linalg.svd``.

Before timing, the answers are compared on a sample: Pinocchio's Jacobian equals the engine's, and the
singular-value measures the scan uses equal LAPACK's on the peer's matrices to 1e-12.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import tracemalloc
from contextlib import contextmanager
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import best_of, erd_path, pinocchio_panda  # noqa: E402

import screwcli  # noqa: E402
from screwcli.analysis.cases import chain_cases  # noqa: E402
from screwcli.analysis.scan import scan  # noqa: E402
from screwcli.kinematics.conditioning import R_EXACT, conditioning  # noqa: E402


@contextmanager
def threads(n: int | None):
    old = os.environ.get("SCREW_THREADS")
    if n is not None:
        os.environ["SCREW_THREADS"] = str(n)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("SCREW_THREADS", None)
        else:
            os.environ["SCREW_THREADS"] = old


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="configurations (default 100000)")
    ap.add_argument("--repeat", type=int, default=5, help="take the best of this many runs (the peer: half)")
    ap.add_argument("--million", action="store_true", help="also time a 1,000,000-sample scan and its memory")
    args = ap.parse_args(argv)
    N = args.n
    path = erd_path("panda_description/urdf/panda.urdf")
    chain = screwcli.load(path, tip="panda_hand")
    rng = np.random.default_rng(0)
    Q = rng.uniform(chain.lower, chain.upper, (N, chain.n))
    scan(chain, 20_000)  # warm up: the engine, the thread pool, numpy's caches

    rows = []
    t_scan = best_of(lambda: scan(chain, N), args.repeat)
    from screwcli._parallel import workers

    rows.append((f"screw  scan(panda, {N:,}), {workers()} threads (all of it)", t_scan))
    with threads(1):
        t_scan1 = best_of(lambda: scan(chain, N), args.repeat)
        rows.append((f"screw  scan(panda, {N:,}), 1 thread", t_scan1))
        g, Js, tw = chain.fk_jacobian_twists(Q, "spatial")
        t_fk = best_of(lambda: chain.fk_jacobian_twists(Q, "spatial"), args.repeat)
        rows.append(("  part: fk + J^s + joint twists, one sweep", t_fk))
        J = chain.jacobian(Q, "hybrid")
        t_cond = best_of(lambda: conditioning(J), args.repeat)
        rows.append(("  part: conditioning(J) (rank, measures)", t_cond))
        t_cases = best_of(lambda: chain_cases(chain, tw), args.repeat)
        rows.append(("  part: cases.chain_cases (pre-filter + search)   ", t_cases))
        t_svd = best_of(lambda: np.linalg.svd(J, compute_uv=False), max(1, args.repeat // 2))
        rows.append(("  for comparison: np.linalg.svd(J) batched (all sigmas)", t_svd))

    t_peer = None
    try:
        pin, model, data, fid, qp = pinocchio_panda(path, Q)
        arm = chain.n

        def peer():
            for q in qp:
                J = pin.computeFrameJacobian(model, data, q, fid, pin.WORLD)
                np.linalg.svd(J[:, :arm], compute_uv=False)

        def peer_batched_svd():
            Js = np.empty((N, 6, arm))
            for k, q in enumerate(qp):
                Js[k] = pin.computeFrameJacobian(model, data, q, fid, pin.WORLD)[:, :arm]
            np.linalg.svd(Js, compute_uv=False)

        def peer_jacobian_only():
            for q in qp:
                pin.computeFrameJacobian(model, data, q, fid, pin.WORLD)

        # The same answers, checked on a sample before timing.
        k = min(N, 2000)
        Jp = np.array([pin.computeFrameJacobian(model, data, qp[i], fid, pin.WORLD)[:, :arm] for i in range(k)])
        assert np.allclose(Jp, Js[:k], atol=1e-12, rtol=0), "Pinocchio's WORLD Jacobian differs from J^s"
        s = np.linalg.svd(Jp, compute_uv=False)
        c = conditioning(Jp)
        fast = s[:, -1] / s[:, 0] >= R_EXACT
        for got, want in [(c.sigma_max, s[:, 0]), (c.sigma_min, s[:, -1]), (c.yoshikawa, s.prod(axis=1))]:
            assert np.all(np.abs(got - want)[fast] <= 1e-12 * want[fast]), "conditioning differs from LAPACK"
        rep = max(1, args.repeat // 2)
        t_peer = best_of(peer, rep)
        rows.append(("pinocchio loop: computeFrameJacobian + np.linalg.svd per q", t_peer))
        rows.append(("pinocchio loop collecting J, then one batched np.linalg.svd", best_of(peer_batched_svd, rep)))
        rows.append(("pinocchio loop: computeFrameJacobian only (no svd)", best_of(peer_jacobian_only, rep)))
        pin_version = pin.__version__
    except ImportError:
        pin_version = "not installed (pip install pin)"

    print(f"Panda (tip panda_hand, {chain.n} joints), {N:,} random configurations within limits")
    print(f"python {platform.python_version()}, numpy {np.__version__}, pinocchio {pin_version}, "
          f"{os.cpu_count()} cpus, {platform.machine()}, load average {os.getloadavg()[0]:.2f} at the end")
    print()
    print(f"{'what':62} {'total s':>9} {'us/config':>10} {'vs peer':>9}")
    for name, t in rows:
        ratio = f"{t_peer / t:8.2f}x" if t_peer else ""
        print(f"{name:62} {t:9.3f} {t / N * 1e6:10.3f} {ratio:>9}")
    print()
    print("peer = the per-configuration Pinocchio loop with np.linalg.svd; best of several runs each")

    if args.million:
        M = 1_000_000
        t = time.perf_counter()
        r = scan(chain, M)
        t = time.perf_counter() - t
        tracemalloc.start()
        scan(chain, 200_000)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        print()
        print(f"scan(panda, {M:,}): {t:.2f} s ({t / M * 1e6:.2f} us/config), {r.near_singular:,} near-singular, "
              f"{r.singular:,} singular; peak traced memory of a 200,000-sample scan: {peak / 1e6:.1f} MB "
              f"(bounded by the batch of {r.batch:,} per thread, whatever the samples)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
