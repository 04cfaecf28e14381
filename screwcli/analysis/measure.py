"""What ``--measure`` names: a manipulability measure of some rows of the hybrid Jacobian.

``screw singular`` and ``screw scan`` take it; it has a module of its own so that ``singular`` starts without the
scan's machinery (:mod:`.scan`, ~20 ms of imports).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ScrewError

MEASURES = ("inverse_condition", "sigma_min", "yoshikawa")
ROWS = ("all", "linear", "angular")


@dataclass(frozen=True)
class Measure:
    """A manipulability measure of some rows of the hybrid Jacobian: ``yoshikawa:linear`` and the like.

    ``rows`` ``"linear"`` (``vx vy vz``, m per unit of q) or ``"angular"`` (``wx wy wz``, rad per unit of q)
    keep one unit; ``"all"`` mixes metres and radians (see :func:`screwcli.kinematics.conditioning.manipulability`).
    """

    name: str = "inverse_condition"
    rows: str = "all"

    def __post_init__(self):
        if self.name not in MEASURES:
            raise ScrewError(f"unknown measure {self.name!r}: choose one of {', '.join(MEASURES)}, optionally "
                             f"with :linear or :angular (e.g. yoshikawa:linear)")
        if self.rows not in ROWS:
            raise ScrewError(f"unknown rows {self.rows!r} in measure {self.name}:{self.rows}: choose :linear or "
                             f":angular (or nothing, for all six rows)")

    @classmethod
    def parse(cls, text) -> Measure:
        """``"inverse_condition"``, ``"sigma_min:angular"``, ... (a Measure is returned as is)."""
        if isinstance(text, Measure):
            return text
        name, sep, rows = str(text).strip().partition(":")
        return cls(name.strip(), rows.strip() if sep else "all")

    def __str__(self) -> str:
        return self.name if self.rows == "all" else f"{self.name}:{self.rows}"
