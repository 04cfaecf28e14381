"""Batched product-of-exponentials kinematics: forward kinematics and manipulator Jacobians.

Conventions (../shared/CONVENTIONS.md): twists ``xi = (v, omega)`` in the base frame at home, numbered from
the base; ``theta`` holds one value per physical joint, ``(..., m)``; Jacobians are ``(..., 6, m)`` with rows
``(vx, vy, vz, wx, wy, wz)``.

How the product of exponentials is evaluated. For each joint pick a frame ``T_i`` at home whose z-axis is
the joint axis (through the point ``q_i`` on it for a revolute joint). Then ``exp(hat(xi_i) theta) =
T_i Z(theta) T_i^-1`` with ``Z`` a rotation about, or a translation along, z (the twist is ``Ad_{T_i}`` of the
unit z-twist, MLS Lemma 2.13). The product of exponentials (MLS eq. 3.3) becomes

    g_st(theta) = T_1 Z(theta_1) M_1 Z(theta_2) M_2 ... Z(theta_m) M_m,
    M_i = T_i^-1 T_{i+1},  M_m = T_m^-1 g_st(0),

and the partial product before ``Z(theta_i)`` is ``exp(xi_1 theta_1) ... exp(xi_{i-1} theta_{i-1}) T_i``,
the joint's frame now: its z column is ``omega_i'`` and its origin a point ``q_i'`` on the moved axis, so
the i-th spatial Jacobian column ``xi_i' = Ad_(e^(xi_1 th_1)...e^(xi_(i-1) th_(i-1))) xi_i`` (MLS eq. 3.54)
is ``(-omega_i' x q_i', omega_i')`` (``(omega_i', 0)`` for a prismatic joint) at no extra cost. Right
multiplication by ``Z`` mixes two columns; by ``M_i`` it is one small matrix product for the whole batch.

Arrays inside the sweep are laid out ``(column, row, config)`` so each step is a handful of numpy calls over
contiguous memory; the batch is processed in chunks so memory stays bounded whatever its size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._array import as_array
from ._parallel import for_chunks
from .constants import CHUNK, FRAMES


def _frame_with_z(z: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is the unit vector ``z``, ``(3,) -> (3, 3)``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _affine_inverse(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


class Engine:
    """Precomputed product-of-exponentials data for one chain.

    Args:
        twists: ``(m, 6)`` unit twists at home (``|omega| = 1``, or ``omega = 0`` and ``|v| = 1``).
        revolute: ``(m,)`` True for revolute joints, False for prismatic.
        home: ``(4, 4)`` the tool pose at home, ``g_st(0)``.
    """

    def __init__(self, twists, revolute, home):
        twists = as_array(twists, (6,), "twists").reshape(-1, 6)
        self.m = len(twists)
        self.revolute = np.asarray(revolute, dtype=bool).reshape(self.m)
        self.home = as_array(home, (4, 4), "home")
        frames = []
        for xi, rev in zip(twists, self.revolute, strict=True):
            v, w = xi[:3], xi[3:]
            T = np.eye(4)
            if rev:
                T[:3, :3] = _frame_with_z(w)
                T[:3, 3] = np.cross(w, v)  # the point of the axis nearest the origin: v = -w x q
            else:
                T[:3, :3] = _frame_with_z(v)
            frames.append(T)
        self.frames = np.array(frames).reshape(self.m, 4, 4)
        self.frames_inv = np.array([_affine_inverse(T) for T in frames]).reshape(self.m, 4, 4)
        first = self.frames[0] if self.m else self.home
        # M_i as used in the (column, row, config) layout: new[j] = sum_k M[k, j] old[k]  ->  M^T @ old.
        steps = [self.frames_inv[i] @ self.frames[i + 1] for i in range(self.m - 1)]
        if self.m:
            steps.append(self.frames_inv[-1] @ self.home)
        self._rev_index = np.flatnonzero(self.revolute)
        self._pri_index = np.flatnonzero(~self.revolute)
        self._start = np.ascontiguousarray(first[:3, :].T)  # (4 columns, 3 rows)
        self._steps_t = [np.ascontiguousarray(M.T) for M in steps]

    # ------------------------------------------------------------------ public
    def fk(self, theta) -> np.ndarray:
        """``g_st(theta)``, ``(..., m) -> (..., 4, 4)`` (MLS eq. 3.3).

        Like every result of this class, the array may be a view with the batch axes last in memory.
        """
        return self._run(theta, jacobian=None)[0]

    def fk_jacobian(self, theta, frame: str = "spatial") -> tuple[np.ndarray, np.ndarray]:
        """``(g_st(theta), J(theta))`` with J ``(..., 6, m)`` in the given frame.

        ``spatial``: MLS eq. 3.54; ``body``: ``J^b = Ad_{g_st}^-1 J^s`` (eq. 3.55); ``hybrid``: linear rows give
        the velocity of the tool origin ``v^s + omega^s x p``, angular rows ``omega^s``, both in base axes.
        """
        g, J, _ = self._run(theta, jacobian=frame)
        return g, J

    def link_poses(self, theta, link_homes, link_depths) -> np.ndarray:
        """Poses ``exp(xi_1 th_1) ... exp(xi_k th_k) g_l(0)`` of links ``l`` at depths ``k``: ``(..., L, 4, 4)``."""
        link_homes = np.asarray(link_homes, dtype=float).reshape(-1, 4, 4)
        depths = np.asarray(link_depths, dtype=np.intp).reshape(len(link_homes))
        return self._run(theta, jacobian=None, links=(link_homes, depths))[2]

    # ------------------------------------------------------------------ the sweep
    def _run(self, theta, jacobian, links=None):
        theta = np.asarray(theta, dtype=np.float64)
        batch = theta.shape[:-1]
        N = int(np.prod(batch, dtype=np.int64))
        th = theta.reshape(N, self.m)
        # Results are filled batch-last, (row, column, config), and returned as batch-first views: a transposing
        # copy would cost more than the whole product of exponentials.
        g = np.empty((4, 4, N))
        g[3, :3] = 0.0
        g[3, 3] = 1.0
        J = np.empty((6, self.m, N)) if jacobian is not None else None
        P = None
        if links is not None:
            homes, depths = links
            P = np.empty((N, len(homes), 4, 4))
            P[:] = homes  # depth-0 links do not move; the others are overwritten below
            # pose = (partial product after Z_k) T_k^-1 g_l(0), for depth k >= 1
            rel: dict[int, list] = {}
            for li, k in enumerate(depths):
                if k > 0:
                    Nt = np.ascontiguousarray((self.frames_inv[k - 1] @ homes[li]).T)
                    rel.setdefault(int(k), []).append((li, Nt))
        def sweep(s: int, e: int) -> None:
            C = e - s
            t = np.ascontiguousarray(th[s:e].T)  # (m, C): numpy's trigonometry is slower on strided input
            cos, sin = np.cos(t), np.sin(t)
            F = np.empty((4, 3, C))
            F[:] = self._start[:, :, None]
            Jc = J[:, :, s:e] if J is not None else None
            points = np.empty((3, self.m, C)) if J is not None else None
            tmp = np.empty((2, 3, C))
            for i in range(self.m):
                if Jc is not None:  # the joint's frame now: z column = omega_i' (or v_i'), origin = q_i'
                    Jc[3:, i] = F[2]
                    points[:, i] = F[3]
                if self.revolute[i]:
                    # F <- F Rz(theta): columns x, y become c x + s y, c y - s x
                    np.multiply(F[1::-1], sin[i], out=tmp)
                    F[:2] *= cos[i]
                    F[0] += tmp[0]
                    F[1] -= tmp[1]
                else:
                    F[3] += t[i] * F[2]
                if P is not None and (i + 1) in rel:
                    for li, Nt in rel[i + 1]:
                        P[s:e, li, :3, :] = (Nt @ F.reshape(4, 3 * C)).reshape(4, 3, C).transpose(2, 1, 0)
                F = (self._steps_t[i] @ F.reshape(4, 3 * C)).reshape(4, 3, C)
            if Jc is not None:
                rev = self._rev_index
                if len(rev) == self.m:
                    _cross_into(points, Jc[3:], Jc[:3])  # v = -omega x q = q x omega
                else:
                    v = np.empty((3, len(rev), C))
                    _cross_into(points[:, rev], Jc[3:, rev], v)
                    Jc[:3, rev] = v
                    Jc[:3, self._pri_index] = Jc[3:, self._pri_index]
                    Jc[3:, self._pri_index] = 0.0
            g[:3, :, s:e] = F.transpose(1, 0, 2)
            if Jc is not None:
                _reframe(F, Jc, jacobian)

        for_chunks(sweep, N, CHUNK)
        if self.m == 0:
            g[:] = self.home[:, :, None]
        g = np.moveaxis(g.reshape((4, 4) + batch), (0, 1), (-2, -1))
        if J is not None:
            J = np.moveaxis(J.reshape((6, self.m) + batch), (0, 1), (-2, -1))
        if P is not None:
            P = P.reshape(batch + P.shape[1:])
        return g, J, P


def _cross_into(a, b, out):
    """``out = a x b`` over the first axis (length 3), broadcasting the rest."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


