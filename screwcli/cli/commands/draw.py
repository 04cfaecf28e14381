"""``screw draw``: a 3-D picture of the chain at Q, or of a sequence of configurations (parse, call, render).

The picture is computed by :func:`screwcli.analysis.scene.scene` and drawn by :mod:`screwcli.cli.render.picture`, which
alone imports matplotlib, and only once the arguments are known to be good.
"""

from __future__ import annotations

import click
import numpy as np

from ... import load
from ...analysis.scene import ELLIPSOIDS, scene
from ...errors import ScrewError
from ...model.source import read_source
from .. import configs
from ..driver import Limits, open_input
from ..messages import warn
from ..options import ScrewCommand, chain_options, debug_option, q_options, robot_argument
from ..pictures import check_output, size_option
from ..values import Numbers

MOST = 400  # configurations overlaid from --input; more are thinned evenly (the last always kept)


output_option = click.option("-o", "--output", metavar="FILE", required=True,
                             help="Write the picture here: .png or .svg (by the suffix).")


@click.command("draw", cls=ScrewCommand)
@robot_argument
@q_options
@output_option
@click.option("--view", metavar="ELEV,AZIM", type=Numbers(2, "ELEV,AZIM in degrees, e.g. 25,-60"),
              help="Elevation and azimuth of the view, degrees.  [default: 25,-60]")
@click.option("--ellipsoid", type=click.Choice(ELLIPSOIDS),
              help="Add the velocity manipulability ellipsoid at the tool (of the last configuration).")
@click.option("--visual", is_flag=True,
              help="Draw the links' visual meshes (decimated) instead of the stick figure.")
@size_option("800x700")
@chain_options
@debug_option
def draw(robot, q, assignments, home, deg, input_file, strict_limits, output, view, ellipsoid, visual,
         size, base, tip):
    """Draw the chain at Q in 3-D: links, joint axes, base and tool frames.

    Links are segments between successive joint origins; each revolute joint's axis is a dashed line
    through its origin, each prismatic joint's an arrow, labelled with the joint's name; the base and
    tool frames are small triads (x red, y green, z blue); the three axes have equal scales. Without Q
    the chain starts from home (q = 0), which --set changes joint by joint. With --input, every
    configuration of the file
    is overlaid as a faint sequence with the tool's path, the last one drawn in full. --ellipsoid adds
    the linear (m/s) or angular (rad/s) velocity manipulability ellipsoid at the tool: the tool
    velocities of all joint rates with |qdot| <= 1. --visual draws the links' visual meshes (found as
    screw check finds them; at most 6,000 triangles in all, by vertex clustering) at the last
    configuration instead of the segments; a mesh that cannot be had is left out with a warning.

    \b
    Example:
      screw draw ur5 0 -1.57 1.2 0 0 0 -o ur5.png
      screw draw panda --set panda_joint4=-90 --deg --ellipsoid linear -o p.svg
      screw draw planar_2r --input path.csv -o path.png --view 90,-90
      screw draw panda --home --visual -o panda.png
    """
    check_output(output)  # a bad file name fails before any work
    if input_file is not None and (q or assignments or home):
        raise ScrewError("--input reads every configuration from the file: leave out Q, --set and --home")
    if input_file == "-" and robot == "-":
        raise ScrewError("ROBOT and --input cannot both be - (standard input): pass one of them as a file")
    src = read_source(robot)
    chain = load(src, base=base, tip=tip)
    limits = Limits(chain, strict_limits, deg)
    source = None
    if input_file is None:
        Q = configs.from_arguments(chain, q, assignments, home or not q, deg)[None]  # no Q: from home
        limits(Q)
    else:
        rows, source = [], input_file
        with open_input(input_file) as (stream, label, _):
            try:
                for chunk in configs.read_rows(stream, label, chain, deg):
                    limits(chunk.q, chunk.lines, label)
                    rows.append(chunk.q)
            except UnicodeDecodeError:
                raise ScrewError(f"{label}: not UTF-8 text; expected joint values, one per line") from None
        Q = np.concatenate(rows) if rows else np.zeros((0, chain.n))
        if not len(Q):
            raise ScrewError(f"{label}: no configurations in the file")
        if len(Q) > MOST:
            Q = Q[np.unique(np.linspace(0, len(Q) - 1, MOST).round().astype(int))]
    limits.finish()
    from ..render import picture  # matplotlib: loaded only here, once the arguments are good

    s = scene(chain, Q, ellipsoid)
    shapes = None
    if visual:
        from ...model import xacro
        from ...visual import meshes

        # --package (of every ROBOT, screwcli/cli/options.py: xacro's $(find) and package:// alike)
        shapes, problems = meshes.placed(src, chain, Q[-1], dict(xacro.current().packages))
        for p in problems[:5]:
            warn(p)
        if len(problems) > 5:
            warn(f"... and {len(problems) - 5} more meshes not drawn (screw check lists them)")
    fig = picture.draw(s, size=size, view=view, deg=deg, source=source, meshes=shapes)
    picture.save(fig, output, size)
