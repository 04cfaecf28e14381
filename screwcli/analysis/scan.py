"""Workspace scan: where a chain is singular or badly conditioned, over many configurations within its limits.

A :func:`scan` draws ``N`` configurations, evaluates them in batches through the engine and keeps statistics
whose size does not depend on ``N``:

- **Sampling.** Each varied variable is uniform on its limits; a continuous joint, and a revolute joint without
  limits, on ``[-pi, pi]``; a prismatic joint needs limits (or a fixed value). The others keep fixed values
  (default 0). The draws are ``np.random.default_rng(seed).uniform(lower, upper, (N, k))`` taken ``batch``
  rows at a time, so sample ``i`` is the same whatever the batch size (``k`` varied variables, in chain order).
- **Evaluation** (MLS section 3.4, as :func:`screwcli.analyze`): the pose, the spatial Jacobian and
  the joints' current twists in one sweep (:meth:`~screwcli.Chain.fk_jacobian_twists`); the hybrid
  Jacobian (tool-origin velocity and angular velocity, base axes); its rank and manipulability measures
  (:func:`screwcli.kinematics.conditioning.conditioning`, without the middle singular values), for all rows and for the
  rows of the chosen measure; the four geometric cases of MLS sec. 3.4.3 (:func:`screwcli.analysis.cases.chain_cases`).
- **Statistics.** Exact counts (singular, near-singular, each case and each set of joints); exact minimum,
  maximum and mean of every measure (exact sums); percentiles from a uniform random subsample of at most
  ``reservoir`` configurations, those whose keys are smallest (key ``i`` is draw ``i`` of a stream of its own,
  so the subsample is a function of the sample numbers alone; every configuration when ``N <= reservoir``,
  then the percentiles are exact); an exact histogram of
  the chosen measure on ``[0, max]``; the ``worst`` configurations (lowest chosen measure, ties to the
  earlier sample), each with its full :func:`~screwcli.analyze` report.

Memory is ``O(batch + reservoir + worst)`` whatever ``N``. Units: radians and metres.

- **On a cluster** (``client=``, a ``dask.distributed.Client``): tasks of :func:`_span` samples (a multiple of
  the sums' blocks) start their generators at their first sample (``PCG64.advance``) and return their tallies,
  which merge exactly and in any order, so the report is the local one bit for bit (docs/scale.md).
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from .._parallel import cancel, executor, large_allocations, on_pool_thread, serial, workers
from ..constants import CHUNK
from ..errors import ScrewError
from ..kinematics.conditioning import conditioning
from . import singularity
from .cases import ANGLE_TOL, CASES, LENGTH_TOL, chain_cases, count_cases
from .measure import MEASURES, ROWS, Measure  # noqa: F401  (part of this module's API)

THRESHOLD = 1e-2  # near-singular: measure < 0.01 (a condition number above 100 for inverse_condition)
BATCH = CHUNK  # configurations per batch
RESERVOIR = 65536  # configurations kept for the percentiles
WORST = 5
BINS = 20  # most bars of the histogram
PERCENTILES = (1, 5, 25, 50, 75, 95, 99)
_FINE = 4096  # bins of the exact histogram kept while scanning (a power of two)
_BLOCK = 1024  # samples per block of the exact sums
TASK = 1 << 14  # the fewest samples per task of a cluster scan (~0.1 s of a core), and the most (~30 s): between
TASK_MOST = 1 << 22  # them 1/16 of a thread's share, and at least PER_THREAD per thread of the cluster (_span)
PER_THREAD = 1 << 12  # ~15 ms of a core per thread: the scheduler (~1 ms a task) busy < 1/10 (docs/scale.md)


# ---------------------------------------------------------------------------------------------- sampling
@dataclass(frozen=True)
class Plan:
    """Which variables a scan varies, over what, and where the others stay.

    Attributes:
        varied: indices of the varied variables, in chain order.
        lower, upper: ``(k,)`` the sampling interval of each varied variable.
        fixed: ``(n,)`` the value of every variable that is not varied (0 at the varied ones).
    """

    varied: tuple[int, ...]
    lower: np.ndarray
    upper: np.ndarray
    fixed: np.ndarray

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, n)`` configurations: the next ``size`` rows of ``rng.uniform(lower, upper, (N, k))``."""
        q = np.empty((size, len(self.fixed)))
        q[:] = self.fixed
        q[:, list(self.varied)] = rng.uniform(self.lower, self.upper, (size, len(self.varied)))
        return q


def _index(chain, name: str, what: str) -> int:
    name = str(name).strip()
    if name in chain.joint_names:
        return chain.joint_names.index(name)
    for j in chain.joints:
        if j.name == name and j.mimic is not None:
            raise ScrewError(f"{what}: joint {name!r} mimics {chain.joint_names[j.variable]!r}; use "
                             f"{chain.joint_names[j.variable]} instead")
    near = difflib.get_close_matches(name, chain.joint_names, n=3)
    hint = f"; did you mean {', '.join(near)}?" if near else ""
    raise ScrewError(f"{what}: {name!r} is not a joint of the chain {chain.base} -> {chain.tip}{hint} "
                     f"(joints: {', '.join(chain.joint_names) or 'none'})")


