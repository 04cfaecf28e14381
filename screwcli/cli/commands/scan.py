"""``screw scan``: where a robot is singular or badly conditioned, over many configurations within its limits.

Parse (the options shared with every command), call :func:`screwcli.scan`, hand the report to the
renderer of the chosen format (:mod:`screwcli.cli.render`).
"""

from __future__ import annotations

import math
import sys

import click
import numpy as np

from ... import load
from ...analysis import scan as library
from ...analysis.gridmap import grid_map
from ...analysis.validate import LIMIT_TOL
from ...constants import CHUNK
from ...errors import ScrewError
from .. import cluster, configs, results
from ..driver import Limits, ci_reports, reporter
from ..messages import note
from ..options import (
    JSON_ONE,
    ScrewCommand,
    chain_options,
    ci_options,
    complete_joint,
    debug_option,
    measure_options,
    output_options_for,
    report_format,
    robot_argument,
    tol_option,
)
from ..pictures import check_output, size_option
from ..progress import Progress
from ..values import MOST_BATCH, MOST_SAMPLES, MOST_SEED, MOST_WORST, Count, Real


def _names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ScrewError(f"--vary {text!r}: expected joint names separated by commas, e.g. --vary j1,j2")
    return names


def _finite(report) -> None:
    """Refuse a scan whose measures overflow a double somewhere, before anything of it is printed."""
    for label, d in report.distributions.items():
        values = [d.min, d.max, d.mean, *d.percentiles.values()]
        if not all(math.isfinite(x) for x in values):
            at = next((w for w in report.worst if not math.isfinite(w.value)), None)
            where = f" (e.g. at sample {at.sample})" if at is not None else ""
            raise ScrewError(f"the {label} manipulability overflows a double at some sampled configurations{where}: "
                             "the chain is too large to scan (its Jacobian's entries reach 1e+100 and beyond)")


@click.command("scan", cls=ScrewCommand)
@robot_argument
@click.argument("more", nargs=-1, metavar="[ROBOT]...")
@click.option("--samples", "-n", type=Count(1, MOST_SAMPLES), default=10_000, show_default=True, metavar="N",
              help="Configurations to draw.")
@click.option("--seed", type=Count(0, MOST_SEED), default=0, show_default=True, metavar="S",
              help="Random seed: the same seed draws the same configurations.")
@tol_option("Singular values at most T count as zero (default: 1e-9 * max(1, sigma_max), as singular).")
@measure_options(f"Near-singular means the measure is below X.  [default: {library.THRESHOLD:g}]")
@click.option("--vary", metavar="J1,J2", shell_complete=complete_joint,
              help="Scan only these joints; the others stay at --set values or 0.")
@click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE", shell_complete=complete_joint,
              help="Hold a joint at a value (repeatable): radians or metres, degrees for revolute joints with --deg.")
@click.option("--deg", is_flag=True, help="--set values of revolute joints, the tables' held values and the --plot "
              "axes in degrees.")
@click.option("--fail-above", type=Real(0.0, 1.0), metavar="FRACTION",
              help="Exit 1 when the near-singular fraction exceeds FRACTION (for CI).")
@click.option("--worst", type=Count(0, MOST_WORST), default=5, show_default=True, metavar="K",
              help="How many of the worst configurations to show.")
@click.option("--batch", type=Count(1, MOST_BATCH), default=CHUNK, show_default=True, metavar="B",
              help="Configurations per batch: memory is bounded by it, whatever N.")
@click.option("--plot", metavar="FILE", help="Also draw a picture (.png/.svg): with two --vary joints a map of the "
              "measure over a grid of them, else the histogram.")
@click.option("--grid", type=Count(2), default=201, show_default=True, metavar="N",
              help="Grid points per joint of the --plot map.")
@size_option("800x600")
@click.option("--summary", is_flag=True, help="One row per robot (fractions singular and near-singular, percentiles "
              "of the measure); needed for several ROBOTs.")
