"""``screw jacobian``: the 6 x n manipulator Jacobian at Q (spatial, body or hybrid)."""

from __future__ import annotations

import functools

import click

from ...constants import FRAMES
from .. import results
from ..cluster import cluster_options
from ..driver import run
from ..options import ScrewCommand, debug_option, output_options, q_options, robot_argument, tips_options


@click.command(cls=ScrewCommand)
@robot_argument
@q_options
@click.option("--frame", type=click.Choice(FRAMES), default="spatial", show_default=True,
              help="spatial (J^s), body (J^b) or hybrid (tool-origin velocity and omega in base axes).")
@tips_options
@output_options
@cluster_options
@debug_option
def jacobian(frame, **kw):
    """The 6 x n manipulator Jacobian at Q.

    Rows vx vy vz wx wy wz, one column per joint.
    spatial: J^s, column i is Ad(exp(xi_1 q_1) ... exp(xi_(i-1) q_(i-1))) xi_i, so V^s = J^s q_dot
    (MLS eq. 3.54). body: J^b = Ad(g_st)^-1 J^s (eq. 3.55). hybrid: the velocity of the tool origin and
    the angular velocity, both in base axes (what most people call the end-effector velocity). Entries
    are per radian (per metre for a prismatic joint), also with --deg.

    \b
    Example:
      screw jacobian ur5 0 -1.57 1.2 0 0 0 --frame body
      screw jacobian panda --home --json | jq .jacobian
    """
    run(functools.partial(results.jacobian, frame=frame), **kw)  # a function a cluster's workers can unpickle
