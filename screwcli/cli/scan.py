"""``screw scan``: where a robot is singular or badly conditioned, over many configurations within its limits.

Parse, call :func:`screwcli.scan.scan`, render (:mod:`screwcli.cli.render.scan`). The command object is
``scan``; the group adds it with ``cli.add_command(scan)``.
"""

from __future__ import annotations

import math
import sys

import click
import numpy as np
from rich.console import Console

from .. import load, validate
from .. import scan as library
from ..constants import CHUNK
from ..errors import ScrewError
from .configs import assignments_by_name, unit_scale
from .messages import warn
from .options import ScrewCommand, chain_options, debug_option, robot_argument
from .pictures import check_output, scan_plot, size_option
from .progress import Progress
from .render.scan import Invocation, ScanTable, render_json


def _at_least(least: int):
    def check(ctx, param, value):
        if value is not None and value < least:
            raise click.BadParameter(f"must be a whole number >= {least}", ctx=ctx, param=param)
        return value

    return check


def _finite(positive: bool = False, most: float | None = None):
    def check(ctx, param, value):
        if value is None:
            return value
        if not math.isfinite(value) or value < 0 or (positive and value == 0) or (most is not None and value > most):
            what = "a positive number" if positive else "a number >= 0"
            raise click.BadParameter(f"must be {what}" + (f" and at most {most:g}" if most is not None else ""),
                                     ctx=ctx, param=param)
        return value

    return check


def _digits(ctx, param, value):
    if not 1 <= value <= 17:
        raise click.BadParameter("must be between 1 and 17 significant digits", ctx=ctx, param=param)
    return value


def _names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ScrewError(f"--vary {text!r}: expected joint names separated by commas, e.g. --vary j1,j2")
    return names


@click.command("scan", cls=ScrewCommand)
@robot_argument
@click.option("--samples", "-n", type=int, default=10_000, show_default=True, metavar="N", callback=_at_least(1),
              help="Configurations to draw.")
@click.option("--seed", type=int, default=0, show_default=True, metavar="S", callback=_at_least(0),
              help="Random seed: the same seed draws the same configurations.")
@click.option("--tol", type=float, metavar="T", callback=_finite(positive=True),
              help="Singular values at most T count as zero (default: 1e-9 * max(1, sigma_max), as singular).")
@click.option("--measure", default="inverse_condition", show_default=True, metavar="M",
              help="inverse_condition, sigma_min or yoshikawa, of all six rows of the hybrid Jacobian or, with "
                   ":linear or :angular, of three (one unit): e.g. yoshikawa:linear.")
@click.option("--threshold", type=float, metavar="X", callback=_finite(),
              help="Near-singular means the measure is below X.  [default: 0.01]")
@click.option("--vary", metavar="J1,J2", help="Scan only these joints; the others stay at --set values or 0.")
@click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE",
              help="Hold a joint at a value, radians or metres (repeatable).")
@click.option("--fail-above", type=float, metavar="FRACTION", callback=_finite(most=1.0),
              help="Exit 1 when the near-singular fraction exceeds FRACTION (for CI).")
@click.option("--worst", type=int, default=5, show_default=True, metavar="K", callback=_at_least(0),
              help="How many of the worst configurations to show.")
@click.option("--batch", type=int, default=CHUNK, show_default=True, metavar="B", callback=_at_least(1),
              help="Configurations per batch: memory is bounded by it, whatever N.")
@click.option("--plot", metavar="FILE", help="Also draw a picture (.png/.svg): with two --vary joints a map of the "
              "measure over a grid of them, else the histogram.")
@click.option("--grid", type=int, default=201, show_default=True, metavar="N", callback=_at_least(2),
              help="Grid points per joint of the --plot map.")
@size_option("800x600")
@click.option("--deg", is_flag=True, help="--set values of revolute joints, and the --plot axes, in degrees.")
@chain_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (full precision, radians).")
@click.option("--precision", type=int, default=4, show_default=True, callback=_digits,
              help="Significant digits of the measures in tables.")
@debug_option
def scan(robot, samples, seed, tol, measure, threshold, vary, assignments, fail_above, worst, batch, plot, grid,
         size, deg, base, tip, no_cache, as_json, precision, debug):
    """Scan the workspace: how often and where the robot is singular or near it.

    Draws N configurations uniformly within the joint limits (continuous joints, and revolute joints
    without limits, over [-pi, pi]) and evaluates them in batches. Reports how many are singular (rank
    of the Jacobian below min(6, n)) and near-singular (the measure below the threshold), the
    percentiles of the manipulability measures of the hybrid Jacobian and a histogram of the chosen
    one, how often each geometric case holds and between which joints, and the worst configurations
    as `screw singular` command lines. A prismatic joint needs limits, or --set, to be scanned. Exit 1
    when --fail-above is given and the near-singular fraction exceeds it.

    \b
    Example:
      screw scan panda
      screw scan ur5 --samples 100000 --measure sigma_min:linear --threshold 0.05
      screw scan planar_2r --vary shoulder --set elbow=0 --measure yoshikawa:linear --json
      screw scan robot.urdf --fail-above 0.05 || echo "too often near-singular"
      screw scan planar_2r --vary shoulder,elbow --measure yoshikawa:linear --plot map.png --deg
    """
    measure_ = library.Measure.parse(measure)  # refuse a bad measure before loading anything
    if plot is not None:
        check_output(plot)
    chain = load(robot, base=base, tip=tip, cache=False if no_cache else None)
    scale = dict(zip(chain.joint_names, unit_scale(chain, deg).tolist(), strict=True))
    fixed = {name: x * scale[name] for name, x in assignments_by_name(chain, assignments).items()}
    p = library.plan(chain, _names(vary), fixed)
    held = np.array([i not in p.varied for i in range(chain.n)])
    below, above = validate.limit_violations(chain, p.fixed[None])
    for i in np.flatnonzero((below[0] | above[0]) & held):
        warn(f"--set {chain.joint_names[i]} = {p.fixed[i]:.6g} is outside its limits "
             f"[{chain.lower[i]:.6g}, {chain.upper[i]:.6g}]")
    with Progress(f"scan {chain.robot}", samples, unit="items") as bar:
        report = library.scan(chain, samples, seed=seed, tol=tol, measure=measure_, threshold=threshold,
                              vary=[chain.joint_names[i] for i in p.varied], fixed=fixed, batch=batch, worst=worst,
                              progress=bar)
    if plot is not None:
        scan_plot(chain, report, plot, grid=grid, size=size, deg=deg, tol=tol)
    how = Invocation(robot, base, tip, tol)
    if as_json:
        render_json(report, how, sys.stdout)
    else:
        ScanTable(Console(highlight=False, soft_wrap=False), digits=precision).render(report, how)
    if fail_above is not None and report.fraction(report.near_singular) > fail_above:
        click.get_current_context().exit(1)
