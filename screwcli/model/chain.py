"""The kinematic chain: unit twists, the home pose g_st(0), the variables and their limits.

A :class:`Chain` is plain data, made once from a URDF by :mod:`screwcli.model.loader` (or rebuilt from
:meth:`Chain.to_dict` by a scan's worker), plus its :class:`~screwcli.kinematics.engine.Engine`, built with it, and
methods over the engine's one call (:meth:`Chain.evaluate`). Every array it exposes is read-only. Conventions
(docs/conventions.md): twists are ``(v, omega)`` in the base frame at home; ``q`` are the chain's variables in
radians and metres, base to tip.

Two index spaces appear here:

- the ``m`` *physical* moving joints on the chain (``joints``, ``twists``), base to tip;
- the ``n`` *variables* (``joint_names``): physical joints that mimic nothing, plus joints that a chain joint
  mimics (even off the chain). Physical joint ``j`` moves by ``theta_j = multiplier_j * q[variable_j] + offset_j``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .._array import as_array, read_only
from ..constants import DECOMPOSITION_TOL, MAX_MAGNITUDE
from ..constants import IK_MAX_ITER as MAX_ITER
from ..constants import IK_RESTARTS as RESTARTS
from ..errors import ScrewError, did_you_mean
from ..kinematics.engine import Engine, Kinematics, asked, resolved_rates

if TYPE_CHECKING:
    from ..kinematics import analytic
    from ..kinematics.ik import IKResult

# The inverse kinematics (kinematics.analytic, families_small, ik, subproblems: ~60 ms of imports) is imported by
# the methods that solve it, on their first call: forward kinematics and Jacobians never pay for it.

METHODS = ("auto", "analytic", "numeric")
SWEEP = 32  # values of a swept joint, by default
SEED_LOCKS = 5  # values of the locked joint whose closed forms seed Chain._seeded_ik (measured, not used by auto)
MAX_SWEEP = 100_000  # the most a sweep may ask for (each value a closed-form solve of every target)


def _reads_position_only(d) -> bool:
    """The closed form of ``d`` reads the target's position alone (a chain of position joints only)."""
    from ..kinematics import families_small

    return isinstance(d, families_small.SmallDecomposition) and d.plan.position_only


def _and(names) -> str:
    names = [repr(x) for x in names]
    return ", ".join(names[:-1]) + " and " + names[-1] if len(names) > 1 else names[0]


def _poses(t, position_only: bool) -> np.ndarray:
    """Positions ``(..., 3)`` as poses ``(..., 4, 4)`` of the base's orientation (poses as they are)."""
    if not position_only:
        return t
    g = np.broadcast_to(np.eye(4), t.shape[:-1] + (4, 4)).copy()
    g[..., :3, 3] = t
    return g


class IKSolutions(NamedTuple):
    """Every closed-form solution of each target (:meth:`Chain.ik_all`).

    Attributes:
        q: ``(..., K, n)`` joint values, radians and metres (locked joints at their values).
        valid: ``(..., K)`` the solution reaches the target (on the true chain, within the tolerance) and lies
            within the joint limits.
        branch: ``(K,)`` the label of each slot's branch, the same for every target: slot ``k`` of neighbouring
            targets lies on the same branch.
        singular: ``(..., K)`` the solution is at a singular configuration (one representative of a continuum).
        position_error: ``(..., K)`` metres; rotation_error: ``(..., K)`` radians.
        family: the chain's :class:`~screwcli.kinematics.analytic.Family`.
        free_joints: ``(..., K, n)`` where ``singular``, the joints free there (they move along the Jacobian's
            null space without moving the tool, to first order: at a wrist singularity the joints whose axes
            align); False elsewhere and for locked joints.
        sweep_value: ``(K,)`` with ``sweep``: the swept joint's value of each slot (the slots of each value
            together, in the order of the values); else None.
    """

    q: np.ndarray
    valid: np.ndarray
    branch: tuple[str, ...]
    singular: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    family: analytic.Family
    free_joints: np.ndarray
    sweep_value: np.ndarray | None = None


class IKAnswer(NamedTuple):
    """One answer per target with how it was found (:meth:`Chain.ik_detailed`): the fields of
    :class:`~screwcli.kinematics.ik.IKResult` and ``method (...)`` (``"analytic"`` or ``"numeric"``),
    ``branch (...)`` (the closed-form branch's label, ``""`` for a numeric answer), ``singular (...)``,
    ``free_joints (..., n)`` (False where not singular) and, with ``sweep``, ``sweep_value (...)``."""

    q: np.ndarray
    success: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    iterations: np.ndarray
    method: np.ndarray
    branch: np.ndarray
    singular: np.ndarray
    free_joints: np.ndarray | None = None  # (..., n) where singular, the joints free there (IKSolutions')
    sweep_value: np.ndarray | None = None  # (...) with sweep: the swept joint's value of each answer


@dataclass(frozen=True)
class Limits:
    """Limits of one variable; ``None`` where the URDF gives none (continuous joints have no position limits)."""

    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    effort: float | None = None


