"""Benchmark: batched fk + spatial Jacobian against a per-configuration Pinocchio loop, in the same run.

Run: ``make bench`` (or ``.venv/bin/python tests/benchmarks/bench_kinematics.py [--n 100000]``).
Prints a table of per-configuration times and the ratio; never fails on time (it is a program, not a test).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import best_of, erd_path, pinocchio_panda  # noqa: E402

import screwcli  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="configurations (default 100000)")
    ap.add_argument("--repeat", type=int, default=5, help="take the best of this many runs")
    args = ap.parse_args(argv)
    N = args.n
    path = erd_path("panda_description/urdf/panda.urdf")
    chain = screwcli.load(path, tip="panda_hand")
    rng = np.random.default_rng(0)
    Q = rng.uniform(chain.lower, chain.upper, (N, chain.n))

    from screwcli import _parallel

    threads = _parallel.workers()
    rows = []
    t_ours = best_of(lambda: chain.fk_jacobian(Q, "spatial"), args.repeat)
    rows.append((f"screw  chain.fk_jacobian(Q) (fk + J^s, one call, {threads} threads)", t_ours))
    os.environ["SCREW_THREADS"] = "1"
    t_one = best_of(lambda: chain.fk_jacobian(Q, "spatial"), args.repeat)
    rows.append(("screw  chain.fk_jacobian(Q), SCREW_THREADS=1", t_one))
    if threads == 1:
        os.environ.pop("SCREW_THREADS")
    else:
        os.environ["SCREW_THREADS"] = str(threads)
    t_fk = best_of(lambda: chain.fk(Q), args.repeat)
    rows.append(("screw  chain.fk(Q)", t_fk))
    t_j = best_of(lambda: chain.jacobian(Q, "spatial"), args.repeat)
    rows.append(("screw  chain.jacobian(Q, 'spatial')", t_j))
    t_jb = best_of(lambda: chain.jacobian(Q, "body"), args.repeat)
    rows.append(("screw  chain.jacobian(Q, 'body')", t_jb))

    try:
        from screwcli.analysis import singularity

        J = np.ascontiguousarray(chain.jacobian(Q))
        t_svd = best_of(lambda: singularity.singular_values(J), args.repeat)
        rows.append(("screw  singularity.singular_values(J) (batched SVD)", t_svd))
    except (ImportError, AttributeError):
        pass

    t_pin = None
    try:
        pin, model, data, fid, qp = pinocchio_panda(path, Q)

        def loop():
            for q in qp:
                pin.computeFrameJacobian(model, data, q, fid, pin.WORLD)

        def loop_with_pose():
            for q in qp:
                pin.computeJointJacobians(model, data, q)
                g = pin.updateFramePlacement(model, data, fid).homogeneous
                J = pin.getFrameJacobian(model, data, fid, pin.WORLD)
            return g, J

        # The same answers, checked on a sample before timing.
        g_ours, J_ours = chain.fk_jacobian(Q[:50])
        for k in range(50):
            Jp = pin.computeFrameJacobian(model, data, qp[k], fid, pin.WORLD)[:, : chain.n]
            pin.computeJointJacobians(model, data, qp[k])
            gp = pin.updateFramePlacement(model, data, fid).homogeneous
            assert np.allclose(Jp, J_ours[k], atol=1e-12, rtol=0) and np.allclose(gp, g_ours[k], atol=1e-12, rtol=0)
        t_pin = best_of(loop, max(1, args.repeat // 2))
        rows.append(("pinocchio loop: computeFrameJacobian(..., WORLD) per q", t_pin))
        t_pin2 = best_of(loop_with_pose, max(1, args.repeat // 2))
        rows.append(("pinocchio loop: pose + J (computeJointJacobians, frame)", t_pin2))
        pin_version = pin.__version__
    except ImportError:
        pin_version = "not installed (pip install pin)"

    tracemalloc.start()
    chain.fk_jacobian(Q[: min(N, 20_000)])
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    out_bytes = min(N, 20_000) * (16 + 6 * chain.n) * 8

    print(f"Panda (tip panda_hand, {chain.n} joints), {N:,} random configurations within limits")
    print(f"python {platform.python_version()}, numpy {np.__version__}, pinocchio {pin_version}, "
          f"{os.cpu_count()} cpus, {platform.machine()}")
    print()
    print(f"{'what':64} {'total s':>9} {'us/config':>10} {'vs pinocchio':>13}")
    print(f"{'':64} {'':>9} {'':>10} {'(throughput)':>13}")
    for name, t in rows:
        ratio = f"{t_pin / t:12.2f}x" if t_pin else ""
        print(f"{name:64} {t:9.3f} {t / N * 1e6:10.3f} {ratio:>13}")
    print()
    print(f"peak traced memory for 20,000 configurations: {peak / 1e6:.1f} MB "
          f"(of which the results themselves: {out_bytes / 1e6:.1f} MB); work is done in chunks of "
          f"{screwcli.kinematics.engine.CHUNK} configurations")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
