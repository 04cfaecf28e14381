"""Batched product-of-exponentials kinematics: forward kinematics, manipulator Jacobians, link poses.

Conventions (docs/conventions.md): twists ``xi = (v, omega)`` in the base frame at home, numbered from the
base; ``theta`` holds one value per physical joint, ``(..., m)``; Jacobians are ``(..., 6, m)`` with rows
``(vx, vy, vz, wx, wy, wz)``.

Two evaluations of the same product live here. :func:`reference_fk_jacobian` is MLS written out: a loop over the
joints that multiplies ``exp(xi_i theta_i)`` (eq. 3.3) and collects ``Ad_{g_(i-1)} xi_i`` (eq. 3.54), for a reader
to check the engine against (the tests do). :class:`Engine` is the fast one, and this is how it works.

For each joint take the frame ``T_i`` at home whose z-axis is the joint's axis (``omega_i``, or ``v_i`` for a
prismatic joint) and whose origin is the joint's point ``q_i``. Then ``exp(hat(xi_i) theta) = T_i Z(theta) T_i^-1``
with ``Z`` a rotation about, or a translation along, z (the twist is ``Ad_{T_i}`` of the unit z-twist, MLS
Lemma 2.13). The product of exponentials (MLS eq. 3.3) becomes

    g_st(theta) = T_1 Z(theta_1) M_1 Z(theta_2) M_2 ... Z(theta_m) M_m,
    M_i = T_i^-1 T_{i+1},  M_m = T_m^-1 g_st(0),

and the partial product before ``Z(theta_i)`` is ``exp(xi_1 theta_1) ... exp(xi_{i-1} theta_{i-1}) T_i``,
the joint's frame now: its z column is the current axis ``omega_i'`` and its origin the current point ``q_i'``,
so the i-th spatial Jacobian column ``xi_i' = Ad_(e^(xi_1 th_1)...e^(xi_(i-1) th_(i-1))) xi_i`` (MLS eq. 3.54)
is ``(-omega_i' x q_i', omega_i')`` (``(omega_i', 0)`` for a prismatic joint) at no extra cost. Right
multiplication by ``Z`` mixes two columns; by ``M_i`` it is one small matrix product for the whole batch.

Arrays inside the sweep are laid out ``(column, row, config)`` so each step is a handful of numpy calls over
contiguous memory; the batch is processed in chunks of :data:`~screwcli.constants.CHUNK` configurations so
memory stays bounded whatever its size. Everything an engine holds is computed when it is made and never
written again, so one engine may serve many threads at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._array import as_array, read_only
from .._parallel import for_chunks
from ..constants import CHUNK, FRAMES
from ..errors import ScrewError
from ..lie import se3


class Kinematics(NamedTuple):
    """What one sweep over the joints gives; a field is ``None`` when it was not asked for.

    Attributes:
        pose: ``(..., 4, 4)`` the tool pose ``g_st(theta)`` (always: every sweep computes it).
        jacobian: ``(..., 6, k)`` the manipulator Jacobian in ``frame`` (``k = m`` physical joints from an
            :class:`Engine`, the ``n`` variables from :meth:`screwcli.Chain.evaluate`).
        frame: ``"spatial"``, ``"body"`` or ``"hybrid"`` when a Jacobian was asked for.
        twists: ``(..., m, 6)`` the joints' current twists ``xi_i'`` in the base frame (MLS eq. 3.54).
        axes: ``(..., m, 3)`` the joints' current axis directions ``omega_i'`` (``v_i'`` for a prismatic joint).
        points: ``(..., m, 3)`` a point ``q_i'`` on each current axis: where the joint's point ``q_i`` has moved.
        links: ``(..., L, 4, 4)`` the poses of the links the engine was given.

    Arrays may be views whose batch axes are last in memory (a transposing copy would cost more than the sweep).
    """

    pose: np.ndarray
    jacobian: np.ndarray | None = None
    frame: str | None = None
    twists: np.ndarray | None = None
    axes: np.ndarray | None = None
    points: np.ndarray | None = None
    links: np.ndarray | None = None


def asked(field: np.ndarray | None) -> np.ndarray:
    """A field of :class:`Kinematics` that was asked for, so never None (for the type checker)."""
    assert field is not None, "a Kinematics field that was asked for is None"
    return field


def check_frame(frame: str) -> str:
    """Return ``frame`` if it is one of :data:`~screwcli.constants.FRAMES`, else raise ScrewError naming them."""
    if frame not in FRAMES:
        raise ScrewError(f"unknown frame {frame!r}: choose one of {', '.join(FRAMES)}", param="frame")
    return frame


# ---------------------------------------------------------------------------------------------- the reference
def reference_fk_jacobian(twists, home, theta) -> tuple[np.ndarray, np.ndarray]:
    """``(g_st(theta), J^s(theta))`` as MLS writes them, one joint at a time: the engine's plain counterpart.

    ``g_st(theta) = e^(xi_1 th_1) ... e^(xi_m th_m) g_st(0)`` (MLS eq. 3.3) and column ``i`` of the spatial
    Jacobian is ``Ad_(e^(xi_1 th_1) ... e^(xi_(i-1) th_(i-1))) xi_i`` (eq. 3.54). Slow (a handful of numpy calls
    per joint on 4x4 and 6x6 matrices) and obviously right; :class:`Engine` must agree with it.

    Args:
        twists: ``(m, 6)`` unit twists at home.
        home: ``(4, 4)`` ``g_st(0)``.
        theta: ``(..., m)`` joint values.

    Returns:
        ``(..., 4, 4)`` and ``(..., 6, m)``.

    Example:
        >>> g, J = reference_fk_jacobian([[0, 0, 0, 0, 0, 1]], np.eye(4), [np.pi / 2])
        >>> np.round(g[:2, :2], 12) + 0.0
        array([[ 0., -1.],
               [ 1.,  0.]])
        >>> J[:, 0]
        array([0., 0., 0., 0., 0., 1.])
    """
    twists = np.asarray(twists, dtype=np.float64).reshape(-1, 6)
    theta = np.asarray(theta, dtype=np.float64)
    g = np.broadcast_to(np.eye(4), theta.shape[:-1] + (4, 4))
    columns = []
    for i, xi in enumerate(twists):
        columns.append(se3.adjoint(g) @ xi)  # MLS eq. 3.54
        g = g @ se3.exp(xi, theta[..., i])  # MLS eq. 3.3
    J = np.stack(columns, axis=-1) if columns else np.zeros(theta.shape[:-1] + (6, 0))
    return g @ np.asarray(home, dtype=np.float64), J


# ---------------------------------------------------------------------------------------------- the engine
def _frame_with_z(z: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is the unit vector ``z``, ``(3,) -> (3, 3)``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


class Engine:
    """The product of exponentials of one chain, prepared once; :meth:`evaluate` sweeps a batch through it.

    Args:
        axes: ``(m, 3)`` unit joint axes at home, base frame: ``omega`` (revolute) or ``v`` (prismatic).
        points: ``(m, 3)`` a point on each axis at home (the joint's origin).
        revolute: ``(m,)`` True for revolute joints, False for prismatic.
        home: ``(4, 4)`` the tool pose at home, ``g_st(0)``.
        link_homes: ``(L, 4, 4)`` poses at home of links whose poses :meth:`evaluate` may be asked for, and
        link_depths: ``(L,)`` how many moving joints precede each of them.

    Every array the engine holds is read-only, so it is safe to share between threads.
    """

    def __init__(self, axes, points, revolute, home, link_homes=None, link_depths=None):
        axes = as_array(axes, (3,), "axes").reshape(-1, 3)
        self.m = m = len(axes)
        points = as_array(points, (3,), "points").reshape(m, 3)
        self.revolute = read_only(np.asarray(revolute, dtype=bool).reshape(m))
        self.home = read_only(as_array(home, (4, 4), "home"))
        frames = np.zeros((m, 4, 4))
        frames[:, 3, 3] = 1.0
        for i in range(m):
            frames[i, :3, :3] = _frame_with_z(axes[i])
            frames[i, :3, 3] = points[i]
        frames_inv = se3.inverse(frames, check=False)
        # M_i as used in the (column, row, config) layout: new[j] = sum_k M[k, j] old[k]  ->  M^T @ old.
        steps = [frames_inv[i] @ frames[i + 1] for i in range(m - 1)] + ([frames_inv[-1] @ self.home] if m else [])
        self._rev_index = read_only(np.flatnonzero(self.revolute))
        self._pri_index = read_only(np.flatnonzero(~self.revolute))
        self._start = read_only(np.ascontiguousarray((frames[0] if m else self.home)[:3, :].T))  # (4 cols, 3 rows)
        self._steps_t = tuple(read_only(np.ascontiguousarray(M.T)) for M in steps)
        # Link l at depth k >= 1: pose = (partial product after Z_k) T_k^-1 g_l(0); at depth 0 it does not move.
        homes = np.zeros((0, 4, 4)) if link_homes is None else as_array(link_homes, (4, 4), "link_homes")
        self.link_homes = read_only(homes.reshape(-1, 4, 4))
        depths = np.zeros(len(self.link_homes), dtype=np.intp) if link_depths is None else link_depths
        self.link_depths = read_only(np.asarray(depths, dtype=np.intp).reshape(len(self.link_homes)))
        after: dict[int, list] = {}
        for li, k in enumerate(self.link_depths):
            if k > 0:
                rel = read_only(np.ascontiguousarray((frames_inv[k - 1] @ self.link_homes[li]).T))
                after.setdefault(int(k), []).append((li, rel))
        self._links_after = {k: tuple(v) for k, v in after.items()}

    def evaluate(self, theta, jacobian: str | None = None, *, twists: bool = False, lines: bool = False,
                 links: bool = False) -> Kinematics:
        """One sweep over the joints for a batch of joint values, returning what was asked for.

        Args:
            theta: ``(..., m)`` joint values (not checked: :meth:`screwcli.Chain.evaluate` checks them).
            jacobian: a frame (``"spatial"``: MLS eq. 3.54; ``"body"``: ``J^b = Ad_{g_st}^-1 J^s``, eq. 3.55;
                ``"hybrid"``: linear rows the velocity of the tool origin ``v^s + omega^s x p``, angular rows
                ``omega^s``, both in base axes), or None for no Jacobian.
            twists: also the joints' current twists ``xi_i'``.
            lines: also the joints' current axes and points.
            links: also the poses of the engine's links.

        Returns:
            Kinematics, with batch axes ``theta.shape[:-1]``.
        """
        if jacobian is not None:
            check_frame(jacobian)
        theta = np.asarray(theta, dtype=np.float64)
        batch = theta.shape[:-1]
        m = self.m
        N = int(np.prod(batch, dtype=np.int64))
        th = theta.reshape(N, m)
        # Results are filled batch-last, (row, column, config), and returned as batch-first views: a transposing
        # copy would cost more than the whole product of exponentials.
        g = np.empty((4, 4, N))
        g[3, :3] = 0.0
        g[3, 3] = 1.0
        J = np.empty((6, m, N)) if jacobian is not None else None
        Tw = np.empty((6, m, N)) if twists else None
        A = np.empty((3, m, N)) if lines else None
        Pt = np.empty((3, m, N)) if lines else None
        P = None
        if links:
            P = np.empty((N, len(self.link_homes), 4, 4))
            P[:] = self.link_homes  # depth-0 links do not move; the others are overwritten below
        spatial_into = J if J is not None else Tw  # where the spatial columns are built

        def sweep(s: int, e: int) -> None:
            C = e - s
            t = np.ascontiguousarray(th[s:e].T)  # (m, C): numpy's trigonometry is slower on strided input
            cos, sin = np.cos(t), np.sin(t)
            F = np.empty((4, 3, C))
            F[:] = self._start[:, :, None]
            Jc = spatial_into[:, :, s:e] if spatial_into is not None else None  # None unless J or Tw is asked for
            # the current axes go straight into the angular rows when no one asked for them separately
            axes = A[:, :, s:e] if A is not None else (Jc[3:] if Jc is not None else None)
            points = Pt[:, :, s:e] if Pt is not None else (np.empty((3, m, C)) if Jc is not None else None)
            tmp = np.empty((2, 3, C))
            for i in range(m):
                if axes is not None and points is not None:  # the joint's frame: z omega_i' (v_i'), origin q_i'
                    axes[:, i] = F[2]
                    points[:, i] = F[3]
                if self.revolute[i]:
                    # F <- F Rz(theta): columns x, y become c x + s y, c y - s x
                    np.multiply(F[1::-1], sin[i], out=tmp)
                    F[:2] *= cos[i]
                    F[0] += tmp[0]
                    F[1] -= tmp[1]
                else:
                    F[3] += t[i] * F[2]
                if P is not None and (i + 1) in self._links_after:
                    for li, rel in self._links_after[i + 1]:
                        P[s:e, li, :3, :] = (rel @ F.reshape(4, 3 * C)).reshape(4, 3, C).transpose(2, 1, 0)
                F = (self._steps_t[i] @ F.reshape(4, 3 * C)).reshape(4, 3, C)
            if Jc is not None and points is not None:  # points is set whenever Jc is
                if A is not None:
                    Jc[3:] = axes
                rev = self._rev_index
                if len(rev) == m:
                    _cross_into(points, Jc[3:], Jc[:3])  # v = -omega x q = q x omega
                else:
                    v = np.empty((3, len(rev), C))
                    _cross_into(points[:, rev], Jc[3:, rev], v)
                    Jc[:3, rev] = v
                    Jc[:3, self._pri_index] = Jc[3:, self._pri_index]
                    Jc[3:, self._pri_index] = 0.0
                if Tw is not None and J is not None:
                    Tw[:, :, s:e] = Jc
                if J is not None and jacobian is not None:  # (both or neither)
                    _reframe(F, Jc, jacobian)
            g[:3, :, s:e] = F.transpose(1, 0, 2)

        for_chunks(sweep, N, CHUNK)
        if m == 0:
            g[:] = self.home[:, :, None]

        def batch_first(x):  # (a, b, N) -> (*batch, a, b) as a view
            return np.moveaxis(x.reshape(x.shape[:2] + batch), (0, 1), (-2, -1))

        return Kinematics(
            pose=batch_first(g),
            jacobian=None if J is None else batch_first(J),
            frame=jacobian,
            twists=None if Tw is None else np.swapaxes(batch_first(Tw), -1, -2),
            axes=None if A is None else np.swapaxes(batch_first(A), -1, -2),
            points=None if Pt is None else np.swapaxes(batch_first(Pt), -1, -2),
            links=None if P is None else P.reshape(batch + P.shape[1:]),
        )

    def pose_hybrid(self, t, J) -> tuple[np.ndarray, np.ndarray]:
        """The tool pose and the hybrid Jacobian in one sweep, batch-last, for the numeric IK's inner loop.

        ``t`` ``(m, C)`` joint values (contiguous, not checked, one chunk, no threads); fills ``J`` ``(r, m, C)``
        with the hybrid Jacobian (``r = 6``) or its linear rows (``r = 3``) and returns ``(R^T (3, 3, C), p (3,
        C))``. The joints' frames are kept, one after another, in one array, so that the current axes and points
        are its columns 2 and 3 without copies; the linear rows are ``(q_i' - p) x omega_i'``, the velocity of
        the tool origin (``omega_i'`` for a prismatic joint, whose angular rows are 0).
        """
        m, C = t.shape
        H = np.empty((m + 1, 4, 3, C))
        H[0] = self._start[:, :, None]
        if m:
            cos = np.cos(t)
            ss = np.empty((2, m, C))  # (sin, -sin): F Rz(theta) is c (x, y) + (s y, -s x)
            np.sin(t, out=ss[0])
            np.negative(ss[0], out=ss[1])
        for i in range(m):
            F = H[i]
            if self.revolute[i]:
                tmp = F[1::-1] * ss[:, i, None]
                F[:2] *= cos[i]
                F[:2] += tmp
            else:
                F[3] += t[i] * F[2]
            np.matmul(self._steps_t[i], F.reshape(4, 3 * C), out=H[i + 1].reshape(4, 3 * C))
        A = H[:m, 2]  # (m, 3, C): the current axes
        if J.shape[0] == 6:
            J[3:] = A.transpose(1, 0, 2)
        D = H[:m, 3] - H[m, 3]  # q_i' - p
        np.subtract(D[:, 1] * A[:, 2], D[:, 2] * A[:, 1], out=J[0])
        np.subtract(D[:, 2] * A[:, 0], D[:, 0] * A[:, 2], out=J[1])
        np.subtract(D[:, 0] * A[:, 1], D[:, 1] * A[:, 0], out=J[2])
        pri = self._pri_index
        if pri.size:
            J[:3, pri] = A[pri].transpose(1, 0, 2)
            if J.shape[0] == 6:
                J[3:, pri] = 0.0
        return H[m, :3], H[m, 3]

    # ------------------------------------------------------------------ conveniences over evaluate
    def fk(self, theta) -> np.ndarray:
        """``g_st(theta)``, ``(..., m) -> (..., 4, 4)`` (MLS eq. 3.3)."""
        return self.evaluate(theta).pose

    def fk_jacobian(self, theta, frame: str = "spatial") -> tuple[np.ndarray, np.ndarray]:
        """``(g_st(theta), J(theta))`` with J ``(..., 6, m)`` in the given frame."""
        r = self.evaluate(theta, frame)
        return r.pose, asked(r.jacobian)

    def link_poses(self, theta) -> np.ndarray:
        """Poses ``exp(xi_1 th_1) ... exp(xi_k th_k) g_l(0)`` of the engine's links: ``(..., L, 4, 4)``."""
        return asked(self.evaluate(theta, links=True).links)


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
    check_frame(frame)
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
