"""Several chains from one base, one per tip, sharing their variables: a quadruped's four feet, two hands.

A :class:`MultiChain` holds one :class:`~screwcli.model.chain.Chain` per tip and the *union* of their variables. The
union is ordered base-first: the chains are taken in the order of their tips, and each adds its variables that
are not yet there, base to tip. Chains that share a trunk (a torso, a palm) therefore share its variables at the
front, and ``q`` for the union is ``(..., n)`` with ``n = len(joint_names)``. Each chain reads its own columns
of it (:attr:`MultiChain.columns`); a joint that is not on a tip's chain has a zero column in that tip's Jacobian.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from .._array import read_only
from ..errors import ScrewError
from .chain import Chain, Limits, check_joint_values


@dataclass(frozen=True)
class _Union:
    joint_names: tuple[str, ...]
    variable_kinds: tuple[str, ...]
    limits: tuple[Limits, ...]
    columns: tuple[np.ndarray, ...]


@dataclass(frozen=True, eq=False, repr=False)
class MultiChain:
    """One chain per tip from a common base; the variables are the union of theirs, base-first.

    Attributes:
        chains: the chains, in the order of their tips.
    """

    chains: tuple[Chain, ...]
    _union: _Union = field(init=False, repr=False, compare=False)

    def __repr__(self) -> str:
        """One line: ``MultiChain('solo': base_link -> FL_FOOT, FR_FOOT, 6 joints RRRRRR)``."""
        n = len(self.joint_names)
        kinds = "".join("P" if k == "prismatic" else "R" for k in self.variable_kinds)
        return (f"MultiChain({self.robot!r}: {self.base} -> {', '.join(self.tips)}, {n} joint{'' if n == 1 else 's'}"
                f"{' ' + kinds if kinds else ''})")

    def __post_init__(self):
        chains = tuple(self.chains)
        if not chains:
            raise ScrewError("no tips: give at least one", param="tip")
        tips = [c.tip for c in chains]
        twice = next((t for i, t in enumerate(tips) if t in tips[:i]), None)
        if twice is not None:
            raise ScrewError(f"tip {twice!r} is given twice", param="tip")
        if len({c.base for c in chains}) != 1:
            raise ScrewError("the chains of a MultiChain share one base", param="base")
        index: dict[str, int] = {}
        kinds: list[str] = []
        limits: list[Limits] = []
        for c in chains:
            for name, kind, lim in zip(c.joint_names, c.variable_kinds, c.limits, strict=True):
                if name not in index:
                    index[name] = len(index)
                    kinds.append(kind)
                    limits.append(lim)
        columns = tuple(read_only(np.array([index[x] for x in c.joint_names], dtype=np.intp)) for c in chains)
        object.__setattr__(self, "chains", chains)
        object.__setattr__(self, "_union", _Union(tuple(index), tuple(kinds), tuple(limits), columns))

    # ------------------------------------------------------------------ description
    @property
    def robot(self) -> str:
        return self.chains[0].robot

    @property
    def base(self) -> str:
        return self.chains[0].base

    @property
    def tips(self) -> tuple[str, ...]:
        return tuple(c.tip for c in self.chains)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The ``n`` variables of the union, base-first (see the module's docstring)."""
        return self._union.joint_names

    @property
    def variable_kinds(self) -> tuple[str, ...]:
        return self._union.variable_kinds

    @property
    def limits(self) -> tuple[Limits, ...]:
        return self._union.limits

    @property
    def n(self) -> int:
        return len(self.joint_names)

    @property
    def columns(self) -> tuple[np.ndarray, ...]:
        """For each chain, the positions of its variables in the union, ``(n_k,)`` each."""
        return self._union.columns

    @property
    def lower(self) -> np.ndarray:
        return np.array([-np.inf if lim.lower is None else lim.lower for lim in self.limits])

    @property
    def upper(self) -> np.ndarray:
        return np.array([np.inf if lim.upper is None else lim.upper for lim in self.limits])

    def __len__(self) -> int:
        return len(self.chains)

    def __iter__(self) -> Iterator[Chain]:
        return iter(self.chains)

    def __getitem__(self, tip: str | int) -> Chain:
        """The chain of ``tip`` (a link name) or the ``tip``-th chain."""
        if isinstance(tip, int):
            return self.chains[tip]
        for c in self.chains:
            if c.tip == tip:
                return c
        raise KeyError(tip)

    # ------------------------------------------------------------------ kinematics
    def check_q(self, q) -> np.ndarray:
        """``q`` as a float array ``(..., n)`` over the union, or ScrewError naming the expected joints: what
        :meth:`Chain.check_q` takes and refuses (the same bound, ±1e100, and messages)."""
        return check_joint_values(q, self.joint_names, self.variable_kinds)

    def split(self, q) -> tuple[np.ndarray, ...]:
        """Each chain's own variables taken from the union's: ``(..., n) -> ((..., n_k), ...)``."""
        a = self.check_q(q)
        return tuple(a[..., cols] for cols in self.columns)

    def fk(self, q) -> np.ndarray:
        """Every tip's pose ``g_st(q)``: ``(..., n) -> (..., T, 4, 4)``, tips in order."""
        return np.stack([c.fk(qk) for c, qk in zip(self.chains, self.split(q), strict=True)], axis=-3)

    def jacobian(self, q, frame: str = "spatial") -> np.ndarray:
        """Every tip's Jacobian over the union's variables: ``(..., n) -> (..., T, 6, n)``.

        Tip ``k``'s block holds its chain's Jacobian in its own columns and zeros in the columns of joints that
        do not move it; stacked (``reshape(..., 6 T, n)``), it is the task Jacobian of all the tips at once.
        """
        return self.fk_jacobian(q, frame)[1]

    def fk_jacobian(self, q, frame: str = "spatial") -> tuple[np.ndarray, np.ndarray]:
        """``(fk(q), jacobian(q, frame))``, each chain swept once."""
        parts = self.split(q)
        lead = parts[0].shape[:-1]
        J = np.zeros(lead + (len(self.chains), 6, self.n))
        poses = []
        for k, (c, qk, cols) in enumerate(zip(self.chains, parts, self.columns, strict=True)):
            g, Jk = c.fk_jacobian(qk, frame)
            poses.append(g)
            block = J[..., k, :, :]  # a view: filling its columns fills J
            block[..., cols] = Jk
        return np.stack(poses, axis=-3), J
