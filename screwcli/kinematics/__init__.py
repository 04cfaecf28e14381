"""Kinematics on arrays (MLS chapter 3), knowing nothing of URDF: the batched POE ``engine`` and its plain
reference, the measures of a Jacobian (``conditioning``, ``extremes``), the Paden-Kahan ``subproblems`` and the
numeric inverse kinematics (``ik``)."""

from . import registry


def _small_chains(*args, **kw):
    """analytic's decompose of a small or prismatic chain: families_small's, imported on first use (~20 ms that
    forward kinematics never pays); once imported it has put its own function in place of this one."""
    from . import families_small

    return families_small.decompose(*args, **kw)


def _searches(*args, **kw):
    """analytic's 1-D searches for 6R chains no closed form fits: search.py's classify, imported on first use (it
    then puts its own function in place of this one)."""
    from . import search

    return search.classify(*args, **kw)


registry.SMALL_CHAINS[:] = [_small_chains]
registry.SEARCHES[:] = [_searches]
