"""What the benchmark programs share: finding example-robot-data's URDFs, best-of-N timing, naming the CPU."""

from __future__ import annotations

import platform
import sys
import time
from pathlib import Path


def erd_path(rel: str) -> str:
    """Path of an example-robot-data URDF (its wheel installs them under site-packages/cmeel.prefix)."""
    for entry in sys.path:
        p = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots" / rel
        if p.is_file():
            return str(p)
    raise SystemExit("example-robot-data is not installed")


def fastest(fn, repeat: int):
    """``(what fn() returned the last time, the shortest of repeat wall times of fn() in seconds)``."""
    best, result = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t)
    return result, best


def best_of(fn, repeat: int) -> float:
    """The shortest of ``repeat`` wall times of ``fn()``, in seconds."""
    return fastest(fn, repeat)[1]


def cpu() -> str:
    """The CPU's model name (what ``lscpu`` shows as Model name), else what ``platform`` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def pinocchio_panda(path: str, Q):
    """``(pin, model, data, frame id of panda_hand, q)``: Pinocchio's model of the Panda and our arm
    configurations ``Q`` ``(N, 7)`` as its ``q`` (its first seven entries; the fingers stay at 0)."""
    import numpy as np
    import pinocchio as pin

    model = pin.buildModelFromUrdf(path)
    qp = np.zeros((len(Q), model.nq))
    qp[:, : Q.shape[1]] = Q
    return pin, model, model.createData(), model.getFrameId("panda_hand"), qp