def _reframe(F, Jc, frame: str) -> None:
    """In place: spatial columns ``Jc`` (6, k, C) in ``frame``, for tool poses ``g = [R p]`` given by columns
    ``F`` (4, 3, C).

    ``hybrid``: ``v + omega x p`` (the velocity of the tool origin), ``omega``; ``body``: ``Ad_g^-1``, i.e.
    ``R^T (v + omega x p)``, ``R^T omega`` (MLS eq. 3.55).
    """
    if frame == "spatial":
        return
    tmp = np.empty(Jc[3:].shape)
    _cross_into(Jc[3:], F[3][:, None, :], tmp)
    Jc[:3] += tmp
    if frame == "body":
        moved = Jc.copy()
        for j in range(3):  # row j of R^T is column j of R, i.e. F[j]
            col = F[j][:, None, :]
            Jc[j] = col[0] * moved[0] + col[1] * moved[1] + col[2] * moved[2]
            Jc[3 + j] = col[0] * moved[3] + col[1] * moved[4] + col[2] * moved[5]


# ---------------------------------------------------------------------------------------------- resolved rates
RATE_METHODS = ("inverse", "least_squares", "damped")


@dataclass(frozen=True)
class Rates:
    """Joint velocities for a desired twist, and how they were found.

    Attributes:
        theta_dot: ``(..., n)`` joint velocities.
        method: ``(...)`` array of ``"inverse"`` (J square and invertible: exact), ``"least_squares"``
            (J not square: the minimum-norm least-squares solution, exact when J has full row rank) or
            ``"damped"`` (near a singularity: damped least squares, which trades exactness for bounded rates).
        inverse_condition: ``(...)`` ``sigma_min / sigma_max`` of J, which chose the method.
        residual: ``(...)`` ``|J theta_dot - V|``.
    """

    theta_dot: np.ndarray
    method: np.ndarray
    inverse_condition: np.ndarray
    residual: np.ndarray


