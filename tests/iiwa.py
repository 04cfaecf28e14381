"""A 7-joint arm with the KUKA LBR iiwa 14 R820's geometry (a spherical shoulder, joints 1-3, at 0.36 m; the elbow,
joint 4, 0.42 m above it; a spherical wrist, joints 5-7, 0.40 m above that; the flange 0.126 m further; its
datasheet's joint ranges), as a URDF: the redundant arm with joint 3 locked that #17 names beside the Panda."""

from __future__ import annotations

import math

JOINTS = [  # name, origin in the parent link, axis, (lower, upper) degrees
    ("iiwa_joint_1", (0.0, 0.0, 0.1575), (0, 0, 1), (-170, 170)),
    ("iiwa_joint_2", (0.0, 0.0, 0.2025), (0, 1, 0), (-120, 120)),
    ("iiwa_joint_3", (0.0, 0.0, 0.2045), (0, 0, 1), (-170, 170)),
    ("iiwa_joint_4", (0.0, 0.0, 0.2155), (0, -1, 0), (-120, 120)),
    ("iiwa_joint_5", (0.0, 0.0, 0.1845), (0, 0, 1), (-170, 170)),
    ("iiwa_joint_6", (0.0, 0.0, 0.2155), (0, 1, 0), (-120, 120)),
    ("iiwa_joint_7", (0.0, 0.0, 0.0810), (0, 0, 1), (-175, 175)),
]
FLANGE = (0.0, 0.0, 0.045)


def iiwa_urdf() -> str:
    """The URDF text: links ``iiwa_link_0`` .. ``iiwa_link_7`` and a fixed joint to ``iiwa_link_ee`` at the flange."""
    links = [f'<link name="iiwa_link_{i}"/>' for i in range(8)] + ['<link name="iiwa_link_ee"/>']
    joints = []
    for i, (name, xyz, axis, (lo, hi)) in enumerate(JOINTS, start=1):
        joints.append(
            f'<joint name="{name}" type="revolute"><parent link="iiwa_link_{i - 1}"/><child link="iiwa_link_{i}"/>'
            f'<origin xyz="{" ".join(map(str, xyz))}" rpy="0 0 0"/><axis xyz="{" ".join(map(str, axis))}"/>'
            f'<limit lower="{math.radians(lo)!r}" upper="{math.radians(hi)!r}" effort="1" velocity="1"/></joint>')
    joints.append(f'<joint name="iiwa_joint_ee" type="fixed"><parent link="iiwa_link_7"/><child link="iiwa_link_ee"/>'
                  f'<origin xyz="{" ".join(map(str, FLANGE))}" rpy="0 0 0"/></joint>')
    return '<robot name="iiwa14">' + "".join(links) + "".join(joints) + "</robot>"
