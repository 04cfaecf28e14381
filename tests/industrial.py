"""A spherical-wrist industrial arm for the closed-form IK tests and benchmark: the KUKA KR 6 R900's geometry
(d1 = 0.400, a1 = 0.025, a2 = 0.455, a3 = 0.035, d4 = 0.420, d6 = 0.080 m, its datasheet's joint ranges), as a URDF
with only its six joints and the tool at the last one's flange, the form EAIK's reader needs."""

from __future__ import annotations

import math

JOINTS = [  # name, origin in the parent link, axis, (lower, upper) degrees
    ("a1", (0.0, 0.0, 0.0), (0, 0, 1), (-170, 170)),
    ("a2", (0.025, 0.0, 0.400), (0, 1, 0), (-190, 45)),
    ("a3", (0.0, 0.0, 0.455), (0, 1, 0), (-120, 156)),
    ("a4", (0.0, 0.0, 0.035), (1, 0, 0), (-185, 185)),
    ("a5", (0.420, 0.0, 0.0), (0, 1, 0), (-120, 120)),
    ("a6", (0.0, 0.0, 0.0), (1, 0, 0), (-350, 350)),
]
FLANGE = (0.080, 0.0, 0.0)


def kr6_urdf(tool: bool = True) -> str:
    """The URDF text; ``tool``: a fixed joint to a ``tool0`` link at the flange (else the tip is ``link6``)."""
    links = ['<link name="base_link"/>'] + [f'<link name="link{i}"/>' for i in range(1, 7)]
    joints = []
    for i, (name, xyz, axis, (lo, hi)) in enumerate(JOINTS, start=1):
        parent = "base_link" if i == 1 else f"link{i - 1}"
        joints.append(
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="link{i}"/>'
            f'<origin xyz="{" ".join(map(str, xyz))}" rpy="0 0 0"/><axis xyz="{" ".join(map(str, axis))}"/>'
            f'<limit lower="{math.radians(lo)!r}" upper="{math.radians(hi)!r}" effort="1" velocity="1"/></joint>')
    if tool:
        links.append('<link name="tool0"/>')
        joints.append(f'<joint name="flange" type="fixed"><parent link="link6"/><child link="tool0"/>'
                      f'<origin xyz="{" ".join(map(str, FLANGE))}" rpy="0 {math.pi / 2!r} 0"/></joint>')
    return '<robot name="kr6_r900">' + "".join(links) + "".join(joints) + "</robot>"
