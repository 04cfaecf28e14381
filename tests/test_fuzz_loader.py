"""A seeded, structure-aware mutation fuzzer over real URDFs (issue #10).

Each mutant is a bundled or example-robot-data URDF with a few random edits of its XML tree (an element deleted,
duplicated or renamed, an attribute deleted or set to a hostile value, a joint re-parented, a mimic added, a type
changed) or of its bytes (cut short, re-encoded, a DTD put in front). For every mutant:

- nothing but :class:`screwcli.ScrewError` escapes :func:`screwcli.load` or :func:`screwcli.analysis.validate.check`,
  and no numpy warning (overflow, invalid value) leaks;
- ``check`` and ``load`` agree: every chain ``check`` reports as checked loads, and for a random tip,
  ``load(tip=t)`` succeeds exactly when ``check(tip=t)`` checked that chain.

The seed is fixed, so a failure names a mutant that can be reproduced: ``SCREW_FUZZ_SEED`` and ``SCREW_FUZZ_N``
run another campaign (``SCREW_FUZZ_N=5000 pytest tests/test_fuzz_loader.py``).
"""

from __future__ import annotations

import copy
import functools
import os
import random

import pytest
from conftest import BUNDLED, erd
from lxml import etree

import screwcli
from screwcli.analysis import validate

pytestmark = pytest.mark.slow  # a fuzzer: many mutants per test (make test-fast leaves it out)

SOURCES = [
    str(BUNDLED / "scara.urdf"),
    str(BUNDLED / "stanford.urdf"),
    erd("ur_description/urdf/ur5_robot.urdf"),
    erd("panda_description/urdf/panda.urdf"),
    erd("solo_description/robots/solo12.urdf"),
    erd("double_pendulum_description/urdf/double_pendulum.urdf"),
]
SEED = int(os.environ.get("SCREW_FUZZ_SEED", "20261215"))
N = int(os.environ.get("SCREW_FUZZ_N", "240"))

HOSTILE = [
    "", " ", "x", "1,5", "0_5", "\u0663", "nan", "inf", "-inf", "-1e400", "1e308", "1e200", "-1e-320", "0 0 0",
    "1 2", "1 2 3 4", "1e200 0 0", "0 0 1e308", "${pi}", "$(arg x)", "1 0 nan", "  1   0   0  ", "+1 -0 .5",
    "1e+99 1e-99 0", "revolute", "spherical", "hinge", "fixed", "prismatic", "floating", "\u00e9", "a" * 300,
]
TAGS = ["joint", "link", "origin", "axis", "limit", "mimic", "parent", "child", "geometry", "robot", "visual"]


def _pick(rng, items):
    return items[rng.randrange(len(items))] if items else None


def mutate_tree(root, rng: random.Random) -> None:
    """One structure-aware edit of ``root`` in place."""
    els = [e for e in root.iter() if isinstance(e.tag, str)]
    joints = root.findall("joint")
    link_names = [e.get("name") for e in root.findall("link") if e.get("name")]
    joint_names = [e.get("name") for e in joints if e.get("name")]
    op = rng.randrange(10)
    el = _pick(rng, els[1:]) if len(els) > 1 else root
    if op == 0 and el is not root:  # delete an element
        el.getparent().remove(el)
    elif op == 1 and el is not root:  # duplicate one
        el.getparent().append(copy.deepcopy(el))
    elif op == 2:  # rename a tag (maybe into a namespace)
        el.tag = _pick(rng, TAGS + ["geometri", "{http://www.ros.org/wiki/xacro}grey", "{urn:drake}joint",
                                    "{urn:u}link", "jiont"])
    elif op == 3 and el.attrib:  # delete an attribute
        del el.attrib[_pick(rng, list(el.attrib))]
    elif op in (4, 5):  # set an attribute to a hostile value
        attr = _pick(rng, list(el.attrib) + ["xyz", "rpy", "lower", "upper", "type", "name", "link", "xzy"])
        el.set(attr, _pick(rng, HOSTILE + link_names[:3] + joint_names[:3]))
    elif op == 6 and joints:  # re-parent a joint
        j = _pick(rng, joints)
        target = j.find(_pick(rng, ["parent", "child"]))
        if target is not None and link_names:
            target.set("link", _pick(rng, link_names))
    elif op == 7 and joints:  # add or redirect a mimic
        j = _pick(rng, joints)
        for m in j.findall("mimic"):
            j.remove(m)
        etree.SubElement(j, "mimic", joint=_pick(rng, joint_names + ["nope"]),
                         multiplier=_pick(rng, ["1", "-2", "0.05", "1e300", "x"]))
    elif op == 8 and joints:  # change a type
        _pick(rng, joints).set("type", _pick(rng, ["revolute", "continuous", "prismatic", "fixed", "floating",
                                                   "planar", "spherical", "hinge", ""]))
    else:  # garbage where kinematics never looks
        link = _pick(rng, root.findall("link"))
        if link is not None:
            etree.SubElement(etree.SubElement(link, "inertial"), "mass", value=_pick(rng, HOSTILE))
            g = etree.SubElement(etree.SubElement(link, "collision"), "geometry")
            etree.SubElement(g, _pick(rng, ["plane", "capsule", "cdf", "box", "mesh"]), size=_pick(rng, HOSTILE))


