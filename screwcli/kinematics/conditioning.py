"""Rank and the manipulability measures of batches of Jacobians (MLS sec. 3.4.3-3.4.4).

:func:`conditioning` is the one source of the rank and of every measure (``sigma_min``, ``sigma_max``, the
inverse condition ``sigma_min / sigma_max`` and Yoshikawa's ``prod sigma``) on all rows, the linear rows or the
angular rows: :func:`rank` and :func:`manipulability` here, :func:`screwcli.analyze` and
:func:`screwcli.scan` all read them from it. It needs only the extreme singular values
(:mod:`screwcli.kinematics.extremes`), with LAPACK's SVD wherever the matrix is nearly rank deficient or the fast answer
cannot be certified. :func:`singular_values` gives the whole spectrum (LAPACK).

Shapes: Jacobians ``(..., 6, n)`` (any ``(..., r, n)`` for the rank and singular values), singular values
``(..., k)`` with ``k = min(r, n)``, measures ``(...)``.

The rank tolerance ``RTOL = 1e-9``: by default a singular value counts as zero when ``sigma <= 1e-9 * max(1,
sigma_max)``. numpy's ``max(6, n) * eps * sigma_max`` (about 1e-15) answers "is the matrix exactly rank deficient
in floating point"; a user asks "is this configuration singular", and at round angles (UR5 with ``wrist_2_joint
= 0``, an elbow at ``pi``) the computed smallest singular value is 1e-16 .. 1e-17 but can be 1e-12 after a few
more roundings (angles converted from degrees, read back from a file). 1e-9 leaves six orders of magnitude for
rounding while a configuration 1e-6 rad from a singularity is still called regular. It is relative because
Jacobian entries scale with the robot (metres), with ``max(1, .)`` so an all-zero Jacobian is not called full
rank. A user's ``tol`` is absolute.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._parallel import for_chunks
from ..constants import CHUNK
from ..errors import ScrewError
from .extremes import extreme_singular_values

RTOL = 1e-9  # rank: sigma <= RTOL * max(1, sigma_max) counts as zero
ROWS = {"all": slice(0, 6), "linear": slice(0, 3), "angular": slice(3, 6)}


# ---------------------------------------------------------------------------------------------- rank
def as_jacobian(J, name: str = "J") -> np.ndarray:
    try:
        a = np.asarray(J, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ScrewError(f"{name} must be numeric, got {type(J).__name__}: {e}") from None
    if a.ndim < 2:
        raise ScrewError(f"{name} must have shape (..., 6, n), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ScrewError(f"{name} contains nan or inf")
    return a


def singular_values(J) -> np.ndarray:
    """Singular values of a batch of Jacobians, in descending order.

    Args:
        J: ``(..., 6, n)`` (any ``(..., r, n)`` works).

    Returns:
        ``(..., k)``, ``k = min(6, n)``, descending; ``(..., 0)`` when ``n = 0``.
    """
    a = as_jacobian(J)
    if min(a.shape[-2:]) == 0:
        return np.zeros(a.shape[:-2] + (0,))
    return np.linalg.svd(a, compute_uv=False)


def default_tol(sigma) -> np.ndarray:
    """The default rank tolerance ``RTOL * max(1, sigma_max)`` for each matrix of a batch.

    Args:
        sigma: ``(..., k)`` singular values, descending.

    Returns:
        ``(...)`` absolute tolerances.
    """
    s = np.asarray(sigma, dtype=np.float64)
    smax = s[..., 0] if s.shape[-1] else np.zeros(s.shape[:-1])
    return RTOL * np.maximum(1.0, smax)


def check_tol(sigma: np.ndarray, tol) -> np.ndarray:
    """The absolute rank tolerance per matrix: ``tol`` checked (finite, ``>= 0``) and broadcast to the batch of
    ``sigma`` ``(..., k)``, or :func:`default_tol` when it is None."""
    if tol is None:
        return default_tol(sigma)
    try:
        t = np.asarray(tol, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScrewError(f"tol must be a number >= 0, got {tol!r}") from None
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ScrewError(f"tol must be a finite number >= 0, got {tol!r}")
    return np.broadcast_to(t, sigma.shape[:-1]).copy()


def rank(J, tol=None) -> np.ndarray:
    """Numerical rank: how many singular values exceed ``tol``.

    Args:
        J: ``(..., 6, n)``.
        tol: absolute tolerance (a number, or an array broadcasting to the batch); default
            ``RTOL * max(1, sigma_max)`` per matrix, ``RTOL = 1e-9`` (see the module docstring for why).

    Returns:
        ``(...)`` integers in ``[0, min(6, n)]``.
    """
    s = singular_values(J)
    t = check_tol(s, tol)
    return np.sum(s > t[..., None], axis=-1)



# ---------------------------------------------------------------------------------------------- manipulability
def inverse_condition(sigma_min, sigma_max) -> np.ndarray:
    """``sigma_min / sigma_max`` in ``[0, 1]``, 0 where ``sigma_max = 0`` (no motion at all), elementwise."""
    smin, smax = np.asarray(sigma_min, dtype=np.float64), np.asarray(sigma_max, dtype=np.float64)
    return np.where(smax > 0, smin / np.where(smax > 0, smax, 1.0), 0.0)


class Manipulability(NamedTuple):
    """The manipulability measures of MLS sec. 3.4.4, each ``(...)``."""

    sigma_min: np.ndarray
    inverse_condition: np.ndarray
    yoshikawa: np.ndarray


def manipulability(J, rows: str = "all") -> Manipulability:
    """Manipulability measures of a batch of Jacobians (MLS sec. 3.4.4).

    - ``sigma_min``: the smallest of the ``k = min(r, n)`` singular values, ``r`` the rows used;
    - ``inverse_condition``: ``sigma_min / sigma_max`` in ``[0, 1]`` (0 when ``sigma_max = 0``);
    - ``yoshikawa``: the product of the ``k`` singular values, which is ``sqrt(det(J J^T))`` when ``n >= r``,
      ``sqrt(det(J^T J))`` when ``n <= r`` and ``|det J|`` when ``J`` is square (Yoshikawa's measure).

    With ``n = 0`` all three are 0. The full Jacobian mixes metres and radians, so its measures depend on the
    unit of length; ``rows="linear"`` (rows 0:3, ``v``, in m per unit of q) or ``rows="angular"`` (rows 3:6,
    ``omega``, in rad per unit of q) measure one kind of motion in one unit. For the linear rows to mean the
    tool's translational velocity, pass the ``hybrid`` Jacobian.

    The values come from :func:`conditioning` (only the extreme singular values and their product, with
    LAPACK's SVD where the matrix is nearly rank deficient); they agree with :func:`singular_values` to
    ``1e-12`` relative.

    Args:
        J: ``(..., 6, n)``.
        rows: ``"all"``, ``"linear"`` or ``"angular"``.

    Returns:
        Manipulability(sigma_min, inverse_condition, yoshikawa), each ``(...)``.
    """
    c = conditioning(J, rows=rows)
    return Manipulability(c.sigma_min, c.inverse_condition, c.yoshikawa)



# ---------------------------------------------------------------------------------------------- the one source
class Conditioning(NamedTuple):
    """Rank and manipulability of a batch of Jacobians (:func:`conditioning`), each ``(...)``."""

    rank: np.ndarray
    sigma_max: np.ndarray
    sigma_min: np.ndarray
    inverse_condition: np.ndarray
    yoshikawa: np.ndarray


R_EXACT = 1e-3  # below this sigma_min / sigma_max, conditioning() takes LAPACK's singular values


def conditioning(J, tol=None, rows: str = "all") -> Conditioning:
    """Rank and the manipulability measures of a batch of Jacobians, from their extreme singular values only.

    The same numbers as :func:`rank` and :func:`manipulability` (plus ``sigma_max``), several times faster
    for a large batch, because the middle singular values are never computed (:mod:`screwcli.kinematics.extremes`):

    1. Each matrix, turned to be tall (``M x k``, ``k = min(r, n)``) and scaled by a power of two (exactly, so
       no square over- or underflows at any scale), is reduced to an upper bidiagonal ``B`` by Householder
       reflections from both sides (Golub & Kahan), the first step of LAPACK's SVD and as backward stable: the
       singular values of ``B`` are exactly those of ``J + E``, ``|E| <= c eps |J|``.
    2. ``yoshikawa = prod |B_ii|``; ``sigma_min^2`` and ``sigma_max^2`` are the smallest and largest roots of
       ``det(B^T B - y I)``, found by Laguerre's iteration on the pivots of the stationary qd recurrence, which
       never forms ``B^T B`` (forming it would square the condition number).
    3. Each root ``y`` is **certified** by two Sturm counts from the same recurrence: it lies within ``y (1 +-
       8 eps)``. Where a count disagrees (the iteration stopped early, or inside a cluster of roots, as for a
       nearly isotropic matrix), bisection on the counts finds the root to that precision instead.
    4. Where ``sigma_min / sigma_max < R_EXACT = 1e-3`` (nearly rank deficient), where ``sigma_min <= 2 tol``
       (the rank is in doubt), where a root could not be certified, or where anything is not finite, the
       values come from ``np.linalg.svd`` instead, so the rank is always LAPACK's.

    Accuracy elsewhere: ``sigma_min`` and ``sigma_max`` are within ``8 eps * sigma_max`` of the exact singular
    values of ``J`` (the error is the reduction's; tests check it with exact rational arithmetic on clustered,
    graded and scaled spectra, where 3 eps was the most seen), which is ``< 1e-12`` relative above the
    ``R_EXACT`` cut-off, for ``yoshikawa`` and ``inverse_condition`` too. They agree with LAPACK's values
    (``scipy.linalg.svdvals``) to ``16 eps * sigma_max``, and to ``64 eps`` on clustered spectra, where
    LAPACK's own error reaches about 50 eps. No floating-point warning escapes; a product beyond 1e308 is
    ``inf``, one below 1e-308 is 0.

    Args:
        J: ``(..., 6, n)``.
        tol: absolute rank tolerance (a number or an array broadcasting to the batch); default
            ``RTOL * max(1, sigma_max)`` per matrix.
        rows: ``"all"``, ``"linear"`` or ``"angular"``: which rows of ``J`` (see :func:`manipulability`).

    Returns:
        Conditioning(rank, sigma_max, sigma_min, inverse_condition, yoshikawa), each ``(...)``; ``rank`` is
        that of the rows used.
    """
    if rows not in ROWS:
        raise ScrewError(f"unknown rows {rows!r}: choose one of {', '.join(ROWS)}")
    a = as_jacobian(J)
    if rows != "all" and a.shape[-2] != 6:
        raise ScrewError(f"rows={rows!r} needs a Jacobian of shape (..., 6, n), got {a.shape}")
    block = a[..., ROWS[rows], :]
    batch, (r, n) = block.shape[:-2], block.shape[-2:]
    k = min(r, n)
    total = int(np.prod(batch, dtype=np.int64))
    if k == 0:  # nothing moves: no ability to move in any direction
        check_tol(np.zeros(batch + (1,)), tol)  # still refuse a bad tol
        z = np.zeros(batch)
        return Conditioning(np.zeros(batch, dtype=np.intp), z, z.copy(), z.copy(), z.copy())
    if tol is not None:
        try:
            tol = np.broadcast_to(np.asarray(tol, dtype=np.float64), batch).reshape(total)
        except (TypeError, ValueError):
            raise ScrewError(f"tol must be a number >= 0 or an array of the batch shape {batch}, got {tol!r}") from None
        check_tol(tol[:, None], tol)  # finite and >= 0
    flat = block.reshape(total, r, n)
    smin, smax, prod = np.empty(total), np.empty(total), np.empty(total)
    ok = np.empty(total, dtype=bool)

    def fast(s: int, e: int) -> None:
        tall = flat[s:e].transpose(2, 1, 0) if n >= r else flat[s:e].transpose(1, 2, 0)  # (M, k, C)
        smin[s:e], smax[s:e], prod[s:e], ok[s:e] = extreme_singular_values(tall)

    for_chunks(fast, total, CHUNK)
    t = check_tol(smax[:, None], tol)
    ok &= (smin > 2.0 * t) & (smin >= R_EXACT * smax)
    rk = np.full(total, k, dtype=np.intp)
    slow = np.flatnonzero(~ok)
    if len(slow):
        s = np.linalg.svd(flat[slow], compute_uv=False)
        with np.errstate(over="ignore"):  # a product beyond 1e308 is inf
            prod[slow] = np.prod(s, axis=-1)
        smin[slow], smax[slow] = s[:, -1], s[:, 0]
        if tol is None:
            t[slow] = default_tol(s)
        rk[slow] = np.sum(s > t[slow, None], axis=-1)
    inv = inverse_condition(smin, smax)
    return Conditioning(*(x.reshape(batch) for x in (rk, smax, smin, inv, prod)))