def plan(chain, vary: Iterable[str] | None = None, fixed: Mapping[str, float] | None = None) -> Plan:
    """The sampling plan of a scan.

    Args:
        chain: a :class:`~screwcli.Chain`.
        vary: names of the variables to vary (a list, or one string separated by commas); default every
            variable not in ``fixed``.
        fixed: ``{name: value}`` (radians or metres) for variables that do not vary; the rest stay at 0.

    Raises:
        ScrewError: an unknown name, a joint both varied and fixed, nothing to vary, a non-finite value, or a
            varied prismatic joint without limits.
    """
    fixed = dict(fixed or {})
    if isinstance(vary, str):
        vary = [v for v in vary.split(",") if v.strip()]
    q0 = np.zeros(chain.n)
    held = set()
    for name, value in fixed.items():
        i = _index(chain, name, "--set")
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ScrewError(f"--set {name}: {value!r} is not a number") from None
        if not math.isfinite(x):
            raise ScrewError(f"--set {name}: {value} is not a finite number")
        q0[i] = x
        held.add(i)
    if vary is None:
        varied = [i for i in range(chain.n) if i not in held]
    else:
        varied = []
        for name in vary:
            i = _index(chain, name, "--vary")
            if i in held:
                raise ScrewError(f"joint {chain.joint_names[i]!r} is in --vary and in --set: vary it or set it")
            if i in varied:
                raise ScrewError(f"--vary: joint {chain.joint_names[i]!r} is listed twice")
            varied.append(i)
        if not varied:
            raise ScrewError(f"--vary names no joint: give one or more of {', '.join(chain.joint_names) or 'none'}")
        varied.sort()
    if not varied:
        if chain.n == 0:
            raise ScrewError(f"the chain {chain.base} -> {chain.tip} has no joints: there is nothing to scan")
        raise ScrewError("nothing to vary: every joint is held by --set; leave at least one free")
    lower, upper = [], []
    for i in varied:
        name, kind, lim = chain.joint_names[i], chain.variable_kinds[i], chain.limits[i]
        lo = lim.lower if lim.lower is not None and math.isfinite(lim.lower) else None
        hi = lim.upper if lim.upper is not None and math.isfinite(lim.upper) else None
        if kind == "continuous":
            lo, hi = -math.pi, math.pi
        elif kind == "prismatic" and (lo is None or hi is None):
            raise ScrewError(f"joint {name!r} is prismatic without limits, so there is no range to sample: "
                             f"fix it (--set {name}=VALUE) or vary only other joints (--vary without it)")
        lo = -math.pi if lo is None else lo
        hi = math.pi if hi is None else hi
        if lo > hi:
            raise ScrewError(f"joint {name!r} has lower limit {lo} above its upper limit {hi}")
        lower.append(lo)
        upper.append(hi)
    return Plan(tuple(varied), np.array(lower), np.array(upper), q0)


# ---------------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Distribution:
    """One measure over the scan: exact ``min``, ``max``, ``mean``; ``percentiles`` ``{p: value}``."""

    min: float
    max: float
    mean: float
    percentiles: dict[int, float]


@dataclass(frozen=True)
class Histogram:
    """Exact counts of the chosen measure in ``len(counts)`` equal bins; ``edges`` ``(len(counts) + 1,)``.

    Bins are ``[edges[i], edges[i + 1])``. When every value is 0 there is one bin, ``[0, 0]``.
    """

    edges: np.ndarray
    counts: np.ndarray


@dataclass(frozen=True)
class CaseCount:
    """How many configurations have one geometric case among one set of joints."""

    case: str
    joints: tuple[str, ...]
    count: int


@dataclass(frozen=True)
class Worst:
    """One of the worst configurations: its sample number, ``q``, chosen measure and full report."""

    sample: int
    q: np.ndarray
    value: float
    report: singularity.SingularityReport


@dataclass(frozen=True, eq=False)
class ScanReport:
    """What :func:`scan` found. Counts are exact; see the module docstring for the rest.

    Attributes:
        robot, base, tip, joints: the chain (``joints``: its variables).
        plan: what was sampled; ``samples``, ``seed``, ``batch``: how.
        tol: the absolute rank tolerance, or None for ``RTOL * max(1, sigma_max)``.
        measure, threshold: near-singular means ``measure < threshold``.
        full_rank: ``min(6, n)``.
        singular, near_singular: configurations with ``rank < full_rank``, and with ``measure < threshold``.
        singular_without_case: singular configurations where none of the four cases holds.
        distributions: ``{label: Distribution}`` for ``sigma_min``, ``inverse_condition``, ``yoshikawa`` (all
            rows) and, when the measure has a rows suffix, the same three for those rows (``sigma_min:linear``...).
        subsample: how many configurations the percentiles come from (``== samples``: exact).
        histogram: of the chosen measure.
        case_counts: ``{case: configurations where it holds}`` for every name in ``CASES``.
        cases: every (case, joints) found, most frequent first.
        worst: the configurations with the lowest chosen measure, lowest first.
        seconds: wall time.
    """

    robot: str
    base: str
    tip: str
    joints: tuple[str, ...]
    plan: Plan
    samples: int
    seed: int
    batch: int
    tol: float | None
    measure: Measure
    threshold: float
    full_rank: int
    singular: int
    near_singular: int
    singular_without_case: int
    distributions: dict[str, Distribution]
    subsample: int
    histogram: Histogram
    case_counts: dict[str, int]
    cases: tuple[CaseCount, ...]
    worst: tuple[Worst, ...]
    seconds: float = field(default=0.0, compare=False)

    @property
    def varied(self) -> tuple[str, ...]:
        return tuple(self.joints[i] for i in self.plan.varied)

    @property
    def exact_percentiles(self) -> bool:
        return self.subsample == self.samples

    def fraction(self, count: int) -> float:
        return count / self.samples