def resolved_rates(J, V, *, threshold: float = 1e-3, damping: float | None = None) -> Rates:
    """The resolved-rate step ``theta_dot = J^-1 V`` (MLS section 3.4, "manipulator Jacobian ... without
    calculating the inverse kinematics"), made safe for every Jacobian.

    Where ``J`` is square and ``sigma_min / sigma_max >= threshold`` this is the exact inverse; where ``J`` is
    not square it is the pseudo-inverse (minimum norm, least squares); where ``sigma_min / sigma_max <
    threshold`` it is damped least squares ``J^T (J J^T + lambda^2 I)^-1 V`` with ``lambda = damping``
    (default ``threshold * sigma_max``), so the rates stay bounded at a singularity.

    Args:
        J: ``(..., 6, n)`` a Jacobian (any frame; ``V`` must be in the same one).
        V: ``(..., 6)`` the desired twist ``(v, omega)``.
        threshold: the inverse condition number below which the step is damped.
        damping: ``lambda`` in metres-and-radians units; default ``threshold * sigma_max``.

    Returns:
        Rates.
    """
    from .errors import ScrewError

    J = np.asarray(J, dtype=np.float64)
    if J.ndim < 2 or J.shape[-2] != 6:
        raise ScrewError(f"J must have shape (..., 6, n), got {J.shape}")
    V = as_array(V, (6,), "V")
    J = as_array(J, J.shape[-2:], "J")
    if not (threshold >= 0 and np.isfinite(threshold)):
        raise ScrewError("threshold must be a finite number >= 0")
    if damping is not None and not (damping >= 0 and np.isfinite(damping)):
        raise ScrewError("damping must be a finite number >= 0")
    n = J.shape[-1]
    batch = np.broadcast_shapes(J.shape[:-2], V.shape[:-1])
    J = np.broadcast_to(J, batch + (6, n))
    V = np.broadcast_to(V, batch + (6,))
    if n == 0:
        zero = np.zeros(batch)
        return Rates(np.zeros(batch + (0,)), np.full(batch, "least_squares"), zero, np.linalg.norm(V, axis=-1))
    U, s, Vt = np.linalg.svd(J, full_matrices=False)  # J = U diag(s) Vt, s descending
    smax = s[..., 0]
    smin = s[..., -1]  # s has min(6, n) entries
    inv_cond = np.where(smax > 0, smin / np.where(smax > 0, smax, 1.0), 0.0)
    damped = inv_cond < threshold
    lam = np.where(damped, (threshold * smax) if damping is None else damping, 0.0)
    # pseudo-inverse with damping: s / (s^2 + lambda^2), and exact zeros where s is 0 and undamped
    denom = s**2 + lam[..., None] ** 2
    gain = np.where(denom > 0, s / np.where(denom > 0, denom, 1.0), 0.0)
    theta_dot = np.einsum("...ji,...j,...kj,...k->...i", Vt, gain, U, V)
    method = np.where(damped, "damped", "inverse" if n == 6 else "least_squares")
    residual = np.linalg.norm(np.einsum("...ij,...j->...i", J, theta_dot) - V, axis=-1)
    return Rates(theta_dot, np.asarray(method), inv_cond, residual)


