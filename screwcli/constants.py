"""Names and sizes shared by the library and the command line, in one place; importable without numpy.

The command line reads them for its choices and defaults (so ``screw --help`` imports nothing heavy), the
library for its checks, so the two cannot drift apart.
"""

from __future__ import annotations

#: Frames a Jacobian can be expressed in: ``J^s`` (MLS eq. 3.54), ``J^b = Ad_g^-1 J^s`` (eq. 3.55), and the
#: velocity of the tool origin with the angular velocity, both in base axes.
FRAMES = ("spatial", "body", "hybrid")

#: The rows of a Jacobian and the components of a twist ``(v, omega)``: linear first, as in MLS.
JACOBIAN_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")

#: The largest magnitude of a length or a joint value screw takes: URDF origins, limits and mimic terms (metres
#: or radians), joint values (metres for prismatic joints, radians for revolute ones) and target positions. No
#: robot is that large, and products and sums of such numbers stay far from float64's overflow (1.8e308).
MAX_MAGNITUDE = 1e100

#: Configurations per sweep of the engine, per pass of the singular-value kernels, per call the command line
#: makes for many configurations and per batch of a scan: large enough to amortise numpy's call overhead,
#: small enough that the work arrays stay in the cache.
CHUNK = 8192

#: The defaults of the inverse kinematics, here so that ``Chain.ik``'s signature shows them without importing the
#: solvers (a warm ``screw fk`` imports neither): random starts after the first for targets not yet solved and
#: damped Newton iterations per start (:mod:`screwcli.kinematics.ik`), and how far from ideal the axes of a
#: closed-form family may be, radians for directions and times the chain's size, metres, for distances
#: (:mod:`screwcli.kinematics.analytic`).
IK_RESTARTS = 50
IK_MAX_ITER = 50
DECOMPOSITION_TOL = 1e-2