# ---------------------------------------------------------------------------------------------- accumulators
class _Reservoir:
    """A uniform random subset of at most ``size`` rows: the rows with the smallest random keys (ties to the lower
    sample number), so the subset is a function of the keys alone, whatever the order the rows come in.

    ``cutoff`` (a cluster scan's): only keys below it are kept, and ``below`` counts them; the merged subset is
    exact when ``below`` reaches ``min(size, samples)`` (:func:`_cutoff`).
    """

    def __init__(self, size: int, width: int, cutoff: float = 1.0):
        self.size, self.cutoff = size, cutoff
        self.below = 0
        self.waiting: list[tuple] = []  # merged results not yet sorted in, and how many rows they hold
        self.count = 0
        self.keys = np.empty(0)
        self.samples = np.empty(0, dtype=np.int64)
        self.rows = np.empty((0, width))

    def add(self, keys: np.ndarray, start: int, rows: np.ndarray) -> None:
        take = keys < self.cutoff
        if len(self.keys) >= self.size:
            take &= keys <= self.keys.max()  # only these can enter
        pick = np.flatnonzero(take)
        self.below += int(np.count_nonzero(keys < self.cutoff))
        self._keep(keys[pick], start + pick, rows[pick])

    def merge(self, other: _Reservoir) -> None:
        """Take another's rows as candidates; they are sorted out when more than ``size`` wait (:meth:`flush`), so
        merging many small results costs what their rows do, not ``size`` each."""
        self.below += other.below
        if len(other.keys):
            self.waiting.append((other.keys, other.samples, other.rows))
            self.count += len(other.keys)
            if self.count > self.size:
                self.flush()

    def flush(self) -> None:
        """Sort the waiting candidates in: afterwards ``keys``, ``samples`` and ``rows`` are the subsample."""
        if self.waiting:
            keys, samples, rows = (np.concatenate(parts) for parts in zip(*self.waiting, strict=True))
            self.waiting, self.count = [], 0
            self._keep(keys, samples, rows)

    def _keep(self, keys, samples, rows) -> None:
        if not len(keys):
            return
        keys = np.concatenate([self.keys, keys])
        samples = np.concatenate([self.samples, samples])
        rows = np.concatenate([self.rows, rows])
        if len(keys) > self.size:
            kth = np.partition(keys, self.size - 1)[self.size - 1]
            less = np.flatnonzero(keys < kth)
            tied = np.flatnonzero(keys == kth)
            keep = np.concatenate([less, tied[np.argsort(samples[tied], kind="stable")][: self.size - len(less)]])
            keys, samples, rows = keys[keep], samples[keep], rows[keep]
        self.keys, self.samples, self.rows = keys, samples, rows


class _Worst:
    """The ``k`` lowest values seen, ties to the lower sample number, with their configurations."""

    def __init__(self, k: int, n: int):
        self.k = k
        self.values = np.empty(0)
        self.samples = np.empty(0, dtype=np.int64)
        self.q = np.empty((0, n))

    def add(self, values: np.ndarray, start: int, q: np.ndarray) -> None:
        k = self.k
        if k == 0 or not len(values):
            return
        if len(values) > k:
            kth = np.partition(values, k - 1)[k - 1]
            less = np.flatnonzero(values < kth)
            pick = np.concatenate([less, np.flatnonzero(values == kth)[: k - len(less)]])
        else:
            pick = np.arange(len(values))
        v = np.concatenate([self.values, values[pick]])
        s = np.concatenate([self.samples, start + pick])
        qq = np.concatenate([self.q, q[pick]])
        self._keep(v, s, qq)

    def merge(self, other: _Worst) -> None:
        self._keep(np.concatenate([self.values, other.values]), np.concatenate([self.samples, other.samples]),
                   np.concatenate([self.q, other.q]))

    def _keep(self, v, s, qq) -> None:
        order = np.lexsort((s, v))[: self.k]
        self.values, self.samples, self.q = v[order], s[order], qq[order]