# ---------------------------------------------------------------------------------------------- frame changes
def change_frame(g, Js, frame: str) -> np.ndarray:
    """A spatial Jacobian (or any stack of spatial twists as columns) in another frame.

    Args:
        g: ``(..., 4, 4)`` the tool pose ``g_st``.
        Js: ``(..., 6, k)`` spatial columns (MLS eq. 3.54).
        frame: ``"spatial"`` (returned as is), ``"body"`` (``Ad_g^-1 J^s``, MLS eq. 3.55) or ``"hybrid"``
            (linear rows ``v^s + omega^s x p``: the velocity of the tool origin, in base axes).

    Returns:
        ``(..., 6, k)``, computed batch-last like the engine (``np.cross`` on batch-first views is ten times
        slower) and returned as a batch-first view.
    """
    if frame not in FRAMES:
        from .errors import ScrewError

        raise ScrewError(f"unknown frame {frame!r}: choose one of {', '.join(FRAMES)}")
    Js = np.asarray(Js, dtype=np.float64)
    if frame == "spatial":
        return Js
    g = np.asarray(g, dtype=np.float64)
    batch = np.broadcast_shapes(g.shape[:-2], Js.shape[:-2])
    k = Js.shape[-1]
    N = int(np.prod(batch, dtype=np.int64))
    # the engine's layout: columns (row, column, config), pose as columns (column, row, config)
    out = np.array(np.moveaxis(np.broadcast_to(Js, batch + (6, k)).reshape(N, 6, k), 0, -1))  # (6, k, N)
    F = np.moveaxis(np.broadcast_to(g, batch + (4, 4)).reshape(N, 4, 4)[:, :3, :], 0, -1).transpose(1, 0, 2)
    _reframe(F, out, frame)
    return np.moveaxis(out, -1, 0).reshape(batch + (6, k))
