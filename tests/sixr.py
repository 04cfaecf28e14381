"""Six-joint arms of the 6R families that need IK-Geo's subproblems 5 and 6 and the others EAIK solves
(screwcli/kinematics/families6r.py), for its tests and tests/benchmarks/bench_ik_analytic.py: each a URDF with the
six revolute joints only and the tool at the last joint, the form EAIK's URDF reader needs."""

from __future__ import annotations

import numpy as np

S2 = 1 / np.sqrt(2)
X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)
GEOMETRIES = {  # name: (points, axes, family summary's start, EAIK's family)
    "wrist_general": (
        [(0, 0, 0), (0.1, 0.05, 0.5), (0.1, 0.2, 0.9), (0.5, 0.15, 1.0), (0.5, 0.15, 1.0), (0.5, 0.15, 1.0)],
        [Z, Y, (S2, 0, S2), X, Y, X],
        "6R, spherical wrist (joints 4-6), a general 3R position (subproblem 5)",
        "6R-SPHERICAL_NO_PARALLEL_NO_INTERSECTING"),
    "wrist_first_parallel": (
        [(0, 0, 0), (0.3, 0, 0.4), (0.5, 0.1, 0.4), (0.8, 0.1, 0.6), (0.8, 0.1, 0.6), (0.8, 0.1, 0.6)],
        [Z, Z, X, X, Y, X],
        "6R, spherical wrist (joints 4-6), axes 1 and 2 parallel",
        "6R-SPHERICAL_FIRST_TWO_PARALLEL"),
    "parallel_first_three": (
        [(0, 0, 0), (0.4, 0, 0), (0.7, 0.1, 0), (0.9, 0.1, 0.2), (1.0, 0.3, 0.35), (1.0, 0.3, 0.35)],
        [Z, Z, Z, X, Y, X],
        "6R, three parallel axes (joints 1-3), axes 5 and 6 meeting",
        "6R-THREE_PARALLEL_TWO_INTERSECTING"),
    "parallel_four_circles": (  # a UR-like arm whose axes 5 and 6 pass 3 cm apart
        [(0, 0, 0.1), (0, 0.13, 0.1), (0.42, 0.02, 0.1), (0.81, 0.02, 0.1), (0.81, 0.11, 0.1), (0.84, 0.11, 0.0)],
        [Z, Y, Y, Y, Z, Y],
        "6R, three parallel axes (joints 2-4), closed-form IK (subproblem 6)",
        "6R-THREE_INNER_PARALLEL"),
}


def six_joint_urdf(points, axes) -> str:
    """Six revolute joints (+-pi) through ``points`` about ``axes`` (base frame at home), the tip at the last."""
    links = ['<link name="base_link"/>'] + [f'<link name="link{i}"/>' for i in range(1, 7)]
    joints, prev = [], np.zeros(3)
    for i, (p, a) in enumerate(zip(points, axes, strict=True), start=1):
        parent = "base_link" if i == 1 else f"link{i - 1}"
        off = np.asarray(p, dtype=float) - prev
        prev = np.asarray(p, dtype=float)
        joints.append(
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="link{i}"/>'
            f'<origin xyz="{" ".join(repr(float(v)) for v in off)}" rpy="0 0 0"/>'
            f'<axis xyz="{" ".join(repr(float(v)) for v in a)}"/>'
            f'<limit lower="{-np.pi!r}" upper="{np.pi!r}" effort="1" velocity="1"/></joint>')
    return '<robot name="six">' + "".join(links) + "".join(joints) + "</robot>"


S3 = (0.0, S2, S2)
SEARCH_GEOMETRIES = {  # arms no closed form fits, for IK-Geo's 1-D searches (screwcli/kinematics/search.py):
    # name: (points, axes, family summary's start, IK-Geo's Robot constructor)
    "meet_56": (  # axes 5 and 6 meet, no other pair meets or is parallel
        [(0, 0, 0), (0.05, 0.1, 0.4), (0.1, 0.3, 0.8), (0.45, 0.25, 0.95), (0.7, 0.2, 0.9), (0.7, 0.2, 0.9)],
        [Z, Y, (S2, 0, S2), X, S3, X],
        "6R, axes 5 and 6 meeting: 1-D search over joint 4 (subproblem 5)", "two_intersecting"),
    "meet_23_56": (  # axes 2 and 3 meet, and 5 and 6 (a Panda-like arm: its joint 1 locked)
        [(0, 0, 0), (0.05, 0.1, 0.4), (0.05, 0.1, 0.4), (0.45, 0.25, 0.95), (0.7, 0.2, 0.9), (0.7, 0.2, 0.9)],
        [Z, Y, (S2, 0, S2), X, S3, X],
        "6R, axes 2 and 3 meeting and 5 and 6 meeting: 1-D search over joint 1 (subproblems 3 and 2)",
        "two_intersecting"),
    "parallel_23": (  # axes 2 and 3 parallel, no pair meets
        [(0, 0, 0), (0.05, 0.1, 0.4), (0.5, 0.12, 0.45), (0.8, 0.2, 0.6), (0.9, 0.35, 0.65), (1.0, 0.4, 0.5)],
        [Z, Y, Y, X, S3, (S2, 0, S2)],
        "6R, axes 2 and 3 parallel: 1-D search over joint 1 (subproblem 6)", "two_parallel"),
}