@dataclass(frozen=True)
class Joint:
    """One physical moving joint of the chain, at the home configuration, in base coordinates.

    ``axis`` is ``omega`` (revolute, continuous) or ``v`` (prismatic), a unit vector; ``point`` is a point on the
    axis (the joint's origin); ``twist`` is ``(-omega x q, omega)`` or ``(v, 0)`` (MLS eq. 3.2). A ``reversed``
    joint lies between the base and the common ancestor of base and tip: the chain climbs it from its child to its
    parent, so ``axis`` is the URDF's negated (``parent`` and ``child`` stay the URDF's, as does the variable's sign).
    """

    name: str
    kind: str  # "revolute" | "continuous" | "prismatic"
    axis: tuple[float, float, float]
    point: tuple[float, float, float]
    parent: str
    child: str
    variable: int
    multiplier: float = 1.0
    offset: float = 0.0
    mimic: str | None = None  # the joint this one mimics (the URDF's <mimic joint>), if any
    reversed: bool = False  # traversed child to parent (between the base and the common ancestor): axis negated

    @property
    def twist(self) -> np.ndarray:
        w = np.array(self.axis)
        if self.kind == "prismatic":
            return np.concatenate([w, np.zeros(3)])
        return np.concatenate([-np.cross(w, np.array(self.point)), w])

    @property
    def is_revolute(self) -> bool:
        return self.kind != "prismatic"



@dataclass(frozen=True)
class _Derived:
    """What a Chain computes from its data when it is made."""

    twists: np.ndarray
    revolute: np.ndarray
    variable_index: np.ndarray
    multipliers: np.ndarray
    offsets: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    one_to_one: bool  # physical joints are the variables, in order, unscaled: Jacobian columns need no summing
    engine: Engine
    closed_forms: dict = field(default_factory=dict)  # (lock, tol) -> Decomposition or NoClosedForm, when asked


@dataclass(frozen=True)
class TreeJoint:
    """One joint of the whole URDF tree (for ``screw info`` and ``screw check``)."""

    name: str
    kind: str
    parent: str
    child: str


