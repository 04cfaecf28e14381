"""``screw fk``: forward kinematics, the tool pose g_st(q)."""

from __future__ import annotations

import click

from .. import results
from ..cluster import cluster_options
from ..driver import run
from ..options import ScrewCommand, debug_option, output_options, q_options, robot_argument, tips_options


@click.command(cls=ScrewCommand)
@robot_argument
@q_options
@tips_options
@output_options
@cluster_options
@debug_option
def fk(**kw):
    """Forward kinematics: the tool pose g_st(q).

    g_st(q) = exp(xi_1 q_1) ... exp(xi_n q_n) g_st(0) (MLS eq. 3.3).
    Prints the 4x4 pose, the position, the quaternion (w, x, y, z), roll-pitch-yaw (URDF's
    R = Rz(yaw) Ry(pitch) Rx(roll)) and intrinsic ZYZ Euler angles. Q are the chain's joint values in
    order, radians and metres (degrees for revolute joints with --deg); negative values need no --.
    A value is a plain decimal number or a pi expression (-pi/2, pi/4, 2*pi/3, 3pi/4; not with --deg).

    \b
    Example:
      screw fk ur5 0 -1.57 1.2 0 0 0
      screw fk panda --home --set panda_joint4=-90 --deg
      screw fk panda --input configs.csv --json > poses.jsonl
    """
    run(results.fk, **kw)