class _Sum:
    """The exact sum of every value added, whatever the batches: numpy sums fixed blocks of ``_BLOCK`` samples
    (aligned to sample numbers, so the same blocks for any batch size) and the block sums are added without
    rounding (Shewchuk's non-overlapping partials, as ``math.fsum``), rounded once at the end."""

    def __init__(self, width: int):
        self.carry = np.empty((0, width))
        self.partials: list[list[float]] = [[] for _ in range(width)]

    def add(self, rows: np.ndarray) -> None:
        rows = np.concatenate([self.carry, rows]) if len(self.carry) else rows
        whole = len(rows) - len(rows) % _BLOCK
        if whole:
            for j, s in enumerate(rows[:whole].reshape(-1, _BLOCK, rows.shape[1]).sum(axis=1).T):
                for x in s.tolist():
                    self._grow(self.partials[j], x)
        self.carry = rows[whole:].copy()

    @staticmethod
    def _grow(partials: list[float], x: float) -> None:
        i = 0
        for y in partials:
            if abs(x) < abs(y):
                x, y = y, x
            hi = x + y
            lo = y - (hi - x)
            if lo:
                partials[i] = lo
                i += 1
            x = hi
        partials[i:] = [x]

    def merge(self, other: _Sum) -> None:
        """Add another's sums: exact when at most one of the two has a partial block (a cluster scan's tasks
        start at multiples of ``_BLOCK``, so only the last one does)."""
        if len(self.carry) and len(other.carry):
            raise AssertionError("two partial blocks: the tasks are not aligned to _BLOCK")
        for mine, theirs in zip(self.partials, other.partials, strict=True):
            for x in theirs:
                self._grow(mine, x)
        if len(other.carry):
            self.carry = other.carry

    def total(self) -> list[float]:
        tail = self.carry.sum(axis=0) if len(self.carry) else np.zeros(len(self.partials))
        return [math.fsum([*p, float(t)]) for p, t in zip(self.partials, tail, strict=True)]