@dataclass(frozen=True, eq=False, repr=False)
class Chain:
    """A serial chain from ``base`` to ``tip`` in product-of-exponentials form.

    Attributes:
        robot: the robot's name (the URDF's ``<robot name>``).
        source: where it came from (a path, a robot name or ``"-"``), for messages.
        base, tip: link names.
        joint_names: the ``n`` variables, base to tip.
        variable_kinds: ``"revolute" | "continuous" | "prismatic"`` per variable.
        limits: :class:`Limits` per variable.
        joints: the ``m`` physical moving joints, base to tip.
        home: ``g_st(0)``, shape ``(4, 4)``.
        links: the links of the chain, base to tip; ``link_homes`` their poses at home ``(L, 4, 4)`` and
            ``link_depths`` how many physical moving joints precede each one.
        tree: every joint of the URDF; ``root``: the URDF's root link; ``all_links``: every link name.
    """

    robot: str
    source: str
    base: str
    tip: str
    joint_names: tuple[str, ...]
    variable_kinds: tuple[str, ...]
    limits: tuple[Limits, ...]
    joints: tuple[Joint, ...]
    home: np.ndarray
    links: tuple[str, ...]
    link_homes: np.ndarray
    link_depths: tuple[int, ...]
    tree: tuple[TreeJoint, ...] = ()
    root: str = ""
    all_links: tuple[str, ...] = ()
    _derived: _Derived = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        # Built once, here: every array the chain exposes is a read-only copy, and the engine is made from the
        # same data, so nothing can change one without the other and threads need no warm-up call.
        object.__setattr__(self, "home", read_only(as_array(self.home, (4, 4), "home")))
        homes = np.asarray(self.link_homes, dtype=np.float64).reshape(len(self.links), 4, 4)
        object.__setattr__(self, "link_homes", read_only(homes))
        m = len(self.joints)
        axes = np.array([j.axis for j in self.joints], dtype=np.float64).reshape(m, 3)
        points = np.array([j.point for j in self.joints], dtype=np.float64).reshape(m, 3)
        revolute = np.array([j.is_revolute for j in self.joints], dtype=bool)
        index = np.array([j.variable for j in self.joints], dtype=np.intp)
        multipliers = np.array([j.multiplier for j in self.joints], dtype=np.float64)
        d = _Derived(
            twists=read_only(np.array([j.twist for j in self.joints], dtype=np.float64).reshape(m, 6)),
            revolute=read_only(revolute),
            variable_index=read_only(index),
            multipliers=read_only(multipliers),
            offsets=read_only(np.array([j.offset for j in self.joints], dtype=np.float64)),
            lower=read_only([-np.inf if lim.lower is None else lim.lower for lim in self.limits]),
            upper=read_only([np.inf if lim.upper is None else lim.upper for lim in self.limits]),
            one_to_one=m == self.n and bool(np.array_equal(index, np.arange(m))) and bool(np.all(multipliers == 1.0)),
            engine=Engine(axes, points, revolute, self.home, self.link_homes, self.link_depths),
        )
        object.__setattr__(self, "_derived", d)

    def __repr__(self) -> str:
        """One line: ``Chain('ur5': base_link -> tool0, 6 joints RRRRRR)`` (R revolute, P prismatic)."""
        n = len(self.joint_names)
        kinds = "".join("P" if k == "prismatic" else "R" for k in self.variable_kinds)
        return (f"Chain({self.robot!r}: {self.base} -> {self.tip}, {n} joint{'' if n == 1 else 's'}"
                f"{' ' + kinds if kinds else ''})")

    # ------------------------------------------------------------------ derived data (read-only arrays)
    @property
    def n(self) -> int:
        """Number of variables."""
        return len(self.joint_names)

    @property
    def twists(self) -> np.ndarray:
        """Unit twists ``xi_i`` of the physical moving joints at home, base frame, ``(m, 6)`` (MLS eq. 3.2)."""
        return self._derived.twists

    @property
    def revolute(self) -> np.ndarray:
        """Boolean mask over physical joints: revolute or continuous, ``(m,)``."""
        return self._derived.revolute

    @property
    def variable_index(self) -> np.ndarray:
        """For each physical joint, the index of the variable that drives it, ``(m,)``."""
        return self._derived.variable_index

    @property
    def multipliers(self) -> np.ndarray:
        """``multiplier_j`` per physical joint (1 unless it mimics another), ``(m,)``."""
        return self._derived.multipliers

    @property
    def offsets(self) -> np.ndarray:
        """``offset_j`` per physical joint (0 unless it mimics another), ``(m,)``."""
        return self._derived.offsets

    @property
    def lower(self) -> np.ndarray:
        """Lower position limits per variable, ``-inf`` where none, ``(n,)``."""
        return self._derived.lower

    @property
    def upper(self) -> np.ndarray:
        """Upper position limits per variable, ``+inf`` where none, ``(n,)``."""
        return self._derived.upper

    @property
    def engine(self) -> Engine:
        """The product-of-exponentials engine of this chain, over the physical joints (made with the chain)."""
        return self._derived.engine

    # ------------------------------------------------------------------ configuration handling
    def check_q(self, q) -> np.ndarray:
        """Return ``q`` as a float array of shape ``(..., n)``, or raise ScrewError naming the expected joints
        (or the joint, and the configuration, whose value is not finite or beyond ±1e100)."""
        return check_joint_values(q, self.joint_names, self.variable_kinds)

    def expand(self, q) -> np.ndarray:
        """Physical joint values ``theta_j = multiplier_j q[variable_j] + offset_j``: ``(..., n) -> (..., m)``."""
        a = self.check_q(q)
        return a[..., self.variable_index] * self.multipliers + self.offsets

    def zero(self) -> np.ndarray:
        """The home configuration, ``(n,)`` zeros."""
        return np.zeros(self.n)

    # ------------------------------------------------------------------ kinematics: one call, and conveniences
    def evaluate(self, q, jacobian: str | None = None, *, twists: bool = False, lines: bool = False,
                 links: bool = False) -> Kinematics:
        """One sweep over the joints at ``q``, returning what was asked for (the other fields are ``None``).

        Args:
            q: ``(..., n)`` variables, radians and metres.
            jacobian: ``"spatial"`` (J^s, MLS eq. 3.54), ``"body"`` (J^b = Ad_g^-1 J^s, eq. 3.55) or ``"hybrid"``
                (tool-origin velocity and angular velocity in base axes); None for no Jacobian.
            twists: also the joints' current twists ``xi_i'``, ``(..., m, 6)``.
            lines: also the joints' current axis lines: directions ``axes`` and points ``points``, ``(..., m, 3)``.
            links: also the poses of every link on the chain (``links``), ``(..., L, 4, 4)``.

        Returns:
            :class:`~screwcli.Kinematics`: ``pose`` ``(..., 4, 4)`` always; ``jacobian`` ``(..., 6, n)``
            with one column per variable (a mimic joint's column adds to its master's, scaled by the multiplier).
        """
        r = self.engine.evaluate(self.expand(q), jacobian, twists=twists, lines=lines, links=links)
        return r if r.jacobian is None else r._replace(jacobian=self._to_variables(r.jacobian))

    def fk(self, q) -> np.ndarray:
        """Forward kinematics ``g_st(q) = exp(xi_1 th_1) ... exp(xi_m th_m) g_st(0)`` (MLS eq. 3.3), ``(..., 4, 4)``."""
        return self.evaluate(q).pose

    def jacobian(self, q, frame: str = "spatial") -> np.ndarray:
        """Manipulator Jacobian in ``frame`` (see :meth:`evaluate`), ``(..., 6, n)``, rows ``(vx, ..., wz)``."""
        return asked(self.evaluate(q, frame).jacobian)

    def fk_jacobian(self, q, frame: str = "spatial") -> tuple[np.ndarray, np.ndarray]:
        """``(fk(q), jacobian(q, frame))`` computed in one sweep over the joints."""
        r = self.evaluate(q, frame)
        return r.pose, asked(r.jacobian)

    def fk_jacobian_twists(self, q, frame: str = "spatial") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(fk(q), jacobian(q, frame), joint_twists(q))`` from one sweep over the joints."""
        r = self.evaluate(q, frame, twists=True)
        return r.pose, asked(r.jacobian), asked(r.twists)

    def joint_twists(self, q) -> np.ndarray:
        """Current twists of the physical joints in the base frame ``xi_i'`` (MLS eq. 3.54), ``(..., m, 6)``."""
        return asked(self.evaluate(q, twists=True).twists)

    def link_poses(self, q) -> np.ndarray:
        """Poses of every link on the chain (``links``), base frame, ``(..., L, 4, 4)``."""
        return asked(self.evaluate(q, links=True).links)

    def resolved_rates(self, q, V, frame: str = "spatial", *, threshold: float = 1e-3, damping: float | None = None):
        """Joint velocities that give the twist ``V`` (in ``frame``) at ``q``: ``theta_dot = J^-1 V``, made safe.

        See :func:`screwcli.kinematics.engine.resolved_rates` for when it is exact, least squares or damped.
        """
        return resolved_rates(self.jacobian(q, frame), V, threshold=threshold, damping=damping)

    def ik(self, target, q0=None, *, method: str = "auto", lock=None, sweep=None,
           decomposition_tol: float = DECOMPOSITION_TOL, seed: int = 0, restarts: int = RESTARTS, tol=None,
           max_iter: int = MAX_ITER, position_only: bool = False, limits: bool = True) -> IKResult:
        """Inverse kinematics: one answer per target, ``(..., 4, 4) -> IKResult`` with ``q (..., n)``.

        ``method="numeric"`` is damped Newton on the body twist with restarts (:func:`screwcli.kinematics.ik.solve`,
        which takes ``options``); ``"analytic"`` the closed form (:meth:`ik_all`), the valid solution nearest ``q0``
        (default: the middle of each joint's range); ``"auto"`` the closed form where the chain decomposes and
        the numeric solver otherwise, and for the targets the closed form does not reach within the limits.
        ``lock`` (closed form only) holds joints at values: ``{"panda_joint7": 0.3}``; ``sweep`` (closed form
        only, see :meth:`ik_all`) samples one more joint over its range and answers with the nearest solution
        over all its values.
        """
        from ..kinematics.ik import IKResult

        options = dict(seed=seed, restarts=restarts, tol=tol, max_iter=max_iter, position_only=position_only,
                       limits=limits)
        return IKResult(*self.ik_detailed(target, q0, method=method, lock=lock, sweep=sweep,
                                          decomposition_tol=decomposition_tol, **options)[:5])

    def ik_detailed(self, target, q0=None, *, method: str = "auto", lock=None, sweep=None,
                    decomposition_tol: float = DECOMPOSITION_TOL, **options) -> IKAnswer:
        """:meth:`ik`, and for each target the method that answered it, its branch and whether it is singular."""
        from ..kinematics import analytic
        from ..kinematics.ik import check_targets, tolerances
        from ..kinematics.ik import solve as solve_ik
        from ..kinematics.subproblems import wrap_angle

        if method not in METHODS:
            raise ScrewError(f"unknown IK method {method!r}: choose one of {', '.join(METHODS)}", param="method")
        closed = None
        position_only = bool(options.get("position_only"))
        if sweep is not None and method == "numeric":
            raise ScrewError("sweep samples a joint for the closed form; the numeric solver moves every joint")
        if method != "numeric":
            try:
                closed = self.decomposition(self._sweep_lock(lock, sweep), tol=decomposition_tol)
                if method == "auto" and closed.kind.startswith("search-") and not lock and sweep is None:
                    raise analytic.NoClosedForm("a 1-D search: slower than the numeric solver for one answer")
                if position_only and not _reads_position_only(closed):
                    raise analytic.NoClosedForm(f"the closed form solves {closed.family.matches} from the whole "
                                                "pose: position_only needs method='numeric'")
            except analytic.NoClosedForm:
                if method == "analytic" or lock or sweep is not None:
                    raise
                closed = None
        if closed is None:
            if lock:
                raise ScrewError("lock holds joints for the closed form; the numeric solver moves every joint")
            # a redundant chain stays with the numeric solver's own restarts: seeding them from the closed forms
            # of locked variants (_seeded_ik) was measured slower on the Panda and the iiwa (docs/ik.md)
            r = solve_ik(self, target, q0, **options)
            shape = r.success.shape
            return IKAnswer(*r, np.full(shape, "numeric", dtype=object), np.full(shape, "", dtype=object),
                            np.zeros(shape, dtype=bool))
        t = check_targets(target, position_only)
        batch = t.shape[:-1] if position_only else t.shape[:-2]
        solve_ik(self, np.zeros((0, 3) if position_only else (0, 4, 4)), None, **options)  # options checked
        if q0 is not None:
            start = self.check_q(q0)
            try:
                np.broadcast_to(start, batch + (self.n,))
            except ValueError:
                raise ScrewError(f"q0 has shape {np.shape(q0)}; expected (n,) or the targets' batch {batch} + (n,)")\
                    from None
        sols = self.ik_all(t, lock, sweep=sweep, unique=True, limits=options.get("limits", True),
                           tol=options.get("tol"), decomposition_tol=decomposition_tol, position_only=position_only)
        n = self.n
        near = self._centre() if q0 is None else self.check_q(q0)
        near = np.broadcast_to(near, batch + (n,))
        d = sols.q - near[..., None, :]
        rev = np.array(self.variable_kinds) != "prismatic"
        d[..., rev] = wrap_angle(d[..., rev])
        dist = np.linalg.norm(d, axis=-1)
        tol_p, tol_r = tolerances(self, options.get("tol"))
        bad = sols.position_error / tol_p
        if not position_only:
            bad = np.maximum(bad, sols.rotation_error / tol_r)
        score = np.where(sols.valid, dist, np.inf)
        pick = np.where(sols.valid.any(axis=-1), np.argmin(score, axis=-1), np.argmin(bad, axis=-1))
        take = lambda a: np.take_along_axis(a, pick[..., None], axis=-1)[..., 0]  # noqa: E731
        q = np.take_along_axis(sols.q, pick[..., None, None], axis=-2)[..., 0, :]
        success = take(sols.valid)
        if options.get("limits", True):
            q = np.clip(q, self.lower, self.upper)
        flat_q, flat_t = q.reshape(-1, n), _poses(t, position_only).reshape(-1, 4, 4)
        _, perr, rerr = analytic.body_error(self.fk(flat_q).reshape(-1, 4, 4), flat_t)
        perr, rerr = perr.reshape(batch), rerr.reshape(batch)
        if position_only:
            rerr = np.full(batch, np.nan)
            success &= perr <= tol_p
        else:
            success &= (perr <= tol_p) & (rerr <= tol_r)
        labels = np.array(sols.branch, dtype=object)
        branch = np.where(success, labels[pick] if labels.size else "", "")
        singular = take(sols.singular) & success
        free = np.take_along_axis(sols.free_joints, pick[..., None, None], axis=-2)[..., 0, :] & singular[..., None]
        methods: np.ndarray = np.full(batch, "analytic", dtype=object)
        iters: np.ndarray = np.zeros(batch, dtype=np.int64)
        swept = None if sols.sweep_value is None else sols.sweep_value[pick]
        if method == "auto" and not np.all(success) and not lock and sweep is None:
            # on flat copies (a single target has the batch ()), then back to the batch's shape
            q, success, perr, rerr = (np.array(a).reshape((-1,) + a.shape[len(batch):])
                                      for a in (q, success, perr, rerr))
            iters, methods, branch, singular = (np.array(a).reshape(-1) for a in (iters, methods, branch, singular))
            todo = np.flatnonzero(~success)
            flat = t.reshape((-1, 3) if position_only else (-1, 4, 4))
            # from the caller's start, as method="numeric" would: auto is never worse than numeric (by its score)
            first = None if q0 is None else np.broadcast_to(near, batch + (n,)).reshape(-1, n)[todo]
            r = solve_ik(self, flat[todo], first, **options)
            if position_only:
                better = r.success | (r.position_error < perr[todo])
            else:
                better = r.success | (np.maximum(r.position_error / tol_p, r.rotation_error / tol_r)
                                      < np.maximum(perr[todo] / tol_p, rerr[todo] / tol_r))
            idx = todo[better]
            q[idx], success[idx], perr[idx], rerr[idx] = (r.q[better], r.success[better], r.position_error[better],
                                                         r.rotation_error[better])
            iters[idx], methods[idx], branch[idx], singular[idx] = r.iterations[better], "numeric", "", False
            free = free.reshape(-1, n)
            free[idx] = False
            q = q.reshape(batch + (n,))
            success, perr, rerr, iters, methods, branch, singular = (
                a.reshape(batch) for a in (success, perr, rerr, iters, methods, branch, singular))
            free = free.reshape(batch + (n,))
        return IKAnswer(q, success, perr, rerr, iters, methods, branch, singular, free, swept)

    def _seed_joint(self, decomposition_tol: float) -> str | None:
        """The joint whose lock leaves a closed form to seed the numeric solver of a redundant chain with (the
        first from the tip that does, at the middle of its range: the Panda's and the iiwa's joint 7), or None:
        a chain of six variables or fewer, or none that decomposes (the numeric solver alone)."""
        from ..kinematics import analytic  # (the IK modules are imported on first use)

        if self.n <= 6:
            return None
        key = ("seed", float(decomposition_tol))
        cache = self._derived.closed_forms
        if key not in cache:
            cache[key] = None
            for i in reversed(range(self.n)):
                lo, hi = float(self.lower[i]), float(self.upper[i])
                if not (np.isfinite(lo) and np.isfinite(hi)):
                    continue
                try:
                    self.decomposition({self.joint_names[i]: 0.5 * (lo + hi)}, tol=decomposition_tol)
                except analytic.NoClosedForm:
                    continue
                cache[key] = self.joint_names[i]
                break
        return cache[key]

    def _seeded_ik(self, target, q0=None, joint: str | None = None, decomposition_tol: float | None = None,
                   **options) -> IKResult:
        """The numeric solver, seeded for the targets its first start misses: its start 0 (``q0``) for every
        target, then for each one not reached, start 0 again from the closed-form solution of the chain with
        ``joint`` locked nearest ``q0`` (``SEED_LOCKS`` values of the joint, the middle of its range first, each
        tried on the targets still without one; none valid: the closed form's least-bad answer), and its random
        restarts after that. The iterations of both are counted. ``joint``: default :meth:`_seed_joint`'s (a
        chain without one raises NoClosedForm). Not what ``auto`` does (measured slower: docs/ik.md); kept for
        ``tests/benchmarks/bench_ik.py``, which measures it against the numeric solver on the same targets."""
        from ..kinematics import analytic
        from ..kinematics.ik import IKResult, check_targets, tolerances
        from ..kinematics.ik import solve as solve_ik

        if decomposition_tol is None:
            decomposition_tol = analytic.DECOMPOSITION_TOL
        joint = joint or self._seed_joint(decomposition_tol)
        if joint is None:
            raise analytic.NoClosedForm("no joint of the chain leaves a closed form when locked")
        t = check_targets(target)
        batch = t.shape[:-2]
        n = self.n
        first = solve_ik(self, t, q0, **{**options, "restarts": 0})
        if np.all(first.success):
            return first
        flat = t.reshape(-1, 4, 4)
        near = np.broadcast_to(self._centre() if q0 is None else self.check_q(q0), batch + (n,)).reshape(-1, n)
        out = [np.array(a).reshape((-1,) + a.shape[len(batch):]) for a in first]
        todo = np.flatnonzero(~out[1])
        seeds = self._locked_seeds(flat[todo], near[todo], joint, decomposition_tol, options)
        r = solve_ik(self, flat[todo], seeds, **options)
        tol_p, tol_r = tolerances(self, options.get("tol"))
        better = r.success | (np.maximum(r.position_error / tol_p, r.rotation_error / tol_r)
                              < np.maximum(out[2][todo] / tol_p, out[3][todo] / tol_r))
        idx = todo[better]
        for a, b in zip(out[:4], r[:4], strict=True):
            a[idx] = b[better]
        out[4][todo] += r.iterations
        return IKResult(*(a.reshape(batch + a.shape[1:]) for a in out))

    def _locked_seeds(self, T, near, joint: str, decomposition_tol: float, options) -> np.ndarray:
        """A start ``(m, n)`` for each target ``T`` ``(m, 4, 4)``: the valid closed-form solution nearest ``near``
        with ``joint`` held at the first of ``SEED_LOCKS`` values that has one (the middle of its range, then
        values ever farther from it), else the least-bad closed-form answer over them all, within the limits."""
        from ..kinematics import analytic
        from ..kinematics.ik import tolerances
        from ..kinematics.subproblems import wrap_angle

        i = self.joint_names.index(joint)
        lo, hi = float(self.lower[i]), float(self.upper[i])
        k = np.arange(SEED_LOCKS)
        # 0, +1, -1, +2, -2, ... steps of a (SEED_LOCKS + 1)-th of the range from the middle
        values = 0.5 * (lo + hi) + (hi - lo) / (SEED_LOCKS + 1) * np.where(k % 2, (k + 1) // 2, -(k // 2))
        rev = np.array(self.variable_kinds) != "prismatic"
        tol_p, tol_r = tolerances(self, options.get("tol"))
        seeds = near.copy()
        found = np.zeros(len(T), dtype=bool)
        best = np.full(len(T), np.inf)
        for v in values:
            todo = np.flatnonzero(~found)
            if not todo.size:
                break
            try:
                s = self.ik_all(T[todo], {joint: float(v)}, unique=True, limits=options.get("limits", True),
                                tol=options.get("tol"), decomposition_tol=decomposition_tol)
            except analytic.NoClosedForm:  # (the family found at the middle of the range, not at this value)
                continue
            d = s.q - near[todo, None, :]
            d[..., rev] = wrap_angle(d[..., rev])
            dist = np.where(s.valid, np.linalg.norm(d, axis=-1), np.inf)
            bad = np.maximum(s.position_error / tol_p, s.rotation_error / tol_r)
            bad = np.where(np.isfinite(bad) & ~s.valid, bad, np.inf)
            ok = s.valid.any(axis=-1)
            pick = np.where(ok, np.argmin(dist, axis=-1), np.argmin(bad, axis=-1))
            q = np.take_along_axis(s.q, pick[:, None, None], axis=-2)[:, 0]
            least = np.take_along_axis(bad, pick[:, None], axis=-1)[:, 0]
            take = (ok | (least < best[todo])) & np.all(np.isfinite(q), axis=-1)
            seeds[todo[take]] = q[take]
            best[todo] = np.where(ok, 0.0, np.minimum(least, best[todo]))
            found[todo[ok]] = True
        return np.clip(seeds, self.lower, self.upper)  # (a least-bad answer may lie outside them)

    def _centre(self) -> np.ndarray:
        lo, hi = self.lower, self.upper
        finite = np.isfinite(lo) & np.isfinite(hi)
        return np.where(finite, 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)), 0.0)

    # ------------------------------------------------------------------ closed form
    def _lock(self, lock) -> dict[int, float]:
        """``{variable index: value}`` from ``{name: value}``; raises ScrewError for unknown names or bad values."""
        out: dict[int, float] = {}
        for name, value in dict(lock or {}).items():
            if name not in self.joint_names:
                hint = did_you_mean(name, self.joint_names)
                raise ScrewError(f"cannot lock {name!r}: not a joint of the chain{hint}", param="lock")
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ScrewError(f"lock {name}: expected a number, got {value!r}", param="lock") from None
            i = self.joint_names.index(name)
            if not np.isfinite(v) or not (self.lower[i] <= v <= self.upper[i]):
                raise ScrewError(f"lock {name}={value}: outside the joint's range [{self.lower[i]:g}, "
                                 f"{self.upper[i]:g}]", param="lock")
            out[i] = v
        return out

    def sweep_values(self, sweep, lock=None) -> tuple[str, np.ndarray]:
        """``(name, values)`` of ``sweep``: a joint name (``SWEEP`` values) or ``(name, count)``, the values
        evenly over the joint's limits, both ends included (a joint without limits: ``count`` angles over a turn,
        ``-pi`` included, ``pi`` not). Raises ScrewError for an unknown or locked joint, a bad count, or a
        prismatic joint without limits."""
        if isinstance(sweep, str):
            name, count = sweep, SWEEP
        else:
            try:
                name, count = sweep
            except (TypeError, ValueError):
                raise ScrewError(f"sweep must be a joint name or (name, count), got {sweep!r}", param="sweep") \
                    from None
        if name not in self.joint_names:
            raise ScrewError(f"cannot sweep {name!r}: not a joint of the chain{did_you_mean(name, self.joint_names)}",
                             param="sweep")
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 1 <= count <= MAX_SWEEP:
            raise ScrewError(f"sweep {name}: the count must be a whole number from 1 to {MAX_SWEEP}, got {count!r}",
                             param="sweep")
        if name in dict(lock or {}):
            raise ScrewError(f"sweep {name}: it is locked too; sweep it or lock it", param="sweep")
        i = self.joint_names.index(name)
        lo, hi = float(self.lower[i]), float(self.upper[i])
        if np.isfinite(lo) and np.isfinite(hi):
            values = np.linspace(lo, hi, int(count)) if count > 1 else np.array([0.5 * (lo + hi)])
        elif self.variable_kinds[i] == "prismatic":
            raise ScrewError(f"sweep {name}: a prismatic joint without limits has no range to sweep", param="sweep")
        else:
            values = np.linspace(-np.pi, np.pi, int(count), endpoint=False)
        return name, values

    def _sweep_lock(self, lock, sweep) -> dict:
        """``lock`` with the swept joint at its first value (for the decomposition), or ``lock`` without sweep."""
        if sweep is None:
            return dict(lock or {})
        name, values = self.sweep_values(sweep, lock)
        return {**dict(lock or {}), name: float(values[0])}

    def decomposition(self, lock=None, *, tol: float = DECOMPOSITION_TOL) -> analytic.Decomposition:
        """The chain's closed-form family (with ``lock``: of the chain left when those joints are held), as
        :func:`screwcli.kinematics.analytic.decompose`; raises ``NoClosedForm`` (a ScrewError) saying why not."""
        from ..kinematics import analytic

        held = self._lock(lock)
        key = (tuple(sorted(held.items())), float(tol))
        cache = self._derived.closed_forms
        if key in cache:
            found = cache[key]
            if isinstance(found, analytic.NoClosedForm):
                raise found
            return found
        try:
            q = np.zeros(self.n)
            for i, v in held.items():
                q[i] = v
            r = self.engine.evaluate(self.expand(q), lines=True)  # mimic joints at their offsets: folded axes
            free = [j for j in range(len(self.joints)) if self.variable_index[j] not in held]
            still = [self.joints[j].name for j in free if self.multipliers[j] == 0.0]
            if still:
                raise analytic.NoClosedForm(f"no closed form: {_and(still)} mimic with multiplier 0 (they do not "
                                            "move)")
            driven = np.bincount(self.variable_index[free], minlength=self.n)
            if np.any(driven > 1):  # one variable turning two axes of the chain is not a chain of joints
                v = int(np.argmax(driven > 1))
                names = [self.joints[j].name for j in free if self.variable_index[j] == v]
                raise analytic.NoClosedForm(f"no closed form: {_and(names)} move together (mimic joints of "
                                            f"{self.joint_names[v]!r}): lock {self.joint_names[v]!r} to solve "
                                            "the rest")
            kinds = [self.joints[j].kind for j in free]
            found = analytic.decompose(np.asarray(r.axes)[free], np.asarray(r.points)[free], kinds, r.pose, tol=tol)
        except analytic.NoClosedForm as e:
            cache[key] = e
            raise
        cache[key] = found
        return found

    def ik_family(self, lock=None, *, tol: float = DECOMPOSITION_TOL) -> analytic.Family:
        """The closed-form family of the chain (raises ``NoClosedForm`` with the reason where there is none)."""
        return self.decomposition(lock, tol=tol).family

    def ik_all(self, target, lock=None, *, sweep=None, unique: bool = False, limits: bool = True, tol=None,
               decomposition_tol: float = DECOMPOSITION_TOL, position_only: bool = False) -> IKSolutions:
        """Every closed-form solution of each target: ``(..., 4, 4) -> IKSolutions`` with ``q (..., K, n)``.

        Args:
            target: ``(..., 4, 4)`` tool poses in the base frame.
            lock: ``{joint name: value}`` joints held (a redundant arm leaves six to solve).
            sweep: a joint name, or ``(name, count)``: that joint is held in turn at ``count`` values over its
                limits (default ``SWEEP`` = 32, both ends included; :meth:`sweep_values`) and the solutions of
                every value returned together, value by value, ``sweep_value`` saying each slot's (the Panda
                with joint 7 swept has a spherical shoulder at every value).
            unique: one representative per branch; otherwise a revolute joint whose range spans more than a turn
                gives every angle within it that reaches the pose (the UR5's +-2 pi: up to 2^6 per branch).
            limits: a solution outside the joint limits is not valid (False: every solution, in ``(-pi, pi]``).
            tol: the residual a solution must reach, as :func:`screwcli.kinematics.ik.solve`'s (default 1e-9).
            decomposition_tol: how far from ideal the axes may be (radians; times the chain's size, metres).
            position_only: targets are positions ``(..., 3)`` (or poses whose position is used), for a family
                whose closed form reads the position alone (``family.matches``, e.g. a 3R arm's "the position");
                rotation_error is then nan.

        Raises:
            NoClosedForm (a ScrewError): the chain fits no closed-form family; ScrewError: bad targets or lock.
        """
        from ..kinematics import analytic, families_small
        from ..kinematics.ik import check_targets, tolerances

        if sweep is not None:
            name, values = self.sweep_values(sweep, lock)
            parts = [self.ik_all(target, {**dict(lock or {}), name: float(v)}, unique=unique, limits=limits, tol=tol,
                                 decomposition_tol=decomposition_tol, position_only=position_only) for v in values]
            return IKSolutions(np.concatenate([p.q for p in parts], -2),
                               np.concatenate([p.valid for p in parts], -1),
                               tuple(b for p in parts for b in p.branch),
                               np.concatenate([p.singular for p in parts], -1),
                               np.concatenate([p.position_error for p in parts], -1),
                               np.concatenate([p.rotation_error for p in parts], -1), parts[0].family,
                               np.concatenate([p.free_joints for p in parts], -2),
                               np.repeat(values, [len(p.branch) for p in parts]))
        d = self.decomposition(lock, tol=decomposition_tol)
        t = check_targets(target, position_only)
        held = self._lock(lock)
        if position_only and not _reads_position_only(d):
            raise analytic.NoClosedForm(f"the closed form solves {d.family.matches} from the whole pose: "
                                        "position_only needs method='numeric'")
        if position_only and isinstance(d, families_small.SmallDecomposition):
            sol = families_small.solve(d, _poses(t, True), tol=tolerances(self, tol), position_only=True)
            sol = sol._replace(rotation_error=np.full(sol.rotation_error.shape, np.nan))
        else:
            sol = analytic.solve(d, t, tol=tolerances(self, tol))
        # the decomposition's joints are the physical joints left free, each moved by one variable: theta_j =
        # multiplier_j (q_v - q_v at the decomposition) from where it was made (mimic offsets folded in there)
        free = np.array([j for j in range(len(self.joints)) if self.variable_index[j] not in held], dtype=np.intp)
        var, mult = self.variable_index[free], self.multipliers[free]
        # turns and limits where the joints turn: a mimic's range is its master's, scaled
        lo = np.where(mult > 0, mult * self.lower[var], mult * self.upper[var])
        hi = np.where(mult > 0, mult * self.upper[var], mult * self.lower[var])
        if not limits:
            lo, hi = np.full(len(free), -np.inf), np.full(len(free), np.inf)
        wrap = self.revolute[free]  # a prismatic joint takes its limits as they are (no turns)
        theta, valid, slot = analytic.representatives(sol.theta, sol.valid, lo, hi, wrap, unique=unique)
        q = np.zeros(theta.shape[:-1] + (self.n,))
        q[..., var] = theta / mult
        for i, v in held.items():
            q[..., i] = v
        free_q = np.zeros(sol.theta.shape[:-1] + (self.n,), dtype=bool)
        if sol.free is not None:
            free_q[..., var] = sol.free
        return IKSolutions(q, valid, tuple(sol.branch[k] for k in slot), sol.singular[..., slot],
                           sol.position_error[..., slot], sol.rotation_error[..., slot], d.family,
                           free_q[..., slot, :])

    def _to_variables(self, J: np.ndarray) -> np.ndarray:
        """Sum physical-joint columns into variable columns with their multipliers: ``(..., 6, m) -> (..., 6, n)``."""
        if self._derived.one_to_one:
            return J
        idx = self.variable_index
        out = np.zeros(J.shape[:-1] + (self.n,))
        scaled = J * self.multipliers
        for j in range(len(self.joints)):  # a loop over joints, never over configurations
            out[..., idx[j]] += scaled[..., j]
        return out

    # ------------------------------------------------------------------ serialisation (a scan's workers)
    def to_dict(self) -> dict:
        """A JSON-able description, exact (floats round-trip through JSON)."""
        return {
            "robot": self.robot,
            "source": self.source,
            "base": self.base,
            "tip": self.tip,
            "joint_names": list(self.joint_names),
            "variable_kinds": list(self.variable_kinds),
            "limits": [[lim.lower, lim.upper, lim.velocity, lim.effort] for lim in self.limits],
            "joints": [
                [j.name, j.kind, list(j.axis), list(j.point), j.parent, j.child, j.variable, j.multiplier, j.offset,
                 j.mimic, j.reversed]
                for j in self.joints
            ],
            "home": self.home.tolist(),
            "links": list(self.links),
            "link_homes": self.link_homes.tolist(),
            "link_depths": list(self.link_depths),
            "tree": [[t.name, t.kind, t.parent, t.child] for t in self.tree],
            "root": self.root,
            "all_links": list(self.all_links),
        }

    @classmethod
    def from_dict(cls, d: dict) -> Chain:
        """Inverse of :meth:`to_dict`; raises KeyError/TypeError/ValueError on a malformed dict."""
        home = as_array(d["home"], (4, 4), "home")
        link_homes = np.asarray(d["link_homes"], dtype=float).reshape(len(d["links"]), 4, 4)
        return cls(
            robot=str(d["robot"]),
            source=str(d["source"]),
            base=str(d["base"]),
            tip=str(d["tip"]),
            joint_names=tuple(str(x) for x in d["joint_names"]),
            variable_kinds=tuple(str(x) for x in d["variable_kinds"]),
            limits=tuple(Limits(*lim) for lim in d["limits"]),
            joints=tuple(
                Joint(
                    name=j[0], kind=j[1], axis=_xyz(j[2]), point=_xyz(j[3]),
                    parent=j[4], child=j[5], variable=int(j[6]), multiplier=float(j[7]), offset=float(j[8]),
                    mimic=None if j[9] is None else str(j[9]), reversed=bool(j[10]),
                )
                for j in d["joints"]
            ),
            home=home,
            links=tuple(d["links"]),
            link_homes=link_homes,
            link_depths=tuple(int(x) for x in d["link_depths"]),
            tree=tuple(TreeJoint(*t) for t in d["tree"]),
            root=str(d["root"]),
            all_links=tuple(d["all_links"]),
        )


