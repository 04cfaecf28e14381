"""Kinematics on arrays (MLS chapter 3), knowing nothing of URDF: the batched POE ``engine`` and its plain
reference, the measures of a Jacobian (``conditioning``, ``extremes``), the Paden-Kahan ``subproblems`` and the
numeric inverse kinematics (``ik``)."""

from . import (
    families_small,  # noqa: F401  (registers the closed forms of small chains with analytic)
    search,  # noqa: F401  (registers IK-Geo's 1-D searches with analytic)
)