def mutant(data: bytes, rng: random.Random) -> bytes:
    op = rng.randrange(12)
    if op == 0:  # cut short
        return data[: rng.randrange(1, len(data))]
    root = etree.fromstring(data, etree.XMLParser(remove_comments=True))
    for _ in range(rng.randrange(1, 4)):
        mutate_tree(root, rng)
    text = etree.tostring(root, encoding="unicode")
    if op == 1:
        return ('<?xml version="1.0" encoding="UTF-16"?>' + text).encode("utf-16")
    if op == 2:
        dtd = _pick(rng, ['<!DOCTYPE robot [<!ATTLIST joint type CDATA "revolute">]>',
                          '<!DOCTYPE robot [<!ENTITY e "x">]>', "<!DOCTYPE robot>"])
        enc = _pick(rng, ["utf-8", "utf-16"])
        return (f'<?xml version="1.0" encoding="{enc}"?>' + dtd + text).encode(enc)
    if op == 3:
        return ("\n  <?xml version='0.0'?>\n" + text).encode()
    return text.encode()


def _outcome(fn, *args, **kw):
    try:
        return fn(*args, **kw), None
    except screwcli.ScrewError as e:
        return None, e
    # anything else escapes and fails the test, with its mutant's number in the test id


@functools.cache
def _campaign():
    rng = random.Random(SEED)
    originals = [open(p, "rb").read() for p in SOURCES]
    return [(i, mutant(originals[i % len(originals)], rng), rng.random()) for i in range(N)]


@pytest.mark.filterwarnings("error::RuntimeWarning")  # no numpy overflow warning leaks either
@pytest.mark.parametrize("chunk", range(8))
def test_mutants_raise_only_screw_error_and_check_agrees_with_load(tmp_path, chunk):
    for i, data, u in _campaign():
        if i % 8 != chunk:
            continue
        path = tmp_path / f"mutant{i}.urdf"
        path.write_bytes(data)
        p = str(path)
        where = f"mutant {i} (seed {SEED})"
        chain, err = _outcome(screwcli.load, p)
        report, rerr = _outcome(validate.check, p)
        assert rerr is None, f"{where}: check raised {rerr}"  # a file that reads is always reported on
        if chain is not None:
            assert chain.n == len(chain.joint_names)
        if not report.chains_checked and report.errors and report.errors[0].code in FILE_CODES:
            assert err is not None, f"{where}: check refuses the file, load does not"
            continue
        for base, tip in report.chains_checked[:2]:
            got, e = _outcome(screwcli.load, p, base=base, tip=tip)
            assert e is None, f"{where}: check built {base}->{tip}, load says {e}"
        links = sorted({x for j in (chain.all_links if chain else ()) for x in [j]} or _links(data))
        if not links:
            continue
        tip = links[int(u * len(links))]
        got, e = _outcome(screwcli.load, p, tip=tip)
        rep, e2 = _outcome(validate.check, p, tip=tip)
        if e2 is not None:
            assert e is not None, f"{where}: check(tip={tip}) raised {e2}, load did not"
            continue
        assert (got is not None) == bool(rep.chains_checked), f"{where}: tip {tip}: load {e}, check {rep.findings}"
        if got is not None:
            assert rep.chains_checked == ((got.base, got.tip),)


FILE_CODES = {"not_xml", "doctype", "entity", "not_urdf", "xacro_file", "no_links", "no_name", "duplicate_link",
              "duplicate_joint", "no_parent_or_child", "unknown_link", "cycle", "two_parents"}


def _links(data: bytes) -> list[str]:
    try:
        root = etree.fromstring(data, etree.XMLParser(resolve_entities=False, no_network=True, recover=True))
    except Exception:
        return []
    if root is None:
        return []
    return [e.get("name") for e in root.iter("link") if e.get("name")]
