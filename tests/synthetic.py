"""Large synthetic URDFs for the loader's linear-time promise (tests and tests/benchmarks/bench_loader.py).

- ``star(n)``: one hub link with ``n`` revolute joints to ``n`` leaf links (a 10,000-link star is ~2 MB);
- ``serial(n)``: ``n`` revolute joints in one chain;
- ``mimics(n)``: ``n`` joints in one chain, each mimicking the one before it (all resolve to the first);
- ``comb(n)``: a spine of ``n`` joints with a one-joint tooth on each spine link (``n`` leaves).
"""

from __future__ import annotations

LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def _joint(name, parent, child, xyz, axis, extra=""):
    return (f'<link name="{child}"/><joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="0 0.001 0"/><axis xyz="{axis}"/>{LIMIT}{extra}</joint>')


def star(n: int) -> str:
    body = "".join(_joint(f"j{i}", "hub", f"l{i}", "0 0 0.1", "0 0 1") for i in range(n))
    return f'<robot name="star"><link name="hub"/>{body}</robot>'


def serial(n: int) -> str:
    body = "".join(_joint(f"j{i}", f"l{i - 1}", f"l{i}", "0 0 0.1", "0 1 0") for i in range(1, n + 1))
    return f'<robot name="serial"><link name="l0"/>{body}</robot>'


def mimics(n: int) -> str:
    body = "".join(
        _joint(f"j{i}", f"l{i - 1}", f"l{i}", "0 0 0.1", "0 1 0",
               f'<mimic joint="j{i - 1}" multiplier="1" offset="0"/>' if i > 1 else "")
        for i in range(1, n + 1)
    )
    return f'<robot name="mimics"><link name="l0"/>{body}</robot>'


def comb(n: int) -> str:
    body = "".join(
        _joint(f"s{i}", f"s{i - 1}", f"s{i}", "0 0 0.1", "0 1 0")
        + _joint(f"t{i}", f"s{i}", f"t{i}", "0.1 0 0", "1 0 0")
        for i in range(1, n + 1)
    )
    return f'<robot name="comb"><link name="s0"/>{body}</robot>'
