"""A manipulability measure over a regular grid of two joints: the map that ``screw scan --plot`` draws.

:func:`grid_map` holds every variable but two at fixed values (default 0), lays an ``N x N`` grid over the two
within their sampling ranges (:func:`screwcli.analysis.scan.plan`: the joint limits, ``[-pi, pi]`` for continuous
joints and revolute joints without limits), and evaluates the chosen measure of the hybrid Jacobian
(:func:`screwcli.kinematics.conditioning.conditioning`, as ``screw scan`` does) and its rank at every grid point, in
chunks, so memory is bounded whatever ``N``. Grid points where the measure's rows lose rank are the singular
set. With an odd ``N`` (the default 201) and a symmetric range, the grid holds the range's centre (0): the
singular sets of many arms (a straight elbow) lie on such lines.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from ..constants import CHUNK
from ..errors import ScrewError
from ..kinematics.conditioning import conditioning
from . import scan

GRID = 201
MOST = 2001  # the largest N: 4 million evaluations, a few seconds


@dataclass(frozen=True, eq=False)
class GridMap:
    """A measure over a grid of two joints.

    Attributes:
        robot, base, tip, joints: the chain (``joints``: its variables).
        varied: the indices of the two joints, in chain order: ``x`` is the first, ``y`` the second.
        x, y: ``(N,)`` the grid's values of the two joints (radians or metres).
        fixed: ``(n,)`` every variable's value off the grid (0 at the two varied ones).
        measure: what ``values`` holds; ``threshold``: near-singular means ``values < threshold``.
        values: ``(N, N)``, ``values[j, i]`` at ``(x[i], y[j])`` (rows follow ``y``, as an image).
        rank: ``(N, N)`` the rank of the measure's rows; ``full_rank`` = min(rows, n).
        tol: the rank tolerance, or None for the default.
    """

    robot: str
    base: str
    tip: str
    joints: tuple[str, ...]
    varied: tuple[int, int]
    x: np.ndarray
    y: np.ndarray
    fixed: np.ndarray
    measure: scan.Measure
    threshold: float
    values: np.ndarray
    rank: np.ndarray
    full_rank: int
    tol: float | None = None

    @property
    def singular(self) -> np.ndarray:
        """``(N, N)`` True where the measure's rows lose rank."""
        return self.rank < self.full_rank


def grid_map(chain, vary: Iterable[str], fixed: Mapping[str, float] | None = None, *, grid: int = GRID,
             measure: str | scan.Measure = "inverse_condition", threshold: float | None = None,
             tol: float | None = None) -> GridMap:
    """The measure over an ``grid x grid`` grid of the two joints ``vary`` (module docstring).

    Args:
        chain: a :class:`~screwcli.Chain`.
        vary: the two joints' names (a list, or one string separated by commas).
        fixed: ``{name: value}`` for other variables (radians, metres); the rest stay at 0.
        grid: points per joint, 2 to ``MOST``.
        measure: as :func:`screwcli.scan` (``inverse_condition``, ``sigma_min:linear``, ...).
        threshold: near-singular means below it (default ``scan.THRESHOLD``); kept for the picture.
        tol: absolute rank tolerance (default ``1e-9 * max(1, sigma_max)``).

    Raises:
        ScrewError: not exactly two varied joints, a bad grid, and everything :func:`screwcli.analysis.scan.plan`
            refuses.
    """
    m = scan.Measure.parse(measure)
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or not 2 <= grid <= MOST:
        raise ScrewError(f"grid must be a whole number from 2 to {MOST}, got {grid!r}", param="grid")
    p = scan.plan(chain, vary, fixed)
    if len(p.varied) != 2:
        names = ", ".join(chain.joint_names[i] for i in p.varied)
        raise ScrewError(f"a map needs exactly two varied joints, got {len(p.varied)} ({names})", param="vary")
    x = np.linspace(p.lower[0], p.upper[0], grid)
    y = np.linspace(p.lower[1], p.upper[1], grid)
    X, Y = np.meshgrid(x, y)  # (N, N), rows follow y
    flat_x, flat_y = X.ravel(), Y.ravel()
    total = grid * grid
    values = np.empty(total)
    rank = np.empty(total, dtype=np.intp)
    for s in range(0, total, CHUNK):
        e = min(total, s + CHUNK)
        Q = np.empty((e - s, chain.n))
        Q[:] = p.fixed
        Q[:, p.varied[0]] = flat_x[s:e]
        Q[:, p.varied[1]] = flat_y[s:e]
        c = conditioning(chain.jacobian(Q, "hybrid"), tol, rows=m.rows)
        values[s:e] = getattr(c, m.name)
        rank[s:e] = c.rank
    rows = 6 if m.rows == "all" else 3
    return GridMap(
        robot=chain.robot, base=chain.base, tip=chain.tip, joints=tuple(chain.joint_names),
        varied=(p.varied[0], p.varied[1]), x=x, y=y, fixed=p.fixed.copy(), measure=m,
        threshold=scan.THRESHOLD if threshold is None else float(threshold), values=values.reshape(grid, grid),
        rank=rank.reshape(grid, grid), full_rank=min(rows, chain.n), tol=tol,
    )
