"""``screw info --dot``: the URDF's link/joint tree as Graphviz DOT text, the chosen chain highlighted.

Links are boxes, joints are edges from parent to child labelled with the joint's name, type and axis (as the
URDF writes it, in the joint's frame). Nodes get synthetic ids (``L0``, ``L1``, ...) and every name appears
only inside a quoted label, escaped for Graphviz's lexer and its label escapes, so no name can break the graph
or inject attributes. No dependency: ``screw info robot.urdf --dot | dot -Tsvg > tree.svg``.
"""

from __future__ import annotations

CHAIN = "#c0392b"  # the chain's edges and borders
CHAIN_FILL = "#fdebd0"
FONT = "Helvetica"


def quote(text: str) -> str:
    """``text`` as a double-quoted DOT string that Graphviz shows as ``text``.

    Backslashes are doubled and quotes escaped (``\\\\`` is a backslash in a label, ``\\"`` a quote), ``&`` is
    written as an entity (Graphviz reads entities in every label), and control characters are shown as
    ``\\xNN`` rather than taken as line breaks.
    """
    out = []
    for c in str(text):
        if c == "\\":
            out.append("\\\\")
        elif c == '"':
            out.append('\\"')
        elif c == "&":
            out.append("&amp;")
        elif not c.isprintable():
            out.append("\\\\" + (f"x{ord(c):02x}" if ord(c) < 256 else f"u{ord(c):04x}"))
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _lines(*lines: str) -> str:
    """Several lines in one label: each escaped, joined by DOT's centred line break ``\\n``."""
    return '"' + "\\n".join(quote(line)[1:-1] for line in lines) + '"'


def _axis(raw) -> str:
    return "axis " + " ".join(f"{float(x):g}" for x in raw.axis)


def to_dot(tree, chain=None) -> str:
    """DOT text of a URDF tree (:class:`screwcli.model.loader.Tree`) with ``chain``'s links and joints highlighted.

    Args:
        tree: the checked URDF structure (links, and joints with their type, parent, child and axis).
        chain: a :class:`~screwcli.Chain` of that URDF, or None to highlight nothing.

    Returns:
        The DOT source, one statement per line: one node per link, one edge per joint.
    """
    ids = {link: f"L{i}" for i, link in enumerate(tree.links)}
    on_chain = set(chain.links) if chain is not None else set()
    chain_joints = {j.name for j in chain.joints} if chain is not None else set()
    if chain is not None:  # fixed joints between chain links are on the chain too
        chain_joints |= {rj.name for rj in tree.joints.values() if rj.child in on_chain and rj.child != chain.base}
    title = [f"{tree.robot}: {len(tree.links)} links, {len(tree.joints)} joints"]
    if chain is not None:
        title.append(f"chain {chain.base} -> {chain.tip}, {chain.n} variables (highlighted)")
    out = [
        "digraph robot {",
        "  // made by screw info --dot; render with: dot -Tsvg",
        f"  graph [label={_lines(*title)}, labelloc=t, fontname={quote(FONT)}, rankdir=TB, ranksep=0.2];",
        f'  node [shape=box, fontname={quote(FONT)}, fontsize=11, style="rounded", height=0.3];',
        f"  edge [fontname={quote(FONT)}, fontsize=9];",
    ]
    for link in tree.links:
        attrs = [f"label={quote(link)}"]
        if link in on_chain:
            attrs += ['style="rounded,filled,bold"', f"fillcolor={quote(CHAIN_FILL)}", f"color={quote(CHAIN)}"]
            if link in (chain.base, chain.tip):
                attrs += ["peripheries=2"]
        out.append(f"  {ids[link]} [{', '.join(attrs)}];")
    for rj in tree.joints.values():
        words = [rj.kind] if rj.kind == "fixed" else [rj.kind, _axis(rj)]
        lines = [rj.name, " ".join(words)]
        if rj.mimic is not None:
            master, mult, off = rj.mimic
            lines.append(f"mimics {master} (x {mult:g}{f' + {off:g}' if off else ''})")
        attrs = [f"label={_lines(*lines)}"]
        if rj.name in chain_joints:
            attrs += [f"color={quote(CHAIN)}", f"fontcolor={quote(CHAIN)}", "penwidth=2.5"]
        out.append(f"  {ids[rj.parent]} -> {ids[rj.child]} [{', '.join(attrs)}];")
    out.append("}")
    return "\n".join(out) + "\n"
