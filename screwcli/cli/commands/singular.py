"""``screw singular``: is the chain singular, or nearly, at Q? Exit 0 regular, 1 singular or near-singular."""

from __future__ import annotations

import functools

import click
import numpy as np

from ...analysis.measure import Measure
from .. import results
from ..cluster import cluster_options
from ..driver import reporter, run
from ..messages import note
from ..options import (
    ScrewCommand,
    ci_options,
    debug_option,
    measure_options,
    output_options,
    q_options,
    report_format,
    robot_argument,
    tips_options,
    tol_option,
)


class _Tally:
    """Counts over every chunk, for the exit code and the summary of an ``--input`` run."""

    def __init__(self):
        self.total = self.singular = self.near = 0
        self.tips: set[str] = set()

    def add(self, res: results.SingularResult) -> None:
        self.tips.add(res.batch.header.tip)
        self.total += res.batch.size
        self.singular += int(np.count_nonzero(res.report.singular))
        self.near += int(np.count_nonzero(res.near))

    def merge(self, other: _Tally) -> None:
        """Add the counts of another part of the input (a range of the file on a cluster, ``--dask``)."""
        self.tips |= other.tips
        self.total += other.total
        self.singular += other.singular
        self.near += other.near


@click.command(cls=ScrewCommand)
@robot_argument
@q_options
@tol_option("Singular values below T count as zero (default: 1e-9 * max(1, sigma_max), scaled to the Jacobian).")
@measure_options(f"Near-singular means the measure is below X: the verdict, and exit 1 (as singular). Without it, "
                 f"a table flags an inverse condition below {results.CLOSE_TO_SINGULAR:g} as close to singular "
                 f"and the verdict stays the rank's.")
@tips_options
@ci_options("one test case per configuration (per line of --input) and tip, failed when singular (or "
            "near-singular with --threshold).")
@output_options
@cluster_options
@debug_option
def singular(tol, measure, threshold, fmt, junit, **kw):
    """Is the chain singular at Q? Exit 0 if regular, 1 if singular or near-singular.

    With --threshold X, a configuration whose --measure is below X is near-singular: exit 1 too. With
    --input, exit 1 when any configuration is, and a summary on stderr counts them.
    Prints the verdict, the rank of the Jacobian out of full rank min(6, n), its singular values, the
    manipulability measures of the hybrid Jacobian (smallest singular value, inverse condition number,
    Yoshikawa's product of the singular values) and the geometric cases with the joints involved: two
    collinear revolute axes, three parallel coplanar revolute axes, four revolute axes through a point, four
    parallel revolute axes. Without --threshold an inverse condition below 1e-3 is flagged as close to
    singular, and the verdict stays the rank's.

    \b
    Example:
      screw singular elbow 0 0 0 0 0 0; [ $? -eq 1 ] && echo singular
      screw singular ur5 0 -60 0.001 -90 90 0 --deg --threshold 1e-3
      screw singular ur5 0 -1.57 1.2 0 0.3 0 --json
      screw singular ur5 --input poses.csv --format github --junit singular.xml
    """
    from ..render import ci

    chosen = Measure.parse(measure)  # refuse a bad measure before loading anything
    fmt = report_format(fmt, kw["as_json"], kw["as_csv"])
    kw["as_json"], kw["as_csv"] = fmt == "json", fmt == "csv"
    tally = _Tally()
    out = None
    if fmt == "github" or junit:  # the CI reports: made here (run refuses them with --dask)
        out = reporter(fmt, junit, "screw singular", ci.Where(robot=kw["robot"], input=kw["input_file"]),
                       kw["precision"], kw["deg"])
    run(functools.partial(results.singular, tol=tol, measure=chosen, threshold=threshold), tally=tally, out=out,
        **kw)
    if kw["input_file"] is not None:
        limit = results.CLOSE_TO_SINGULAR if threshold is None else threshold
        what = "configurations" if len(tally.tips) < 2 else f"answers ({len(tally.tips)} tips per configuration)"
        note(f"{tally.singular:,} of {tally.total:,} {what} singular, {tally.near:,} near-singular "
             f"({chosen} < {limit:g}{'' if threshold is not None else ', flagged only: no --threshold'})")
    if tally.singular or (threshold is not None and tally.near):
        click.get_current_context().exit(1)
