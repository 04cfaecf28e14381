"""Benchmark: closed-form IK, every solution of each pose, batched (chain.ik_all), against EAIK's C++ on the same
poses, and the numeric solver on the same poses.

Run: ``.venv/bin/python tests/benchmarks/bench_ik_analytic.py [--n 10000] [--loop-n 2000] [--numeric-n 1000]``.

For the UR5 (example-robot-data, ranges of one turn: ``ur5_limited``), a spherical-wrist industrial arm (the KUKA
KR 6 R900's geometry, tests/industrial.py), the MLS elbow (bundled) and the Panda with joint 7 locked (a spherical
shoulder), and the four arms of tests/sixr.py (the families of subproblems 5 and 6 and EAIK's others: a spherical
wrist with a general 3R position or with axes 1 and 2 parallel, three parallel axes 1-3 with 5 and 6 meeting, three
parallel axes 2-4 alone), ``--n`` poses of random configurations are solved:

- ``chain.ik_all(T, unique=True, limits=False)``: all closed-form solutions of every pose, polished on the true
  chain, one batched call (``limits=False``: every solution, as EAIK returns them), on the library's threads
  (``SCREW_THREADS``, default the usable cores) and on one thread;
- EAIK (``pip install EAIK``) built from the same joint axes and offsets (``eaik.IK_HP.HPRobot(H, P)``: the six
  joints alone, the tool at the last joint's frame turned to the base's orientation at home, the form its URDF
  reader builds): its ``IK_batched`` on the same poses with its default 4 worker threads and with 1, and its
  one-pose ``IK`` in a Python loop (``--loop-n``);
- ``chain.ik(T, method="numeric")`` on the first ``--numeric-n`` poses (one answer per pose, not all of them).

Prints per-pose times (the best of ``--repeat`` calls), the mean number of exact solutions per pose and the worst
residual; names the CPU and the load average at the start (the machine may be shared: read the ratios within one
run). For EAIK both the solutions it does not flag least squares and (on the first ``--check-n`` poses) the
distinct ones its own forward kinematics says reach the pose within 1e-9 (EAIK 1.2.2 flags every solution of its
subproblem-5 family least squares), and how often its set equals ours there. ``--robots WORD`` keeps the robots
whose name holds it. Never fails on time (a program, not a test).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from industrial import kr6_urdf  # noqa: E402
from sixr import GEOMETRIES, six_joint_urdf  # noqa: E402

import screwcli  # noqa: E402


def cpu() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in out.splitlines():
            if line.startswith("Model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def poses(chain, n, seed, lock=None):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    q = rng.uniform(lo, hi, (n, chain.n))
    for name, v in (lock or {}).items():
        q[:, chain.joint_names.index(name)] = v
    return chain.fk(q)


REPEAT = 3


def timed(f, *a, **k):
    """``(f's result, the shortest wall time of REPEAT calls)``."""
    best = float("inf")
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        r = f(*a, **k)
        best = min(best, time.perf_counter() - t0)
    return r, best


def eaik_robot(chain, lock=None):
    try:
        from eaik.IK_HP import HPRobot
    except ImportError:
        return None
    d = chain.decomposition(lock)
    if lock:
        return None  # EAIK would need the locked chain's own H and P (its fixed_axes): not compared here
    H = np.array([j.axis for j in chain.joints])
    pts = np.array([j.point for j in chain.joints])
    P = np.vstack([pts[0], np.diff(pts, axis=0), chain.home[:3, 3] - pts[-1]])
    del d
    return HPRobot(H, P)


def exact_sets(bot, chain, E, out, s, m):
    """EAIK's distinct solutions that its forward kinematics says reach the pose (1e-9), on the first ``m`` poses:
    ``(mean count, poses where the set equals ours, m)``."""
    counts, equal = [], 0
    for i in range(m):
        found: list = []
        for x in np.asarray(out[i].Q).reshape(-1, chain.n):
            if np.abs(bot.fwdKin(x) - E[i]).max() < 1e-9 and not any(close(x, y) for y in found):
                found.append(x)
        counts.append(len(found))
        ours = s.q[i][s.valid[i]]
        equal += len(ours) == len(found) and all(any(close(x, y) for y in ours) for x in found)
    return float(np.mean(counts)), equal, m


def close(a, b) -> bool:
    return bool(np.all(np.abs(np.remainder(a - b + np.pi, 2 * np.pi) - np.pi) < 1e-6))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--loop-n", type=int, default=2000)
    ap.add_argument("--numeric-n", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3, help="calls timed, the fastest kept (default 3)")
    ap.add_argument("--check-n", type=int, default=500)
    ap.add_argument("--robots", default="")
    args = ap.parse_args()
    global REPEAT
    REPEAT = args.repeat
    with tempfile.TemporaryDirectory() as tmp:
        kr6 = Path(tmp, "kr6.urdf")
        kr6.write_text(kr6_urdf())
        robots = [("UR5 (ur5_limited)", screwcli.load("ur5_limited"), None),
                  ("KR 6 R900 (spherical wrist)", screwcli.load(str(kr6)), None),
                  ("MLS elbow", screwcli.load("elbow"), None),
                  ("Panda, joint 7 locked at 0.3", screwcli.load("panda"), {"panda_joint7": 0.3})]
        for key, (points, axes, _, _) in GEOMETRIES.items():
            path = Path(tmp, f"{key}.urdf")
            path.write_text(six_joint_urdf(points, axes))
            robots.append((f"sixr {key}", screwcli.load(str(path)), None))
        robots = [r for r in robots if args.robots.lower() in r[0].lower()]
        load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
        print(f"CPU: {cpu()}; {os.cpu_count()} cores; load average {load}; numpy {np.__version__}; {args.n} poses "
              "per robot")
        print(f"{'robot':30} {'solver':34} {'us/pose':>9} {'sol/pose':>9} {'worst res':>10}")
        for name, chain, lock in robots:
            T = poses(chain, args.n, 1, lock)
            print(f"{name}: {chain.ik_family(lock).summary}")
            chain.ik_all(T[:10], lock, unique=True, limits=False)  # warm-up
            s, dt = timed(chain.ik_all, T, lock, unique=True, limits=False)
            res = max(float(np.max(s.position_error[s.valid], initial=0)),
                      float(np.max(s.rotation_error[s.valid], initial=0)))
            print(f"{'':30} {'screw ik_all (closed form, batch)':34} {dt / args.n * 1e6:9.1f} "
                  f"{s.valid.sum(-1).mean():9.2f} {res:10.2g}")
            before = os.environ.get("SCREW_THREADS")
            os.environ["SCREW_THREADS"] = "1"
            _, dt = timed(chain.ik_all, T, lock, unique=True, limits=False)
            if before is None:
                os.environ.pop("SCREW_THREADS")
            else:
                os.environ["SCREW_THREADS"] = before
            print(f"{'':30} {'screw ik_all, 1 thread':34} {dt / args.n * 1e6:9.1f}")
            bot = eaik_robot(chain, lock)
            if bot is not None:
                E = T.copy()
                E[:, :3, :3] = T[:, :3, :3] @ chain.home[:3, :3].T
                batch = list(E)
                out, dt = timed(bot.IK_batched, batch)
                count = np.mean([(~np.asarray(o.is_LS, dtype=bool)).sum() for o in out])
                print(f"{'':30} {'EAIK IK_batched (C++, 4 threads)':34} {dt / args.n * 1e6:9.1f} {count:9.2f}")
                exact, equal, m = exact_sets(bot, chain, E, out, s, min(args.check_n, args.n))
                print(f"{'':30} {f'EAIK, FK-exact, first {m} poses':34} {'':9} {exact:9.2f}   sets equal to ours: "
                      f"{equal}/{m}")
                _, dt = timed(bot.IK_batched, batch, 1)
                print(f"{'':30} {'EAIK IK_batched, 1 thread':34} {dt / args.n * 1e6:9.1f}")
                m = min(args.loop_n, args.n)
                _, dt = timed(lambda bot=bot, batch=batch, m=m: [bot.IK(e) for e in batch[:m]])
                print(f"{'':30} {'EAIK IK, one pose at a time':34} {dt / m * 1e6:9.1f}")
            if not lock:
                m = min(args.numeric_n, args.n)
                r, dt = timed(chain.ik, T[:m], method="numeric")
                print(f"{'':30} {f'screw ik numeric ({m} poses, 1 each)':34} {dt / m * 1e6:9.1f} "
                      f"{r.success.mean():9.2f}")
            else:
                m = min(args.numeric_n, args.n)
                r, dt = timed(chain.ik, T[:m], method="analytic", lock=lock)
                print(f"{'':30} {f'screw ik analytic, locked ({m})':34} {dt / m * 1e6:9.1f} {r.success.mean():9.2f}")
                r, dt = timed(chain.ik, T[:m], method="numeric")
                print(f"{'':30} {f'screw ik numeric, all 7 ({m})':34} {dt / m * 1e6:9.1f} {r.success.mean():9.2f}")


if __name__ == "__main__":
    main()
