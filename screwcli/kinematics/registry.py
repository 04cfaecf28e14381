"""Where :func:`screwcli.kinematics.analytic.decompose` finds the closed forms of small and prismatic chains.

Those of chains of fewer than six joints or with prismatic joints are :mod:`.families_small`'s, which imports
analytic, so analytic cannot import it back.

The package puts a stand-in here that imports families_small on its first call (families_small then puts its own
``decompose`` in its place), so that every use of analytic finds the small chains' families and a process that
never asks for a closed form (a ``screw fk``) imports neither module.
"""

from __future__ import annotations

SMALL_CHAINS: list = []  # [decompose of families_small, or the package's stand-in for it]
SEARCHES: list = []  # [classify of search, or the package's stand-in for it]
