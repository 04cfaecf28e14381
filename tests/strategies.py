"""Hypothesis strategies shared by the math tests: batch shapes, unit vectors, angles, rotations, motions.

Every batched strategy takes a ``shape`` (the batch) and draws one element per batch entry, so tests run
over the batch shapes ``()``, ``(1,)`` and ``(3, 1, 2, 1)``. Angles concentrate where the formulas branch:
exactly at and within 1e-9 of 0 and of ``±pi``, at ``±pi/2`` (gimbal lock), as well as anywhere in
``[-2 pi, 2 pi]``.

Rotations and rigid motions are built with scipy (``Rotation.from_rotvec``), not with the code under
test, so that they can serve as independent inputs.
"""

from __future__ import annotations

import math
import os

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

BATCH_SHAPES = [(), (1,), (3, 1, 2, 1)]
batch_shapes = st.sampled_from(BATCH_SHAPES)

# Enough examples to hit each branch, few enough to keep the whole math suite well under 30 s;
# SCREW_HYPOTHESIS_EXAMPLES=2000 runs a deeper search by hand.
SETTINGS = settings(
    max_examples=int(os.environ.get("SCREW_HYPOTHESIS_EXAMPLES", "60")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def examples(n: int) -> int:
    """A test's own number of examples, ``n`` where the others draw the default 60, scaled as
    ``SCREW_HYPOTHESIS_EXAMPLES`` scales those (``make test-fast``'s 10: a sixth; 2000 by hand: 33 times)."""
    return max(1, n * SETTINGS.max_examples // 60)

PI = math.pi
_NEAR = 1e-9

# No subnormals: below 2e-308 the axis of a rotation is lost to the format itself, not to the code.
_tiny = st.floats(-_NEAR, _NEAR, allow_subnormal=False)
_tiny_positive = st.floats(0.0, _NEAR, allow_subnormal=False)

angles_scalar = st.one_of(
    st.floats(-2 * PI, 2 * PI, allow_subnormal=False),
    st.sampled_from([0.0, PI, -PI, PI / 2, -PI / 2, 1e-9, PI - 1e-9]),
    _tiny,
    _tiny.map(lambda d: PI + d),
    _tiny.map(lambda d: -PI + d),
    _tiny.map(lambda d: PI / 2 + d),
)
"""One angle in radians, often at or within 1e-9 of 0, ±pi and pi/2."""

angles_principal_scalar = st.one_of(
    st.floats(0.0, PI, allow_subnormal=False),
    st.sampled_from([0.0, PI, 1e-9, PI - 1e-9, PI / 2]),
    _tiny_positive,
    _tiny_positive.map(lambda d: PI - d),
)
"""One angle in ``[0, pi]``, the range of ``so3.log``, often at its ends."""

_BASIS = [tuple(float(s) * row) for row in np.eye(3) for s in (1.0, -1.0)]

unit_vector_scalar = st.one_of(
    st.tuples(*[st.floats(-1.0, 1.0)] * 3)
    .filter(lambda v: math.hypot(*v) > 1e-3)
    .map(lambda v: tuple(np.asarray(v) / np.linalg.norm(v))),
    st.sampled_from(_BASIS),
    st.sampled_from([(1.0, 1.0, 0.0), (0.0, -1.0, 1.0), (1.0, 1.0, 1.0), (-1.0, 2.0, -2.0)]).map(
        lambda v: tuple(np.asarray(v) / np.linalg.norm(v))
    ),
)
"""One unit 3-vector: random, a signed basis vector, or a simple diagonal direction."""


def vector_scalar(scale: float = 10.0, n: int = 3):
    """One n-vector with entries in ``[-scale, scale]``."""
    return st.tuples(*[st.floats(-scale, scale, allow_nan=False, allow_infinity=False)] * n)


@st.composite
def batched(draw, element, shape: tuple[int, ...]) -> np.ndarray:
    """An array of ``shape + element_shape`` with one independent draw of ``element`` per batch entry."""
    n = math.prod(shape)
    items = np.asarray(draw(st.lists(element, min_size=n, max_size=n)), dtype=np.float64)
    return items.reshape(tuple(shape) + items.shape[1:])


def angles(shape):
    """Angles ``shape``, see :data:`angles_scalar`."""
    return batched(angles_scalar, shape)


def principal_angles(shape):
    """Angles in ``[0, pi]`` of ``shape``."""
    return batched(angles_principal_scalar, shape)


def unit_vectors(shape):
    """Unit vectors ``shape + (3,)``."""
    return batched(unit_vector_scalar, shape)


def vectors(shape, scale: float = 10.0, n: int = 3):
    """Vectors ``shape + (n,)`` with entries in ``[-scale, scale]``."""
    return batched(vector_scalar(scale, n), shape)


@st.composite
def rotations(draw, shape) -> np.ndarray:
    """Rotation matrices ``shape + (3, 3)`` from scipy, at all angles including 0, near 0, pi and near pi."""
    axis = draw(unit_vectors(shape))
    theta = draw(angles(shape))
    rotvec = (axis * theta[..., None]).reshape(-1, 3)
    return Rotation.from_rotvec(rotvec).as_matrix().reshape(tuple(shape) + (3, 3))


@st.composite
def rigid_motions(draw, shape, scale: float = 10.0) -> np.ndarray:
    """Homogeneous rigid motions ``shape + (4, 4)``; sometimes a pure rotation or a pure translation."""
    R = draw(rotations(shape))
    p = draw(vectors(shape, scale))
    kind = draw(st.sampled_from(["general", "general", "rotation", "translation"]))
    if kind == "rotation":
        p = np.zeros_like(p)
    elif kind == "translation":
        R = np.broadcast_to(np.eye(3), R.shape)
    g = np.zeros(tuple(shape) + (4, 4))
    g[..., :3, :3] = R
    g[..., :3, 3] = p
    g[..., 3, 3] = 1.0
    return g


@st.composite
def unit_twist_scalar(draw) -> tuple[float, ...]:
    """One unit twist ``(v, omega)``: revolute ``(-omega x q, omega)``, a screw with pitch, or prismatic."""
    kind = draw(st.sampled_from(["revolute", "screw", "prismatic"]))
    w = np.asarray(draw(unit_vector_scalar))
    if kind == "prismatic":
        return (*w, 0.0, 0.0, 0.0)
    q = np.asarray(draw(vector_scalar(5.0)))
    h = draw(st.floats(-3.0, 3.0)) if kind == "screw" else 0.0
    v = -np.cross(w, q) + h * w
    return (*v, *w)


def unit_twists(shape):
    """Unit twists ``shape + (6,)`` (``|omega| = 1``, or ``omega = 0`` and ``|v| = 1``)."""
    return batched(unit_twist_scalar(), shape)


@st.composite
def twist_scalar(draw) -> tuple[float, ...]:
    """One arbitrary twist: general, pure translation (omega = 0), or pure rotation about the origin."""
    v = np.asarray(draw(vector_scalar(5.0)))
    w = np.asarray(draw(vector_scalar(3.0)))
    kind = draw(st.sampled_from(["general", "general", "translation", "rotation"]))
    if kind == "translation":
        w = np.zeros(3)
    elif kind == "rotation":
        v = np.zeros(3)
    if np.linalg.norm(w) < 1e-3:
        w = np.zeros(3)  # a tiny rotation has a huge pitch; keep the two cases apart
    if np.linalg.norm(w) == 0.0 and np.linalg.norm(v) < 1e-3:
        v = np.array([1.0, 0.0, 0.0])  # keep the twist away from zero; the zero twist is tested apart
    return (*v, *w)


def twists(shape):
    """Arbitrary non-zero twists ``shape + (6,)``."""
    return batched(twist_scalar(), shape)
