"""The kinematic chain: unit twists, the home pose g_st(0), the variables and their limits.

A :class:`Chain` is plain data, made once from a URDF by :mod:`screwcli.loader` (or read back from the
model cache), plus methods that delegate to :mod:`screwcli.kinematics`. Conventions
(../shared/CONVENTIONS.md): twists are ``(v, omega)`` in the base frame at home; ``q`` are the chain's
variables in radians and metres, base to tip.

Two index spaces appear here:

- the ``m`` *physical* moving joints on the chain (``joints``, ``twists``), base to tip;
- the ``n`` *variables* (``joint_names``): physical joints that mimic nothing, plus joints that a chain joint
  mimics (even off the chain). Physical joint ``j`` moves by ``theta_j = multiplier_j * q[variable_j] + offset_j``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._array import as_array
from .constants import FRAMES
from .errors import ScrewError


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
    axis (the joint's origin); ``twist`` is ``(-omega x q, omega)`` or ``(v, 0)`` (MLS eq. 3.2).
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
class TreeJoint:
    """One joint of the whole URDF tree (for ``screw info`` and ``screw check``)."""

    name: str
    kind: str
    parent: str
    child: str


@dataclass(frozen=True, eq=False)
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
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    # ------------------------------------------------------------------ derived data
    @property
    def n(self) -> int:
        """Number of variables."""
        return len(self.joint_names)

    @property
    def twists(self) -> np.ndarray:
        """Unit twists ``xi_i`` of the physical moving joints at home, base frame, ``(m, 6)``."""
        if "twists" not in self._cache:
            t = np.array([j.twist for j in self.joints], dtype=float).reshape(len(self.joints), 6)
            t.setflags(write=False)
            self._cache["twists"] = t
        return self._cache["twists"]

    @property
    def revolute(self) -> np.ndarray:
        """Boolean mask over physical joints: revolute or continuous, ``(m,)``."""
        return np.array([j.is_revolute for j in self.joints], dtype=bool)

    @property
    def variable_index(self) -> np.ndarray:
        """For each physical joint, the index of the variable that drives it, ``(m,)``."""
        return np.array([j.variable for j in self.joints], dtype=np.intp)

    @property
    def multipliers(self) -> np.ndarray:
        return np.array([j.multiplier for j in self.joints], dtype=float)

    @property
    def offsets(self) -> np.ndarray:
        return np.array([j.offset for j in self.joints], dtype=float)

    @property
    def lower(self) -> np.ndarray:
        """Lower position limits per variable, ``-inf`` where none, ``(n,)``."""
        return np.array([-np.inf if lim.lower is None else lim.lower for lim in self.limits], dtype=float)

    @property
    def upper(self) -> np.ndarray:
        """Upper position limits per variable, ``+inf`` where none, ``(n,)``."""
        return np.array([np.inf if lim.upper is None else lim.upper for lim in self.limits], dtype=float)

    def _engine(self):
        if "engine" not in self._cache:
            from .kinematics import Engine

            self._cache["engine"] = Engine(self.twists, self.revolute, self.home)
        return self._cache["engine"]

    # ------------------------------------------------------------------ configuration handling
    def check_q(self, q) -> np.ndarray:
        """Return ``q`` as a float array of shape ``(..., n)``, or raise ScrewError naming the expected joints."""
        try:
            a = np.asarray(q, dtype=np.float64)
        except (TypeError, ValueError):
            raise ScrewError(f"q must be numbers, one per joint: {', '.join(self.joint_names)}") from None
        if a.ndim == 0 or a.shape[-1] != self.n:
            got = 0 if a.ndim == 0 else a.shape[-1]
            names = ", ".join(self.joint_names) if self.joint_names else "(none)"
            raise ScrewError(f"expected {self.n} joint values ({names}), got {got}")
        if not np.all(np.isfinite(a)):
            raise ScrewError("joint values must be finite (no nan or inf)")
        return a

    def expand(self, q) -> np.ndarray:
        """Physical joint values ``theta_j = multiplier_j q[variable_j] + offset_j``: ``(..., n) -> (..., m)``."""
        a = self.check_q(q)
        return a[..., self.variable_index] * self.multipliers + self.offsets

    def zero(self) -> np.ndarray:
        """The home configuration, ``(n,)`` zeros."""
        return np.zeros(self.n)

    # ------------------------------------------------------------------ kinematics
    def fk(self, q) -> np.ndarray:
        """Forward kinematics ``g_st(q) = exp(xi_1 th_1) ... exp(xi_m th_m) g_st(0)`` (MLS eq. 3.3).

        Args:
            q: ``(..., n)`` variables.

        Returns:
            ``(..., 4, 4)`` poses of the tip in the base frame.
        """
        return self._engine().fk(self.expand(q))

    def jacobian(self, q, frame: str = "spatial") -> np.ndarray:
        """Manipulator Jacobian, columns per variable (mimic twists summed with their multipliers).

        Args:
            q: ``(..., n)`` variables.
            frame: ``"spatial"`` (J^s, MLS eq. 3.54), ``"body"`` (J^b = Ad_g^-1 J^s, eq. 3.55) or
                ``"hybrid"`` (tool-origin velocity and angular velocity in base axes).

        Returns:
            ``(..., 6, n)``, rows ``(vx, vy, vz, wx, wy, wz)``.
        """
        if frame not in FRAMES:
            raise ScrewError(f"unknown frame {frame!r}: choose one of {', '.join(FRAMES)}")
        theta = self.expand(q)
        _, J = self._engine().fk_jacobian(theta, frame=frame)
        return self._to_variables(J)

    def fk_jacobian(self, q, frame: str = "spatial") -> tuple[np.ndarray, np.ndarray]:
        """``(fk(q), jacobian(q, frame))`` computed in one sweep over the joints."""
        if frame not in FRAMES:
            raise ScrewError(f"unknown frame {frame!r}: choose one of {', '.join(FRAMES)}")
        g, J = self._engine().fk_jacobian(self.expand(q), frame=frame)
        return g, self._to_variables(J)

    def resolved_rates(self, q, V, frame: str = "spatial", *, threshold: float = 1e-3, damping: float | None = None):
        """Joint velocities that give the twist ``V`` (in ``frame``) at ``q``: ``theta_dot = J^-1 V``, made safe.

        See :func:`screwcli.kinematics.resolved_rates` for when it is exact, least squares or damped.
        """
        from .kinematics import resolved_rates

        return resolved_rates(self.jacobian(q, frame), V, threshold=threshold, damping=damping)

    def fk_jacobian_twists(self, q, frame: str = "spatial") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(fk(q), jacobian(q, frame), joint_twists(q))`` from one sweep over the joints."""
        if frame not in FRAMES:
            raise ScrewError(f"unknown frame {frame!r}: choose one of {', '.join(FRAMES)}")
        from .kinematics import change_frame

        g, Js = self._engine().fk_jacobian(self.expand(q), frame="spatial")
        J = self._to_variables(change_frame(g, Js, frame))
        return g, J, np.swapaxes(Js, -1, -2)

    def joint_twists(self, q) -> np.ndarray:
        """Current twists of the physical joints in the base frame ``xi_i'`` (MLS eq. 3.54), ``(..., m, 6)``."""
        _, J = self._engine().fk_jacobian(self.expand(q), frame="spatial")
        return np.swapaxes(J, -1, -2)

    def link_poses(self, q) -> np.ndarray:
        """Poses of every link on the chain (``links``), base frame, ``(..., L, 4, 4)``."""
        return self._engine().link_poses(self.expand(q), self.link_homes, self.link_depths)

    def _to_variables(self, J: np.ndarray) -> np.ndarray:
        """Sum physical-joint columns into variable columns with their multipliers: ``(..., 6, m) -> (..., 6, n)``."""
        idx = self.variable_index
        m = len(self.joints)
        if m == self.n and np.array_equal(idx, np.arange(m)) and np.all(self.multipliers == 1.0):
            return J
        out = np.zeros(J.shape[:-1] + (self.n,))
        scaled = J * self.multipliers
        for j in range(m):  # a loop over joints, never over configurations
            out[..., idx[j]] += scaled[..., j]
        return out

    # ------------------------------------------------------------------ serialisation (model cache)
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
                 j.mimic]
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
                    name=j[0], kind=j[1], axis=tuple(float(x) for x in j[2]), point=tuple(float(x) for x in j[3]),
                    parent=j[4], child=j[5], variable=int(j[6]), multiplier=float(j[7]), offset=float(j[8]),
                    mimic=None if j[9] is None else str(j[9]),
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
