"""What a drawing of a chain shows, as numbers: the skeleton, the joint axes, the frames and an ellipsoid.

:func:`scene` evaluates a chain at ``k`` configurations and returns, in base coordinates and metres, the
points a picture of it joins (the origin of every link on the chain, base to tip: the joint frames, fixed
ones included), each moving joint's axis (its current direction and a point on it, MLS eq. 3.54), the tool
pose, and optionally the velocity manipulability ellipsoid at the tool. A renderer
(:mod:`screwcli.cli.render.picture`) only draws these numbers.

The velocity manipulability ellipsoid (Yoshikawa) is ``{J_r qdot : |qdot| <= 1}``, ``J_r`` the linear
(``v``, metres per radian) or angular (``omega``, radians per radian) rows of the hybrid Jacobian (tool-origin
velocity, base axes): with ``J_r = U diag(sigma) V^T``, its semi-axes are ``sigma_i U_i``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ScrewError

ELLIPSOIDS = ("linear", "angular")
_ROWS = {"linear": slice(0, 3), "angular": slice(3, 6)}


@dataclass(frozen=True, eq=False)
class Ellipsoid:
    """A velocity manipulability ellipsoid at the tool, of one configuration.

    Attributes:
        kind: ``"linear"`` (m/s per rad/s of joint speed) or ``"angular"`` (rad/s per rad/s).
        center: ``(3,)`` the tool origin.
        axes: ``(3, 3)`` unit semi-axis directions, one per column, longest first.
        radii: ``(3,)`` the semi-axis lengths ``sigma_i`` (0 for a direction the tool cannot move in).
    """

    kind: str
    center: np.ndarray
    axes: np.ndarray
    radii: np.ndarray


@dataclass(frozen=True, eq=False)
class Scene:
    """A chain at ``k`` configurations, in base coordinates (metres).

    Attributes:
        robot, base, tip: the chain.
        q: ``(k, n)`` the configurations (radians, metres); ``variables``, ``variable_kinds``: their names, types.
        links: the ``L`` links on the chain, base to tip; ``points`` ``(k, L, 3)`` their origins.
        joints: the ``m`` moving joints, base to tip; ``kinds`` their types.
        joint_points: ``(k, m, 3)`` each joint's origin now: its child link's origin, a point on its axis (for a
            prismatic joint, moved along the axis by the joint's own value).
        joint_axes: ``(k, m, 3)`` each joint's unit axis (``omega``, or ``v`` for a prismatic joint).
        tool: ``(k, 4, 4)`` ``g_st(q)``.
        ellipsoid: at the last configuration, or None.
    """

    robot: str
    base: str
    tip: str
    q: np.ndarray
    variables: tuple[str, ...]
    variable_kinds: tuple[str, ...]
    links: tuple[str, ...]
    points: np.ndarray
    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    joint_points: np.ndarray
    joint_axes: np.ndarray
    tool: np.ndarray
    ellipsoid: Ellipsoid | None = None

    @property
    def reach(self) -> float:
        """A length for the picture's scale: the longest distance from the base origin to a point (1 m if 0)."""
        r = float(np.max(np.linalg.norm(self.points, axis=-1), initial=0.0))
        return r if r > 0 else 1.0


def ellipsoid(chain, q, kind: str = "linear") -> Ellipsoid:
    """The velocity manipulability ellipsoid at the tool of ``chain`` at one configuration ``q`` ``(n,)``."""
    if kind not in ELLIPSOIDS:
        raise ScrewError(f"unknown ellipsoid {kind!r}: choose linear or angular", param="ellipsoid")
    q = chain.check_q(q)
    if q.ndim != 1:
        raise ScrewError("an ellipsoid is of one configuration: q must have shape (n,)", param="q")
    g, H = chain.fk_jacobian(q, "hybrid")
    Jr = np.asarray(H, dtype=float)[_ROWS[kind]]
    if chain.n == 0:
        return Ellipsoid(kind, g[:3, 3].copy(), np.eye(3), np.zeros(3))
    U, s, _ = np.linalg.svd(Jr)  # U: (3, 3), s: min(3, n) values, longest first
    radii = np.zeros(3)
    radii[: len(s)] = s
    return Ellipsoid(kind, np.array(g[:3, 3]), U, radii)


def scene(chain, q, ellipsoid_kind: str | None = None) -> Scene:
    """The numbers a drawing of ``chain`` at ``q`` shows (module docstring).

    Args:
        chain: a :class:`~screwcli.Chain`.
        q: ``(n,)`` one configuration, or ``(k, n)`` a sequence of them.
        ellipsoid_kind: ``"linear"``, ``"angular"`` or None: the ellipsoid at the last configuration.

    Returns:
        Scene, every array with a leading axis of ``k`` (1 for one configuration).
    """
    if ellipsoid_kind is not None and ellipsoid_kind not in ELLIPSOIDS:
        raise ScrewError(f"unknown ellipsoid {ellipsoid_kind!r}: choose linear or angular", param="ellipsoid")
    Q = np.atleast_2d(chain.check_q(q))
    if Q.ndim != 2 or len(Q) == 0:
        raise ScrewError("q must be one configuration (n,) or a sequence of them (k, n)", param="q")
    r = chain.evaluate(Q, lines=True, links=True)  # one sweep: tool, axis lines, link poses
    m = len(chain.joints)
    index = {link: i for i, link in enumerate(chain.links)}
    child = [index[j.child] for j in chain.joints]
    links = np.asarray(r.links)
    ell = ellipsoid(chain, Q[-1], ellipsoid_kind) if ellipsoid_kind else None
    return Scene(
        robot=chain.robot, base=chain.base, tip=chain.tip, q=Q, variables=tuple(chain.joint_names),
        variable_kinds=tuple(chain.variable_kinds), links=tuple(chain.links),
        points=links[..., :3, 3].copy(), joints=tuple(j.name for j in chain.joints),
        kinds=tuple(j.kind for j in chain.joints), joint_points=links[:, child][..., :3, 3].reshape(len(Q), m, 3),
        joint_axes=np.array(r.axes).reshape(len(Q), m, 3), tool=np.array(r.pose),
        ellipsoid=ell,
    )
