"""Is a chain singular at a configuration, and why: the analysis and its report (MLS sec. 3.4.3).

A configuration is **singular** when the manipulator Jacobian drops rank: ``rank J(q) < min(6, n)``. The rank
is the same in every frame (``J^b = Ad_g^-1 J^s``, ``Ad`` invertible); singular values are not, and are taken
here from the ``hybrid`` Jacobian by default (tool-origin velocity and angular velocity in base axes), so they do
not depend on where the base frame is put.

:func:`analyze` puts together the rank and manipulability (:mod:`screwcli.kinematics.conditioning`, with its tolerance
``RTOL``) and the four geometric cases of MLS sec. 3.4.3 (:mod:`screwcli.analysis.cases`, with ``ANGLE_TOL`` and
``LENGTH_TOL``) in one :class:`SingularityReport`. The names of those two modules are importable from here as well.

Shapes: configurations ``(..., n)``, singular values ``(..., k)`` with ``k = min(6, n)``, current joint twists
``(..., m, 6)`` in ``(v, omega)`` order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..kinematics.conditioning import (
    R_EXACT,
    ROWS,
    RTOL,
    Conditioning,
    Manipulability,
    check_tol,
    conditioning,
    default_tol,
    manipulability,
    rank,
    singular_values,
)
from .cases import (
    ANGLE_TOL,
    CASES,
    LENGTH_TOL,
    Case,
    as_objects,
    chain_cases,
    collinear_revolute,
    count_cases,
    geometric_cases,
    intersecting_revolute,
    parallel_axes,
    parallel_coplanar_revolute,
)

__all__ = [
    "ANGLE_TOL", "CASES", "LENGTH_TOL", "R_EXACT", "ROWS", "RTOL", "Case", "Conditioning", "Manipulability",
    "SingularityReport", "analyze", "case_counts", "chain_cases", "collinear_revolute", "conditioning",
    "default_tol", "geometric_cases", "intersecting_revolute", "manipulability", "parallel_axes",
    "parallel_coplanar_revolute", "rank", "singular_values",
]


@dataclass(frozen=True, eq=False)
class SingularityReport:
    """Rank, manipulability and geometric cases of a chain at a batch of configurations.

    Array fields have the batch shape ``(...)`` of ``q`` (numpy scalars for a single configuration).

    Attributes:
        singular: ``rank < full_rank``.
        rank: numerical rank of the Jacobian.
        full_rank: ``min(6, n)``; 0 for a chain without variables, which is never singular.
        singular_values: ``(..., k)``, ``k = min(6, n)``, descending, of the ``frame`` Jacobian.
        sigma_min, inverse_condition, yoshikawa: the measures of the ``frame`` Jacobian, all rows, from
            :func:`~screwcli.kinematics.conditioning.conditioning` like the rank (the very numbers a scan reports;
            they agree with ``singular_values``, which are LAPACK's, to the bound stated there).
        cases: for one configuration a tuple of :class:`Case`; for a batch an object array of the batch shape
            holding one such tuple per configuration.
        tol: the absolute rank tolerance used, per configuration.
        frame: the Jacobian the singular values come from (the rank is the same in every frame).
        angle_tol, length_tol: the tolerances of the geometric cases.
    """

    singular: np.ndarray
    rank: np.ndarray
    full_rank: int
    singular_values: np.ndarray
    sigma_min: np.ndarray
    inverse_condition: np.ndarray
    yoshikawa: np.ndarray
    cases: tuple[Case, ...] | np.ndarray
    tol: np.ndarray
    frame: str = "hybrid"
    angle_tol: float = ANGLE_TOL
    length_tol: float = LENGTH_TOL
    _case_ids: np.ndarray | None = field(default=None, repr=False)
    _case_table: tuple = field(default=(), repr=False)

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape."""
        return np.shape(self.rank)

    def __len__(self) -> int:
        if self.shape == ():
            raise TypeError("a single-configuration report has no length")
        return self.shape[0]

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def __getitem__(self, index) -> SingularityReport:
        """The report of part of the batch (numpy indexing); a full index gives one configuration's report."""
        if self.shape == ():
            raise IndexError("a single-configuration report cannot be indexed")
        ids = np.asarray(self._case_ids)[index]
        single = np.ndim(ids) == 0

        def pick(x):
            y = np.asarray(x)[index]
            return y[()] if single else y

        cases = self._case_table[int(ids)] if single else as_objects(self._case_table)[ids]
        return SingularityReport(
            singular=pick(self.singular), rank=pick(self.rank), full_rank=self.full_rank,
            singular_values=np.asarray(self.singular_values)[index], sigma_min=pick(self.sigma_min),
            inverse_condition=pick(self.inverse_condition), yoshikawa=pick(self.yoshikawa), cases=cases,
            tol=pick(self.tol), frame=self.frame, angle_tol=self.angle_tol, length_tol=self.length_tol,
            _case_ids=ids, _case_table=self._case_table,
        )

    def item(self, *index) -> SingularityReport:
        """One configuration's report, e.g. ``report.item(3)`` or ``report.item(1, 2)``."""
        r = self[index] if index else self
        if r.shape != ():
            raise IndexError(f"item needs one index per batch axis {self.shape}, got {index}")
        return r

    def to_dict(self) -> dict:
        """One configuration as plain Python, with the JSON keys of ``screw singular`` (docs/conventions.md).

        Returns:
            ``{"singular", "rank", "full_rank", "singular_values", "manipulability": {"sigma_min",
            "inverse_condition", "yoshikawa"}, "cases": [{"case", "joints"}]}``.
        """
        if self.shape != ():
            raise ValueError(f"to_dict describes one configuration; index the batch {self.shape} first")
        return {
            "singular": bool(self.singular),
            "rank": int(self.rank),
            "full_rank": int(self.full_rank),
            "singular_values": [float(x) for x in self.singular_values],
            "manipulability": {
                "sigma_min": float(self.sigma_min),
                "inverse_condition": float(self.inverse_condition),
                "yoshikawa": float(self.yoshikawa),
            },
            "cases": [{"case": c.case, "joints": list(c.joints)} for c in self.cases],
        }


def analyze(chain, q, tol=None, *, frame: str = "hybrid", angle_tol: float = ANGLE_TOL,
            length_tol: float = LENGTH_TOL) -> SingularityReport:
    """Is the chain singular at ``q``: rank, singular values, manipulability and MLS's geometric cases.

    ``singular = rank J(q) < min(6, n)`` (MLS sec. 3.4.3). The cases (:func:`geometric_cases`) are looked
    for among the physical joints that alone drive their variable, on their current twists ``xi_i'``
    (MLS eq. 3.54); they are sufficient, not necessary, conditions, and never decide the verdict. A chain with
    no variables has rank 0 = full rank and is not singular.

    Args:
        chain: a :class:`~screwcli.Chain`.
        q: ``(..., n)`` variables (radians, metres).
        tol: absolute rank tolerance; default ``RTOL * max(1, sigma_max)``, ``RTOL = 1e-9``, per configuration.
        frame: the Jacobian for the singular values and manipulability: ``"hybrid"`` (default; invariant to
            the choice of base frame), ``"spatial"`` or ``"body"``.
        angle_tol, length_tol: tolerances of the geometric cases (module docstring).

    Returns:
        SingularityReport with the batch shape of ``q``.
    """
    q = chain.check_q(q)
    batch = q.shape[:-1]
    _, J, twists = chain.fk_jacobian_twists(q, frame)  # one sweep over the joints for both
    s = singular_values(J)
    t = check_tol(s, tol)
    c = conditioning(J, tol)  # the rank and every measure, from their one source
    full = min(6, chain.n)
    total = int(np.prod(batch, dtype=np.int64))
    twists = twists.reshape((total, len(chain.joints), 6))
    ids, table = chain_cases(chain, twists, angle_tol=angle_tol, length_tol=length_tol)
    ids = ids.reshape(batch)
    single = batch == ()

    def out(x):
        return x[()] if single else x

    return SingularityReport(
        singular=out(c.rank < full), rank=out(c.rank), full_rank=full, singular_values=s,
        sigma_min=out(c.sigma_min), inverse_condition=out(c.inverse_condition), yoshikawa=out(c.yoshikawa),
        cases=table[int(ids)] if single else as_objects(table)[ids], tol=out(t), frame=frame,
        angle_tol=float(angle_tol), length_tol=float(length_tol), _case_ids=ids, _case_table=table,
    )


def case_counts(report: SingularityReport) -> dict[str, int]:
    """In how many configurations of a report each case holds (at least one set of joints), for workspace scans.

    Args:
        report: a :class:`SingularityReport` of any batch shape.

    Returns:
        ``{case: count}`` for every name in ``CASES``, in that order (zeros included).
    """
    ids = np.asarray(report._case_ids).reshape(-1)
    return count_cases(report._case_table, np.bincount(ids, minlength=len(report._case_table)))
