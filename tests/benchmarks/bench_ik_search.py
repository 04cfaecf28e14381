"""IK-Geo's 1-D search families (screwcli/kinematics/search.py) against the numeric solver and IK-Geo's own Rust
search, in one run on one machine.

For each arm (tests/sixr.py's SEARCH_GEOMETRIES, the xArm6 of pybullet_data where installed, the Panda with joint 1
locked), ``--n`` poses of random configurations (uniform over the limits, within +-pi): ``chain.ik_all`` (every
solution, polished, one batched call, ``unique=True, limits=False``); the numeric solver on the same poses (one
answer each, all joints moving); IK-Geo's ``get_ik`` in a loop (PyPI ``ik-geo``, where installed: its
``two_intersecting`` / ``two_parallel`` on the same axes and offsets, for the made-up arms, whose home rotation is
the identity IK-Geo needs). Each the best of ``--repeat`` calls. Also printed: how often the configuration that
made the target is among the solutions, solutions per pose, and how many of the misses are at a configuration
within 0.02 of singular (the smallest singular value of the Jacobian of the joints solved).

Run: ``python tests/benchmarks/bench_ik_search.py --n 200``.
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

from sixr import SEARCH_GEOMETRIES, six_joint_urdf  # noqa: E402

import screwcli  # noqa: E402
from screwcli.kinematics.subproblems import wrap_angle  # noqa: E402


def cpu() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in out.splitlines():
            if line.startswith("Model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def best(f, repeat):
    out, t = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        t = min(t, time.perf_counter() - t0)
    return out, t


def arms(tmp):
    out = []
    for name, (points, axes, _, ctor) in SEARCH_GEOMETRIES.items():
        path = Path(tmp) / f"{name}.urdf"
        path.write_text(six_joint_urdf(points, axes))
        P = np.asarray(points, dtype=float)
        H = np.asarray(axes, dtype=float)
        H /= np.linalg.norm(H, axis=-1, keepdims=True)
        out.append((name, str(path), (ctor, H, np.vstack([P[0], np.diff(P, axis=0), np.zeros(3)])), None))
    try:
        import pybullet_data

        xarm = Path(pybullet_data.getDataPath()) / "xarm" / "xarm6_robot.urdf"
        if xarm.exists():
            out.append(("xarm6 (pybullet_data)", str(xarm), None, None))
    except ImportError:
        pass
    out.append(("panda, joint 1 locked at 0.3", "panda", None, {"panda_joint1": 0.3}))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=200, help="poses per arm")
    ap.add_argument("--repeat", type=int, default=1, help="best of this many calls")
    a = ap.parse_args()
    try:
        import ik_geo
    except ImportError:
        ik_geo = None
    print(f"CPU: {cpu()}; {os.cpu_count()} cores; load {os.getloadavg()[0]:.1f}; {a.n} poses per arm; "
          f"IK-Geo {'installed' if ik_geo else 'not installed'}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, path, geo, lock in arms(tmp):
            chain = screwcli.load(path)
            lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
            Q = np.random.default_rng(0).uniform(lo, hi, (a.n, chain.n))
            for joint, value in (lock or {}).items():
                Q[:, chain.joint_names.index(joint)] = value
            T = chain.fk(Q)
            s, t_all = best(lambda chain=chain, T=T, lock=lock: chain.ik_all(T, lock, unique=True, limits=False),
                            a.repeat)
            # the numeric solver moves every joint (it refuses lock): on the locked Panda, all seven
            _, t_num = best(lambda chain=chain, T=T: chain.ik(T, method="numeric", limits=False), a.repeat)
            hit = np.any(np.all(np.abs(wrap_angle(s.q - Q[:, None])) < 1e-6, -1) & s.valid, -1)
            free = [i for i, j in enumerate(chain.joint_names) if j not in (lock or {})]
            sing = np.array([np.linalg.svd(chain.jacobian(q)[:, free], compute_uv=False)[-1] for q in Q[~hit]])
            t_geo = "-"
            if ik_geo is not None and geo is not None:
                ctor, H, p = geo
                robot = getattr(ik_geo.Robot, ctor)(H.tolist(), p.tolist())
                Rt = [np.ascontiguousarray(Ti[:3, :3].T) for Ti in T]
                _, tg = best(lambda robot=robot, T=T, Rt=Rt: [robot.get_ik(R, Ti[:3, 3]) for R, Ti in zip(Rt, T,
                                                                                                       strict=True)],
                             a.repeat)
                t_geo = f"{tg / a.n * 1e6:.0f}"
            rows.append((name, chain.ik_family(lock).summary.split(":")[0], f"{t_all / a.n * 1e6:.0f}", t_geo,
                         f"{t_num / a.n * 1e6:.0f}", f"{s.valid.sum(-1).mean():.2f}",
                         f"{np.sum(~hit)} ({np.mean(~hit) * 100:.1f}%)", f"{np.sum(sing < 0.02)}",
                         f"{s.position_error[s.valid].max():.1e}"))
    head = ("arm", "family", "screw ik_all us/pose", "IK-Geo get_ik us/pose", "screw numeric us/pose (1 answer)",
            "solutions/pose", "truth missed", "of which near-singular", "worst residual m")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
