"""Input checking shared by the math modules (trailing shapes, finiteness, unit vectors), and read-only arrays.

Only trailing axes are checked; leading axes are a batch and broadcast freely.
"""

from __future__ import annotations

import numpy as np

from .errors import ScrewError


def as_array(x, trailing: tuple[int, ...], name: str, *, finite: bool = True) -> np.ndarray:
    """Return ``x`` as a float64 array whose last axes are ``trailing``.

    Args:
        x: array-like.
        trailing: required trailing shape, e.g. ``(3,)`` or ``(4, 4)``.
        name: what the argument is, for the error message.
        finite: reject nan and inf.

    Raises:
        ScrewError: wrong trailing shape, non-numeric or (with ``finite``) non-finite values.
    """
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ScrewError(f"{name} must be numeric, got {type(x).__name__}: {e}") from None
    k = len(trailing)
    if a.ndim < k or a.shape[a.ndim - k :] != tuple(trailing):
        want = "(..., " + ", ".join(str(t) for t in trailing) + ")"
        raise ScrewError(f"{name} must have shape {want}, got {a.shape}")
    if finite and not np.all(np.isfinite(a)):
        raise ScrewError(f"{name} contains nan or inf")
    return a


def as_scalar_batch(x, name: str) -> np.ndarray:
    """Return ``x`` (an angle or any batch of angles) as a finite float64 array."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ScrewError(f"{name} must be numeric, got {type(x).__name__}: {e}") from None
    if not np.all(np.isfinite(a)):
        raise ScrewError(f"{name} contains nan or inf")
    return a


def require_unit(v: np.ndarray, name: str, tol: float = 1e-9) -> None:
    """Raise unless every vector along the last axis has norm 1 within ``tol``."""
    n = np.linalg.norm(v, axis=-1)
    if not np.all(np.abs(n - 1.0) <= tol):
        bad = float(np.max(np.abs(n - 1.0)))
        raise ScrewError(f"{name} must be a unit vector (|{name}| = 1), off by up to {bad:.3g}; normalise it first")


def read_only(a) -> np.ndarray:
    """A read-only copy of ``a``: for the arrays a model holds and exposes, which nothing may change later."""
    a = np.array(a)
    a.setflags(write=False)
    return a