@cluster.dask_option
@chain_options
@ci_options("one test case per robot scanned, failed when the near-singular fraction is above --fail-above.")
@output_options_for(JSON_ONE)
@debug_option
def scan(robot, more, samples, seed, tol, measure, threshold, vary, assignments, deg, fail_above, worst, batch, plot,
         grid, size, summary, dask_address, base, tip, fmt, junit, as_json, as_csv, precision):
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
      screw scan planar_2r --vary shoulder --set elbow=0.5 --json
      screw scan robot.urdf --fail-above 0.05; [ $? -eq 1 ] && echo "too often"
      screw scan planar_2r --vary shoulder,elbow --plot map.png --deg
      screw scan panda ur5 --summary -n 100000
      screw scan panda -n 100000000 --dask local:2
      screw scan robot.urdf --fail-above 0.05 --format github --junit scan.xml
    """
    from ..render import ci

    chosen = library.Measure.parse(measure)  # refuse a bad measure before loading anything
    fmt = report_format(fmt, as_json, as_csv)  # refuses --json --csv before any work
    where = ci.Where(robot=robot, fail_above=fail_above)
    if more or summary:
        _summary((robot, *more), samples, seed, tol, chosen, threshold, vary, assignments, deg, fail_above, batch,
                 plot, dask_address, base, tip, fmt, precision, ci_reports(fmt, junit, "screw scan", where, deg))
        return
    r = reporter(fmt, junit, "screw scan", where, precision, deg)
    cluster.address(dask_address)
    if plot is not None:
        check_output(plot)
    chain = load(robot, base=base, tip=tip)
    scale = configs.unit_scale(chain, deg)
    fixed = {name: x * scale[chain.joint_names.index(name)]
             for name, x in configs.assignments_by_name(chain, assignments, deg).items()}
    given = set(fixed)
    p = library.plan(chain, _names(vary), fixed)
    moved = _held_within_limits(chain, p, given, deg)
    if moved:
        fixed.update(moved)
        p = library.plan(chain, _names(vary), fixed)
    Limits(chain, strict=False, deg=deg)(p.fixed[None], label="--set",
                                         only=[name in given for name in chain.joint_names])
    # a measure that overflows a double (yoshikawa of a chain 1e100 m long) is an error below, not numpy's warning
    with cluster.client(dask_address) as client, Progress(f"scan {chain.robot}", samples, unit="items") as bar, \
            np.errstate(over="ignore", invalid="ignore"):
        report = library.scan(chain, samples, seed=seed, tol=tol, measure=chosen, threshold=threshold,
                              vary=[chain.joint_names[i] for i in p.varied], fixed=fixed, batch=batch, worst=worst,
                              progress=bar, client=client)
    _finite(report)
    if plot is not None:
        scan_plot(chain, report, plot, grid=grid, size=size, deg=deg, tol=tol)
    r.render(results.ScanResult(report, results.Invocation(robot, base, tip, tol), tuple(chain.variable_kinds)))
    r.close()
    if fail_above is not None:
        # the figures the exit code was decided on, on stderr (stdout stays the report)
        f = report.fraction(report.near_singular)
        failed = f > fail_above
        note(f"near-singular fraction {f:.4g} ({report.near_singular} of {report.samples} samples) "
             f"{'above' if failed else 'within'} --fail-above {fail_above:g}")
        if failed:
            click.get_current_context().exit(1)


def _held_within_limits(chain, p, given, deg: bool) -> dict[str, float]:
    """The joints that neither vary nor are --set: held at 0 where 0 is within their limits, else at the middle
    of their range (the nearer limit if only one is finite), which a note says once."""
    moved = {}
    for i, name in enumerate(chain.joint_names):
        if i in p.varied or name in given:
            continue
        lo, hi = float(chain.lower[i]), float(chain.upper[i])
        if lo - LIMIT_TOL <= 0.0 <= hi + LIMIT_TOL:
            continue
        moved[name] = (lo + hi) / 2 if math.isfinite(lo) and math.isfinite(hi) else lo if math.isfinite(lo) else hi
    if moved:
        def show(name, x):
            if chain.variable_kinds[chain.joint_names.index(name)] == "prismatic":
                return f"{name} = {x:.6g} m"
            return f"{name} = {math.degrees(x):.6g} deg" if deg else f"{name} = {x:.6g} rad"

        note(f"held at the middle of their range, since 0 is outside it: {', '.join(show(*kv) for kv in moved.items())}"
             " (--set NAME=VALUE holds them elsewhere)")
    return moved


def scan_plot(chain, report, path: str, *, grid: int, size, deg: bool, tol) -> None:
    """Write ``screw scan --plot``: with exactly two varied joints the map of the measure over a ``grid x grid``
    grid (:func:`screwcli.analysis.gridmap.grid_map`, the other joints at the scan's fixed values), else the
    histogram."""
    from ..render import picture

    kinds = tuple(chain.variable_kinds)
    varied = report.plan.varied
    if len(varied) == 2:
        fixed = {chain.joint_names[i]: float(x) for i, x in enumerate(report.plan.fixed) if i not in varied}
        m = grid_map(chain, [chain.joint_names[i] for i in varied], fixed, grid=grid, measure=report.measure,
                     threshold=report.threshold, tol=tol)
        fig = picture.plot_map(m, kinds, size=size, deg=deg)
    else:
        fig = picture.plot_histogram(report, kinds, size=size)
    picture.save(fig, path, size)


def _summary(robots, samples, seed, tol, chosen, threshold, vary, assignments, deg, fail_above, batch, plot,
             dask_address, base, tip, fmt, precision, reports_out=None):
    """``screw scan ROBOT... --summary``: each robot scanned with the same options, one row each (and, for
    ``--format github`` and ``--junit``, handed to ``reports_out``)."""
    if plot is not None:
        raise ScrewError("--plot draws one robot's scan: leave it out with --summary or several ROBOTs")
    if robots.count("-") > 1:
        raise ScrewError("ROBOT - (standard input) can be given once")
    chains = [load(r, base=base, tip=tip) for r in robots]
    jobs = []
    for chain in chains:
        scale = configs.unit_scale(chain, deg)
        fixed = {name: x * scale[chain.joint_names.index(name)]
                 for name, x in configs.assignments_by_name(chain, assignments, deg).items()}
        p = library.plan(chain, _names(vary), fixed)
        held = [i not in p.varied for i in range(chain.n)]
        Limits(chain, strict=False, deg=deg)(p.fixed[None], label=f"{chain.robot}: --set", only=held)
        jobs.append((chain, p, fixed))
    with cluster.client(dask_address) as client, \
            Progress(f"scan {len(chains)} robots", samples * len(chains), unit="items") as bar, \
            np.errstate(over="ignore", invalid="ignore"):
        names = _names(vary)
        if all(f == jobs[0][2] for _, _, f in jobs):
            reports = library.scan_many(chains, samples, seed=seed, tol=tol, measure=chosen, threshold=threshold,
                                        vary=names, fixed=jobs[0][2], batch=batch, worst=0, client=client,
                                        progress=bar)
        else:  # --set with --deg, a joint revolute in one robot and prismatic in another: one robot at a time
            reports, done = [], 0
            for chain, _, f in jobs:
                def progress(d, _n, done: int = done) -> None:  # this robot's samples after the ones before
                    bar(done + d)

                reports += library.scan_many([chain], samples, seed=seed, tol=tol, measure=chosen,
                                             threshold=threshold, vary=names, fixed=f, batch=batch, worst=0,
                                             client=client, progress=progress)
                done += samples
    for report in reports:
        _finite(report)
    from ..render import scan_summary

    if fmt != "github":
        scan_summary.write(reports, robots, fmt, sys.stdout, precision)
    if reports_out is not None:
        for chain, report, name in zip(chains, reports, robots, strict=True):
            reports_out.render(results.ScanResult(report, results.Invocation(name, base, tip, tol),
                                                  tuple(chain.variable_kinds)))
        reports_out.close()
    if fail_above is not None and any(r.fraction(r.near_singular) > fail_above for r in reports):
        click.get_current_context().exit(1)