class _Histogram:
    """Exact counts in ``_FINE`` bins of width ``top / _FINE``, ``top`` a power of two above every value.

    When a larger value comes, ``top`` doubles and pairs of bins merge, so counts stay exact; bin indices
    ``floor(x * _FINE / top)`` are exact because both factors are powers of two.
    """

    def __init__(self):
        self.top = 0.0
        self.counts = np.zeros(_FINE, dtype=np.int64)
        self.zeros = 0  # values of 0 seen before any positive value set the scale
        self.max = 0.0

    def add(self, x: np.ndarray) -> None:
        hi = float(x.max()) if len(x) else 0.0
        if hi <= 0:
            if self.top == 0:
                self.zeros += len(x)
            else:
                self.counts[0] += len(x)
            return
        self.max = max(self.max, hi)
        top = math.ldexp(1.0, math.frexp(hi)[1])  # the power of two above hi
        if self.top == 0:
            self.top = top
            self.counts[0] += self.zeros
        self._grow(top)
        idx = np.minimum((x * (_FINE / self.top)).astype(np.int64), _FINE - 1)
        self.counts += np.bincount(idx, minlength=_FINE)

    def merge(self, other: _Histogram) -> None:
        if other.top == 0:
            if self.top == 0:
                self.zeros += other.zeros
            else:
                self.counts[0] += other.zeros
            return
        if self.top == 0:
            zeros = self.zeros
            self.top, self.counts, self.zeros, self.max = other.top, other.counts.copy(), 0, other.max
            self.counts[0] += zeros
            return
        self._grow(other.top)
        counts = other.counts
        top = other.top
        while top < self.top:
            counts = np.concatenate([counts.reshape(-1, 2).sum(axis=1), np.zeros(_FINE // 2, np.int64)])
            top *= 2.0
        self.counts = self.counts + counts
        self.max = max(self.max, other.max)

    def _grow(self, top: float) -> None:
        while self.top < top:
            self.counts = np.concatenate([self.counts.reshape(-1, 2).sum(axis=1), np.zeros(_FINE // 2, np.int64)])
            self.top *= 2.0

    def result(self, bins: int) -> Histogram:
        if self.top == 0:
            return Histogram(np.zeros(2), np.array([self.zeros], dtype=np.int64))
        used = int(self.max * (_FINE / self.top)) + 1  # fine bins up to the one holding the maximum
        group = -(-used // bins)
        nb = -(-used // group)
        counts = np.zeros(nb * group, dtype=np.int64)
        counts[: min(len(counts), _FINE)] = self.counts[: nb * group]
        width = self.top / _FINE * group
        return Histogram(np.arange(nb + 1) * width, counts.reshape(nb, group).sum(axis=1))


# ---------------------------------------------------------------------------------------------- evaluation
@dataclass
class _Batch:
    """Per-configuration results of one batch (arrays of its length)."""

    singular: np.ndarray
    columns: np.ndarray  # (B, width): the measures, in the order of _labels
    chosen: np.ndarray
    case_ids: np.ndarray
    case_table: tuple


def _labels(measure: Measure) -> list[str]:
    labels = list(MEASURES)
    if measure.rows != "all":
        labels += [f"{m}:{measure.rows}" for m in MEASURES]
    return labels


def _evaluate(chain, q, tol, measure: Measure, full: int, angle_tol: float, length_tol: float) -> _Batch:
    _, H, twists = chain.fk_jacobian_twists(q, "hybrid")
    c = conditioning(H, tol)
    cols = [getattr(c, name) for name in MEASURES]
    chosen = getattr(c, measure.name)
    if measure.rows != "all":
        b = conditioning(H, rows=measure.rows)
        cols += [getattr(b, name) for name in MEASURES]
        chosen = getattr(b, measure.name)
    ids, table = chain_cases(chain, twists, angle_tol=angle_tol, length_tol=length_tol)
    return _Batch(c.rank < full, np.stack(cols, axis=1), chosen, ids, table)


class _Tally:
    """Everything a scan keeps, folded one batch at a time, in sample order."""

    def __init__(self, chain, labels, reservoir: int, worst: int, threshold: float, cutoff: float = 1.0):
        self.labels, self.threshold = labels, threshold
        self.kept = _Reservoir(reservoir, len(labels), cutoff)
        self.low = _Worst(worst, chain.n)
        self.hist = _Histogram()
        self.lo = np.full(len(labels), np.inf)
        self.hi = np.full(len(labels), -np.inf)
        self.sums = _Sum(len(labels))
        self.singular = self.near = self.bare = 0
        self.table: list[tuple] = []
        self.index: dict[tuple, int] = {}
        self.per_result: list[int] = []

    def fold(self, b: _Batch, q: np.ndarray, start: int, keys: np.ndarray) -> None:
        self.singular += int(np.count_nonzero(b.singular))
        self.near += int(np.count_nonzero(b.chosen < self.threshold))
        self.bare += int(np.count_nonzero(b.singular & (b.case_ids == 0)))  # table[0] is "no case"
        for res, k in zip(b.case_table, np.bincount(b.case_ids, minlength=len(b.case_table)), strict=True):
            if k:
                if res not in self.index:
                    self.index[res] = len(self.table)
                    self.table.append(res)
                    self.per_result.append(0)
                self.per_result[self.index[res]] += int(k)
        self.lo = np.minimum(self.lo, b.columns.min(axis=0))
        self.hi = np.maximum(self.hi, b.columns.max(axis=0))
        self.sums.add(b.columns)
        self.kept.add(keys, start, b.columns)
        self.low.add(b.chosen, start, q)
        self.hist.add(b.chosen)

    def merge(self, other: _Tally) -> None:
        """Fold in another's tallies (of other samples): the result does not depend on the order of merging."""
        self.singular += other.singular
        self.near += other.near
        self.bare += other.bare
        for res, k in zip(other.table, other.per_result, strict=True):
            if res not in self.index:
                self.index[res] = len(self.table)
                self.table.append(res)
                self.per_result.append(0)
            self.per_result[self.index[res]] += k
        self.lo = np.minimum(self.lo, other.lo)
        self.hi = np.maximum(self.hi, other.hi)
        self.sums.merge(other.sums)
        self.kept.merge(other.kept)
        self.low.merge(other.low)
        self.hist.merge(other.hist)

    def distributions(self, samples: int) -> dict[str, Distribution]:
        self.kept.flush()
        out = {}
        sums = self.sums.total()
        for j, label in enumerate(self.labels):
            pct = np.percentile(self.kept.rows[:, j], PERCENTILES)
            mean = sums[j] / samples
            out[label] = Distribution(float(self.lo[j]), float(self.hi[j]), mean,
                                      {p: float(x) for p, x in zip(PERCENTILES, pct, strict=True)})
        return out

    def cases(self) -> tuple[dict[str, int], tuple[CaseCount, ...]]:
        found: dict[tuple[str, tuple[str, ...]], int] = {}
        for res, k in zip(self.table, self.per_result, strict=True):
            for c in res:
                found[c.case, c.joints] = found.get((c.case, c.joints), 0) + k
        order = {name: i for i, name in enumerate(CASES)}
        ranked = sorted(found.items(), key=lambda item: (-item[1], order[item[0][0]], item[0][1]))
        return count_cases(self.table, self.per_result), tuple(CaseCount(c, js, k) for (c, js), k in ranked)


# ---------------------------------------------------------------------------------------------- the scan
@dataclass(frozen=True)
class _Spec:
    """What every batch of one scan needs besides the chain (small: shipped with each task of a cluster scan)."""

    plan: Plan
    labels: tuple[str, ...]
    measure: Measure
    tol: float | None
    full: int
    angle_tol: float
    length_tol: float
    threshold: float
    reservoir: int
    worst: int
    batch: int
    seed: int

    @property
    def args(self) -> tuple:
        return self.tol, self.measure, self.full, self.angle_tol, self.length_tol

    def tally(self, chain, cutoff: float = 1.0) -> _Tally:
        return _Tally(chain, list(self.labels), self.reservoir, self.worst, self.threshold, cutoff)

    def streams(self, start: int) -> tuple[np.random.Generator, np.random.Generator]:
        """The configurations' generator and the subsample keys' generator, both at sample ``start``.

        ``np.random.default_rng(seed)`` is ``Generator(PCG64(seed))`` and each uniform draw takes one 64-bit step,
        so sample ``i`` starts ``i * k`` steps in, and its key ``i`` steps into the keys' own stream:
        ``PCG64.advance`` jumps there in O(log i), and a task starting anywhere draws what a local scan draws.
        """
        bits, key_bits = np.random.PCG64(self.seed), np.random.PCG64(np.random.SeedSequence(self.seed).spawn(1)[0])
        if start:
            bits.advance(start * len(self.plan.varied))
            key_bits.advance(start)
        return np.random.Generator(bits), np.random.Generator(key_bits)


def _prepare(chain, samples, seed, tol, measure, threshold, vary, fixed, batch, worst, reservoir, bins,
             angle_tol, length_tol) -> tuple[int, int, _Spec]:
    m = Measure.parse(measure)
    samples, seed, batch, worst, reservoir, bins = (
        _count(samples, "samples", 1), _count(seed, "seed", 0), _count(batch, "batch", 1),
        _count(worst, "worst", 0), _count(reservoir, "reservoir", 1), _count(bins, "bins", 1))
    threshold = THRESHOLD if threshold is None else _nonnegative(threshold, "threshold")
    if tol is not None:
        tol = _nonnegative(tol, "tol")
    p = plan(chain, vary, fixed)
    spec = _Spec(p, tuple(_labels(m)), m, tol, min(6, chain.n), float(angle_tol), float(length_tol), threshold,
                 reservoir, worst, batch, seed)
    return samples, bins, spec


def scan(chain, samples: int = 10_000, *, seed: int = 0, tol: float | None = None,
         measure: str | Measure = "inverse_condition", threshold: float | None = None,
         vary: Iterable[str] | None = None, fixed: Mapping[str, float] | None = None, batch: int = BATCH,
         worst: int = WORST, reservoir: int = RESERVOIR, bins: int = BINS,
         progress: Callable[[int, int], None] | None = None,
         angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL, client=None,
         task: int | None = None) -> ScanReport:
    """Scan a chain's workspace: how often, where and how it is singular or badly conditioned.

    Batches are evaluated on a small thread pool (``SCREW_THREADS``, default the usable cores; numpy
    releases the GIL in its loops), as many in flight as threads, and folded into the statistics in sample
    order, so the report does not depend on the number of threads.

    With ``client`` (a ``dask.distributed.Client``) the samples are cut into tasks of ``task`` samples that
    run on the cluster's workers (:func:`_on_cluster`); the report is the local one, exactly.

    Args:
        chain: a :class:`~screwcli.Chain`.
        samples: how many configurations, ``> 0``.
        seed: seeds ``np.random.default_rng`` (``>= 0``); the same seed gives the same configurations.
        tol: absolute rank tolerance; default ``RTOL * max(1, sigma_max)`` per configuration.
        measure: ``inverse_condition`` (default), ``sigma_min`` or ``yoshikawa``, with an optional rows suffix
            ``:linear`` or ``:angular`` (:class:`Measure`).
        threshold: near-singular means ``measure < threshold``; default ``THRESHOLD = 0.01``.
        vary, fixed: what to sample and what to hold (:func:`plan`).
        batch: configurations per batch; memory is bounded by it (times the number of threads).
        worst: how many of the worst configurations to keep.
        reservoir: the most configurations kept for the percentiles.
        bins: the most bars of the histogram.
        progress: called as ``progress(done, samples)`` after each batch (each task on a cluster).
        angle_tol, length_tol: tolerances of the geometric cases.
        client: a ``dask.distributed.Client`` to run on, or None (this process).
        task: samples per task on a cluster (rounded up to a multiple of 1024); default a sixteenth of each
            worker thread's share, at least ``PER_THREAD`` times the cluster's threads, within ``TASK`` and
            ``TASK_MOST`` (:func:`_span`).

    Returns:
        ScanReport.
    """
    t0 = time.perf_counter()
    samples, bins, spec = _prepare(chain, samples, seed, tol, measure, threshold, vary, fixed, batch, worst,
                                   reservoir, bins, angle_tol, length_tol)
    if client is None:
        tally = _local(chain, spec, samples, progress)
    else:
        (tally,) = _on_cluster(client, [(chain, spec, samples)], task, progress)
    return _report(chain, spec, samples, bins, tally, t0)


def scan_many(sources: Iterable, samples: int = 10_000, *, base: str | None = None, tip: str | None = None,
              client=None, task: int | None = None,
              progress: Callable[[int, int], None] | None = None, **options) -> list[ScanReport]:
    """Scan several robots with the same options: one :class:`ScanReport` each, in the order of ``sources``.

    Args:
        sources: chains, or what :func:`screwcli.load` takes (paths, robot names), each loaded with ``base``
            and ``tip``.
        samples, options: as :func:`scan` (the same seed for every robot).
        client: a ``dask.distributed.Client``: every robot's tasks share the cluster at once; without one the
            robots are scanned side by side on the thread pool (each report the same either way).
        progress: ``progress(done, total)`` over all robots' samples.
    """
    from ..model import loader

    t0 = time.perf_counter()
    chains = [c if hasattr(c, "fk_jacobian_twists") else loader.load(c, base=base, tip=tip)
              for c in sources]
    if not chains:
        raise ScrewError("scan_many: no robots to scan")
    names = {"seed", "tol", "measure", "threshold", "vary", "fixed", "batch", "worst", "reservoir", "bins",
             "angle_tol", "length_tol"}
    unknown = sorted(set(options) - names)
    if unknown:
        raise TypeError(f"scan_many() got unexpected keyword arguments: {', '.join(unknown)}")
    defaults = {"seed": 0, "tol": None, "measure": "inverse_condition", "threshold": None, "vary": None,
                "fixed": None, "batch": BATCH, "worst": WORST, "reservoir": RESERVOIR, "bins": BINS,
                "angle_tol": ANGLE_TOL, "length_tol": LENGTH_TOL}
    o = {**defaults, **options}
    jobs = []
    for chain in chains:
        n, bins, spec = _prepare(chain, samples, o["seed"], o["tol"], o["measure"], o["threshold"], o["vary"],
                                 o["fixed"], o["batch"], o["worst"], o["reservoir"], o["bins"], o["angle_tol"],
                                 o["length_tol"])
        jobs.append((chain, spec, n))
    if client is not None:
        tallies = _on_cluster(client, jobs, task, progress)
    else:
        tallies = _side_by_side(jobs, progress)
    return [_report(chain, spec, n, bins, tally, t0) for (chain, spec, n), tally in zip(jobs, tallies, strict=True)]


def _side_by_side(jobs, progress) -> list[_Tally]:
    """Each job's tally, as many jobs at once as threads (each scanned serially on its thread)."""
    total = sum(n for *_, n in jobs)
    done = 0
    lock = threading.Lock()

    def one(job):
        nonlocal done
        chain, spec, n = job

        last = 0  # this job's own count when it last reported

        def step(k, _n):
            nonlocal done, last
            with lock:
                done += k - last
                last = k
                if progress is not None:
                    progress(done, total)

        return _local(chain, spec, n, step)

    threads = min(workers(), len(jobs))
    if threads <= 1 or on_pool_thread():
        return [one(job) for job in jobs]
    pending = [executor().submit(one, job) for job in jobs]
    try:
        return [f.result() for f in pending]
    finally:
        cancel(pending)


def _local(chain, spec: _Spec, samples: int, progress) -> _Tally:
    tally = spec.tally(chain)
    rng, keys = spec.streams(0)
    batch = spec.batch
    threads = min(workers(), -(-samples // batch))
    pending: list = []  # (future or batch, q, start, keys), in sample order
    done = folded = 0
    pool = executor() if threads > 1 and not on_pool_thread() else None
    try:
        while folded < samples:
            while done < samples and len(pending) < max(1, threads):
                q = spec.plan.sample(rng, min(batch, samples - done))
                job = pool.submit(_evaluate, chain, q, *spec.args) if pool else _evaluate(chain, q, *spec.args)
                pending.append((job, q, done, keys.random(len(q))))
                done += len(q)
            job, q, start, k = pending.pop(0)
            tally.fold(job.result() if pool else job, q, start, k)
            folded += len(q)
            if progress is not None:
                progress(folded, samples)
    finally:
        if pool is not None:
            cancel([job for job, *_ in pending])
    return tally


def _report(chain, spec: _Spec, samples: int, bins: int, tally: _Tally, t0: float) -> ScanReport:
    tally.kept.flush()
    counts, cases = tally.cases()
    low = tally.low
    worst_list: tuple[Worst, ...] = ()
    if len(low.values):
        reports = singularity.analyze(chain, low.q, spec.tol)
        worst_list = tuple(Worst(int(s), low.q[i].copy(), float(v), reports.item(i))
                           for i, (s, v) in enumerate(zip(low.samples, low.values, strict=True)))
    return ScanReport(
        robot=chain.robot, base=chain.base, tip=chain.tip, joints=tuple(chain.joint_names), plan=spec.plan,
        samples=samples, seed=spec.seed, batch=spec.batch, tol=spec.tol, measure=spec.measure,
        threshold=spec.threshold, full_rank=spec.full, singular=tally.singular, near_singular=tally.near,
        singular_without_case=tally.bare, distributions=tally.distributions(samples),
        subsample=len(tally.kept.keys), histogram=tally.hist.result(bins), case_counts=counts, cases=cases,
        worst=worst_list, seconds=time.perf_counter() - t0,
    )


# ---------------------------------------------------------------------------------------------- on a cluster
_CHAINS: dict[str, object] = {}  # a worker's chains, by the digest of their description (made once per worker)
_KEPT_CHAINS = 64


def _description(chain) -> tuple[str, dict]:
    """``(digest, chain.to_dict())``: what a worker rebuilds the chain from, once (:func:`_worker_chain`)."""
    d = chain.to_dict()
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest(), d


def _worker_chain(desc: tuple[str, dict]):
    digest, d = desc
    chain = _CHAINS.get(digest)
    if chain is None:
        from ..model.chain import Chain

        chain = Chain.from_dict(d)
        while len(_CHAINS) >= _KEPT_CHAINS:
            _CHAINS.pop(next(iter(_CHAINS)), None)
        _CHAINS[digest] = chain
    return chain


def _task(desc, spec: _Spec, start: int, stop: int, cutoff: float) -> _Tally:
    """One task of a cluster scan: samples ``start`` to ``stop`` in batches of ``spec.batch``, their tallies.

    ``start`` is a multiple of ``_BLOCK`` (the exact sums' blocks), so the tallies merge into the local ones.
    """
    chain = _worker_chain(desc)
    tally = spec.tally(chain, cutoff)
    rng, keys = spec.streams(start)
    with serial(), large_allocations():  # the worker's threads are the parallelism: no pool inside a task
        for s in range(start, stop, spec.batch):
            q = spec.plan.sample(rng, min(spec.batch, stop - s))
            tally.fold(_evaluate(chain, q, *spec.args), q, s, keys.random(len(q)))
    return tally


def _span(task: int | None, samples: int, threads: int) -> int:
    """Samples per task: ``task``, else a sixteenth of a thread's share (so the last tasks end close together),
    but at least ``PER_THREAD`` per thread of the cluster (so the scheduler, ~1 ms per task, is busy a tenth
    of the time at most, however many threads ask it for work), within ``[TASK, TASK_MOST]``; rounded up to a multiple
    of ``_BLOCK`` (the exact sums' blocks must not straddle two tasks)."""
    if task is None:
        threads = max(1, threads)
        task = min(TASK_MOST, max(TASK, samples // (16 * threads), PER_THREAD * threads))
    return -(-task // _BLOCK) * _BLOCK


def _cutoff(samples: int, reservoir: int) -> float:
    """The key below which a task keeps a sample for the subsample: about ``reservoir + 10 sqrt(reservoir)``
    samples of ``samples`` fall below it (the keys are uniform), so the ``reservoir`` smallest almost surely do;
    when fewer do (:attr:`_Reservoir.below` says), the scan is run again with no cutoff (the same report)."""
    return min(1.0, (reservoir + 10 * math.sqrt(reservoir) + 100) / samples)


def _on_cluster(client, jobs, task: int | None, progress) -> list[_Tally]:
    """Run scans (``[(chain, spec, samples)]``) as tasks on a ``dask.distributed`` cluster; their tallies.

    - The chain goes to every worker once, as its description (``client.scatter(..., broadcast=True)``).
    - Each task covers :func:`_span` samples and returns its tallies:
      counts, the exact sums and histogram, its worst, and its subsample candidates below :func:`_cutoff`
      (about ``reservoir`` rows in all, not per task).
    - At most twice as many tasks as the cluster has threads are in flight: the scheduler never holds more,
      whatever ``samples``; each result is merged as it arrives and dropped, so the client holds the merged
      tallies alone.
    - A task lost with its worker is run again by Dask (the same samples, so the same tallies).
    """
    if task is not None:
        task = _count(task, "task", 1)
    threads = sum(client.nthreads().values())
    spans = [_span(task, n, threads) for *_, n in jobs]
    total = sum(n for *_, n in jobs)
    descs = {}
    for chain, *_ in jobs:
        digest, d = _description(chain)
        if digest not in descs:
            descs[digest] = client.scatter([(digest, d)], broadcast=True, hash=False)[0]
    order = [_description(chain)[0] for chain, *_ in jobs]
    tallies: list[_Tally] = [spec.tally(chain) for chain, spec, _ in jobs]
    todo = list(range(len(jobs)))
    cutoffs = {j: _cutoff(jobs[j][2], jobs[j][1].reservoir) for j in todo}
    done = [0, total]
    while todo:
        pieces = [(j, s, min(s + spans[j], jobs[j][2])) for j in todo for s in range(0, jobs[j][2], spans[j])]
        _run(client, pieces, lambda j, s, e: (descs[order[j]], jobs[j][1], s, e, cutoffs[j]), tallies, done,
             progress)
        todo = [j for j in todo if tallies[j].kept.below < min(jobs[j][1].reservoir, jobs[j][2])]
        for j in todo:  # too few keys below the cutoff (about e^-50): once more, keeping every key
            tallies[j] = jobs[j][1].tally(jobs[j][0])
            cutoffs[j] = 1.0
            done[1] += jobs[j][2]
    return tallies


def _run(client, pieces, arguments, tallies, done, progress) -> None:
    """Submit ``_task(*arguments(j, start, stop))`` for each piece, a window at a time; merge each result."""
    from distributed import as_completed  # only a cluster scan needs Dask (the screw[dask] extra)

    token = uuid.uuid4().hex[:12]
    pieces = iter(pieces)
    slots = max(4, 2 * sum(client.nthreads().values()))
    live: dict = {}
    ready = as_completed()

    def submit(piece):
        j, s, _ = piece
        f = client.submit(_task, *arguments(*piece), key=f"screw-scan-{token}-{j}-{s}")
        live[f.key] = (f, piece)
        ready.add(f)

    try:
        for piece in itertools.islice(pieces, slots):
            submit(piece)
        for f in ready:
            _, (j, s, e) = live.pop(f.key)
            tallies[j].merge(f.result())
            done[0] += e - s
            if progress is not None:
                progress(*done)
            piece = next(pieces, None)
            if piece is not None:
                submit(piece)
    finally:
        if live:
            client.cancel([f for f, _ in live.values()])


def _count(x, what: str, least: int) -> int:
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < least:
        raise ScrewError(f"{what} must be a whole number >= {least}, got {x!r}")
    return int(x)


def _nonnegative(x, what: str) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ScrewError(f"{what} must be a number >= 0, got {x!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise ScrewError(f"{what} must be a finite number >= 0, got {x!r}")
    return v
