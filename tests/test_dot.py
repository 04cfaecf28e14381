"""``screw info --dot``: the DOT parses (pydot; Graphviz's own ``dot`` where it is installed), has one node per
link and one edge per joint, highlights exactly the chain, and no hostile name can break it."""

from __future__ import annotations

import shutil
import subprocess
import xml.etree.ElementTree as ET

import pydot
import pytest
from conftest import erd
from helpers import run

import screwcli
from screwcli.cli.render.dot import CHAIN
from screwcli.model import loader

# pydot 4 calls pyparsing's old camelCase names; not ours to fix
pytestmark = pytest.mark.filterwarnings("ignore:'.*' deprecated - use:DeprecationWarning")


def _unescape(label: str) -> list[str]:
    """A DOT label as Graphviz shows it, line by line: ``\\n`` breaks a line, ``\\\\`` and ``\\"`` are a backslash
    and a quote, ``&amp;`` an ampersand (written independently of screw's escaping, from the DOT docs)."""
    s = label[1:-1] if label.startswith('"') else label
    lines, cur, i = [], [], 0
    while i < len(s):
        if s[i] == "\\" and i + 1 < len(s):
            nxt = s[i + 1]
            if nxt == "n":
                lines.append("".join(cur))
                cur = []
            elif nxt in '\\"':
                cur.append(nxt)
            else:
                cur.append(s[i : i + 2])
            i += 2
            continue
        cur.append(s[i])
        i += 1
    lines.append("".join(cur))
    return [line.replace("&amp;", "&") for line in lines]


def _parse(text: str) -> pydot.Dot:
    graphs = pydot.graph_from_dot_data(text)
    assert graphs is not None and len(graphs) == 1, text
    return graphs[0]


def _tree(robot):
    return loader.read_tree(loader.read_source(robot))


def _check(text: str, tree, chain):
    g = _parse(text)
    nodes = {n.get_name(): _unescape(n.get("label"))[0] for n in g.get_nodes()
             if n.get_name() not in ("node", "edge", "graph")}
    assert sorted(nodes.values()) == sorted(tree.links)  # one box per link
    edges = g.get_edges()
    assert len(edges) == len(tree.joints)  # one edge per joint
    seen = {}
    for e in edges:
        lines = _unescape(e.get("label"))
        name = lines[0]
        rj = tree.joints[name]
        assert (nodes[e.get_source()], nodes[e.get_destination()]) == (rj.parent, rj.child)
        assert lines[1].split()[0] == rj.kind
        if rj.kind != "fixed":
            assert [float(x) for x in lines[1].split("axis ")[1].split()] == pytest.approx(list(rj.axis))
        seen[name] = e.get("color") == f'"{CHAIN}"'
    assert set(seen) == set(tree.joints)
    if chain is not None:
        on = set(chain.links)
        expected = {n for n, rj in tree.joints.items() if rj.child in on and rj.child != chain.base}
        assert {n for n, hot in seen.items() if hot} == expected
        assert {j.name for j in chain.joints} <= expected
    return g


@pytest.mark.slow  # pydot parses each graph
@pytest.mark.parametrize("robot,tip", [("panda", None), ("ur5", None), ("planar_2r", None),
                                       (erd("talos_data/robots/talos_full_v2.urdf"), "gripper_left_fingertip_1_link")])
def test_dot_parses_with_one_edge_per_joint_and_the_chain_highlighted(robot, tip):
    args = ["info", robot, "--dot"] + (["--tip", tip] if tip else [])
    r = run(*args)
    assert r.exit_code == 0, r.stderr
    _check(r.stdout, _tree(robot), screwcli.load(robot, tip=tip))


def test_a_tree_without_a_default_chain_is_drawn_whole(tmp_path):
    path = tmp_path / "y.urdf"
    path.write_text('<robot name="y"><link name="a"/><link name="b"/><link name="c"/>'
                    '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>'
                    '<joint name="ac" type="fixed"><parent link="a"/><child link="c"/></joint></robot>')
    r = run("info", str(path), "--dot")
    assert r.exit_code == 0 and "no chain highlighted" in r.stderr
    _check(r.stdout, _tree(str(path)), None)
    assert run("info", str(path), "--dot", "--tip", "nope").exit_code == 2  # a chain asked for must exist


HOSTILE = {
    "base": 'base"];L9 [label="pwn',
    "mid": "back\\",
    "odd": "a&amp;b\nc -> d; } // x",
    "tip": 'tip\\\\"\\',
    "j1": 'j1"\\',
    "j2": "j2 \\N \\G <b> \u2028 \U0001f916",
}


def _hostile_urdf(tmp_path) -> str:
    def attr(s):
        return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace("\n", "&#10;") \
            .replace("\u2028", "&#x2028;")

    h = {k: attr(v) for k, v in HOSTILE.items()}
    lim = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    body = (f'<robot name="{h["base"]}">' + "".join(f'<link name="{h[k]}"/>' for k in ("base", "mid", "odd", "tip"))
            + f'<joint name="{h["j1"]}" type="revolute"><parent link="{h["base"]}"/><child link="{h["mid"]}"/>'
            f'<axis xyz="0 0 1"/>{lim}</joint>'
            f'<joint name="{h["j2"]}" type="prismatic"><parent link="{h["mid"]}"/><child link="{h["odd"]}"/>'
            f'<axis xyz="1 0 0"/>{lim}</joint>'
            f'<joint name="j3" type="fixed"><parent link="{h["odd"]}"/><child link="{h["tip"]}"/></joint></robot>')
    path = tmp_path / "hostile.urdf"
    path.write_text(body, encoding="utf-8")
    return str(path)


def test_hostile_names_cannot_break_the_dot(tmp_path):
    path = _hostile_urdf(tmp_path)
    tree = _tree(path)
    assert set(tree.links) == {HOSTILE[k] for k in ("base", "mid", "odd", "tip")}  # the loader kept them as is
    r = run("info", path, "--dot")
    assert r.exit_code == 0, r.stderr
    text = r.stdout.replace("\\\\x0a", "\n").replace("\\\\u2028", "\u2028")  # control characters are shown escaped
    assert "\n" not in r.stdout.split("L2 [", 1)[1].split("];", 1)[0]  # no raw line break inside a label
    g = _check(text, tree, screwcli.load(path))
    assert len(g.get_nodes()) == 4 + 3  # the four links, plus the graph/node/edge defaults: nothing injected


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed (apt-get install graphviz)")
def test_graphviz_itself_reads_the_hostile_dot_and_shows_every_name(tmp_path):
    """The real consumer reads the DOT too and shows every name, as written, in its SVG."""
    r = run("info", _hostile_urdf(tmp_path), "--dot")
    svg = subprocess.run(["dot", "-Tsvg"], input=r.stdout, capture_output=True, text=True, timeout=60, check=True)
    texts = [t.text for t in ET.fromstring(svg.stdout).iter("{http://www.w3.org/2000/svg}text")]
    for key, name in HOSTILE.items():
        expected = name.replace("\n", "\\x0a").replace("\u2028", "\\u2028")
        assert expected in texts or any(expected in t for t in texts), (key, expected, texts)
    edges = [t for t in ET.fromstring(svg.stdout).iter("{http://www.w3.org/2000/svg}g") if t.get("class") == "edge"]
    assert len(edges) == 3


def test_dot_is_its_own_format():
    r = run("info", "planar_2r", "--dot", "--json")
    assert r.exit_code == 2 and "leave out --json" in r.stderr
