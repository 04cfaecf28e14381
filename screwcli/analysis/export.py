"""A chain in Modern Robotics' product of exponentials: ``Slist``, ``Blist`` and ``M`` (Lynch & Park, ch. 4).

Modern Robotics (MR) writes forward kinematics in space form, ``T(theta) = e^[S_1]theta_1 ... e^[S_n]theta_n M``
(MR eq. 4.14), and in body form, ``T(theta) = M e^[B_1]theta_1 ... e^[B_n]theta_n`` (eq. 4.16), with one screw
axis per variable. MR's screw axes are **angular first**, ``S = (omega, v)``: the reverse of screw's (and MLS's)
twist order ``(v, omega)``. Every array of this module is in MR's order and says so in its name; nothing else in
screw uses that order.

- ``M`` is the tool pose at ``q = 0``, which is ``g_st(0)`` unless a mimic joint has an offset (then ``M``
  includes the offset's motion, as MR's ``theta = 0`` means every variable at 0).
- ``Slist`` column ``i`` is the spatial Jacobian's column ``i`` at ``q = 0`` (MLS eq. 3.54) reordered to
  ``(omega, v)``; ``Blist`` column ``i`` the body Jacobian's (``B_i = Ad_{M^-1} S_i``, MR eq. 4.16).
- **Mimic joints fold** into their master's column: a variable that drives physical joints ``a, b, ...`` with
  multipliers ``k_a, k_b, ...`` has the column ``k_a S_a + k_b S_b + ...`` (not a unit screw axis when a
  multiplier is not 1). That is exact only when ``e^[S_a] k_a t e^[S_b] k_b t = e^[k_a S_a + k_b S_b] t``, i.e.
  when those joints are consecutive on the chain and their twists commute (they lie on one line: collinear
  revolute axes, a revolute and a prismatic along its axis, or translations). A chain where a variable drives
  joints that are interleaved with other variables' joints, or that lie on different lines, has no MR product
  of exponentials with one column per variable: :func:`modern_robotics` refuses it and names the joints.
- Continuous joints are one column and one variable, like revolute ones (MR has no cos/sin pairs either).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ScrewError

COMMUTE_TOL = 1e-9  # |[xi_a, xi_b]| at most this (times the twists' sizes) counts as commuting


@dataclass(frozen=True, eq=False)
class ModernRobotics:
    """A chain in MR's notation. Arrays are read-only; screw axes are MR's ``(omega, v)``.

    Attributes:
        robot, base, tip: the chain.
        joints: the ``n`` variables, base to tip (MR's ``thetalist`` order); ``kinds`` their types.
        Slist: ``(6, n)`` screw axes in the space frame at ``q = 0``, one column per variable, rows
            ``(wx, wy, wz, vx, vy, vz)``.
        Blist: ``(6, n)`` the same in the tool frame at ``q = 0``.
        M: ``(4, 4)`` the tool pose at ``q = 0``.
        lower, upper: ``(n,)`` position limits, ``-inf``/``inf`` where none (continuous joints).
        velocity, effort: ``(n,)`` the URDF's velocity and effort limits, ``inf`` where none.
    """

    robot: str
    base: str
    tip: str
    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    Slist: np.ndarray
    Blist: np.ndarray
    M: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray

    @property
    def n(self) -> int:
        return len(self.joints)


def _bracket(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Lie bracket of two twists ``(v, omega)``: ``(w_a x v_b - w_b x v_a, w_a x w_b)`` (MLS sec. 2.4)."""
    return np.concatenate([np.cross(a[3:], b[:3]) - np.cross(b[3:], a[:3]), np.cross(a[3:], b[3:])])


def check_foldable(chain) -> None:
    """Raise ScrewError unless every variable's physical joints can share one MR screw axis (module docstring)."""
    runs: list[list[int]] = []  # consecutive physical joints driven by one variable
    for j, v in enumerate(chain.variable_index.tolist()):
        if runs and chain.joints[runs[-1][0]].variable == v:
            runs[-1].append(j)
            continue
        for run in runs:
            if chain.joints[run[0]].variable == v:
                first, other, this = chain.joints[run[0]], chain.joints[j - 1], chain.joints[j]
                raise ScrewError(
                    f"joints {first.name!r} and {this.name!r} both follow variable {chain.joint_names[v]!r} "
                    f"(mimic) but {other.name!r} of another variable lies between them, so Modern Robotics' "
                    f"product of exponentials (one screw axis per variable) cannot represent the chain "
                    f"{chain.base} -> {chain.tip}; export a chain that ends before {this.name!r} "
                    f"(tip {this.parent!r})", param="tip")
        runs.append([j])
    twists = chain.twists
    for run in runs:
        for i, a in enumerate(run):
            for b in run[i + 1:]:
                xa, xb = twists[a], twists[b]
                size = max(1.0, float(np.linalg.norm(xa) * np.linalg.norm(xb)))
                if np.linalg.norm(_bracket(xa, xb)) > COMMUTE_TOL * size:
                    ja, jb = chain.joints[a], chain.joints[b]
                    raise ScrewError(
                        f"joints {ja.name!r} and {jb.name!r} both follow variable "
                        f"{chain.joint_names[ja.variable]!r} (mimic) but their axes are not one line, so their "
                        f"motions do not combine into one screw and Modern Robotics' product of exponentials (one "
                        f"screw axis per variable) cannot represent the chain {chain.base} -> {chain.tip}; export "
                        f"a chain that ends before {jb.name!r} (tip {jb.parent!r})", param="tip")


def _mr_order(J: np.ndarray) -> np.ndarray:
    """Rows ``(v, omega)`` -> MR's ``(omega, v)``: ``(..., 6, n) -> (..., 6, n)``."""
    return np.concatenate([J[..., 3:, :], J[..., :3, :]], axis=-2)


def _limits(chain, field: str, missing: float) -> np.ndarray:
    return np.array([missing if getattr(lim, field) is None else getattr(lim, field) for lim in chain.limits],
                    dtype=float).reshape(chain.n)


def modern_robotics(chain) -> ModernRobotics:
    """The chain's ``Slist``, ``Blist`` and ``M`` for Modern Robotics' ``FKinSpace``, ``FKinBody``, ``JacobianSpace``...

    ``FKinSpace(M, Slist, q)`` and ``FKinBody(M, Blist, q)`` equal ``chain.fk(q)``; ``JacobianSpace(Slist, q)``
    and ``JacobianBody(Blist, q)`` equal ``chain.jacobian(q, "spatial")`` and ``chain.jacobian(q, "body")`` with
    their rows reordered to ``(omega, v)``.

    Args:
        chain: a :class:`~screwcli.Chain`.

    Returns:
        ModernRobotics.

    Raises:
        ScrewError: when a mimic joint cannot fold into its master's column (see the module docstring).
    """
    check_foldable(chain)
    q0 = chain.zero()
    M, Js = chain.fk_jacobian(q0, "spatial")
    Jb = chain.jacobian(q0, "body")
    arrays = {
        "Slist": _mr_order(np.asarray(Js, dtype=float)).reshape(6, chain.n),
        "Blist": _mr_order(np.asarray(Jb, dtype=float)).reshape(6, chain.n),
        "M": np.array(M, dtype=float),
        "lower": _limits(chain, "lower", -np.inf),
        "upper": _limits(chain, "upper", np.inf),
        "velocity": _limits(chain, "velocity", np.inf),
        "effort": _limits(chain, "effort", np.inf),
    }
    for a in arrays.values():
        a += 0.0  # -0.0 -> 0.0, so printed arrays carry no stray signs
        a.setflags(write=False)
    return ModernRobotics(chain.robot, chain.base, chain.tip, tuple(chain.joint_names), tuple(chain.variable_kinds),
                          **arrays)