def check_joint_values(q, joint_names: tuple[str, ...], variable_kinds: tuple[str, ...]) -> np.ndarray:
    """``q`` as a float array ``(..., n)`` for the variables ``joint_names`` (``n`` of them), each finite and
    within ``±MAX_MAGNITUDE``: what :meth:`Chain.check_q` and :meth:`screwcli.MultiChain.check_q` take.

    Raises:
        ScrewError: naming the joints expected, or the joint (and configuration) whose value is refused.
    """
    n = len(joint_names)
    try:
        a = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScrewError(f"q must be numbers, one per joint: {', '.join(joint_names)}", param="q") from None
    if a.ndim == 0 or a.shape[-1] != n:
        got = 0 if a.ndim == 0 else a.shape[-1]
        names = ", ".join(joint_names) if joint_names else "(none)"
        raise ScrewError(f"expected {n} joint values ({names}), got {got}", param="q")
    bad = ~(np.abs(a) <= MAX_MAGNITUDE)  # nan and inf too
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        at = f"configuration {list(where[:-1])}: " if len(where) > 1 else ""
        name, x = joint_names[where[-1]], float(a[where])
        unit = "m" if variable_kinds[where[-1]] == "prismatic" else "rad"
        why = "is not a finite number" if not np.isfinite(x) else (f"is beyond ±{MAX_MAGNITUDE:g} {unit}, the "
                                                                 "largest joint value screw takes (no robot is "
                                                                 "that large)")
        raise ScrewError(f"{at}joint {name!r} = {x:g} {why}", param="q")
    return a


def _xyz(v) -> tuple[float, float, float]:
    """Three floats from a sequence; ValueError unless it holds exactly three."""
    x, y, z = (float(c) for c in v)
    return x, y, z
