"""Robot names: the table in robots/robots.toml, its files and tips, and how ROBOT resolves."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from lxml import etree

from screwcli.errors import ScrewError
from screwcli.model import robots

ENTRIES = robots.entries()
BY_NAME = {e.name: e for e in ENTRIES}
ERD = robots.example_robot_data_dir()
needs_erd = pytest.mark.skipif(ERD is None, reason="example-robot-data is not installed")


def _tree(path: Path):
    """The ``<robot>`` element of a URDF, parsed with entities off (these are files we ship or install)."""
    parser = etree.XMLParser(resolve_entities=False, no_network=True, remove_comments=True)
    return etree.parse(str(path), parser).getroot()


def _table_rows():
    return robots._rows()


# ---------------------------------------------------------------------------------------------- the table
def test_names_are_short_lowercase_identifiers():
    for row in _table_rows():
        assert re.fullmatch(r"[a-z][a-z0-9_]*", row.name), row.name
        assert len(row.name) <= 32, row.name


def test_names_are_unique_and_each_file_has_one_name():
    rows = _table_rows()
    names = [r.name for r in rows]
    assert len(names) == len(set(names))
    files = [(r.source, r.relpath) for r in rows]
    duplicates = {f for f in files if files.count(f) > 1}
    assert not duplicates, f"files with several names: {duplicates}"


def test_every_row_has_a_description_and_a_known_source():
    for row in _table_rows():
        assert row.source in robots.SOURCES
        assert row.description and "\n" not in row.description, row.name


def test_bundled_robots_come_first():
    sources = [e.source for e in ENTRIES]
    assert sources == sorted(sources, key=robots.SOURCES.index)
    assert [e.name for e in ENTRIES[:5]] == ["scara", "elbow", "stanford", "planar_2r", "collinear_2r"]


def test_every_bundled_file_exists():
    for row in _table_rows():
        if row.source == robots.BUNDLED:
            assert (robots.robots_dir() / row.relpath).is_file(), row.name
            assert row.name in BY_NAME


@needs_erd
def test_every_example_robot_data_file_exists():
    missing = [r.name for r in _table_rows() if r.source == robots.EXAMPLE_ROBOT_DATA and r.name not in BY_NAME]
    assert not missing, f"names whose example-robot-data file is gone: {missing}"


@needs_erd
def test_every_example_robot_data_urdf_has_exactly_one_name():
    """A release that adds, renames or removes a URDF makes this fail, so the table keeps up."""
    on_disk = {p.relative_to(ERD).as_posix() for p in ERD.rglob("*.urdf")}
    named = [r.relpath for r in _table_rows() if r.source == robots.EXAMPLE_ROBOT_DATA]
    skipped = set(robots.ignored())
    assert not (set(named) & skipped), "a file is both named and ignored"
    assert sorted(on_disk - set(named) - skipped) == [], "URDFs without a name: add them to robots/robots.toml"
    assert sorted(set(named) - on_disk) == []
    assert len(named) == len(set(named))


@needs_erd
def test_ignored_files_are_still_unusable():
    """An ignored file that a release fixes should get a name instead."""
    for rel, reason in robots.ignored().items():
        assert reason
        path = ERD / rel
        if path.exists():
            assert _tree(path).findall("link") == [], f"{rel} now has links: give it a name"


@pytest.mark.parametrize("entry", ENTRIES, ids=[e.name for e in ENTRIES])
def test_every_tip_is_a_link_on_a_chain_from_the_root(entry):
    root = _tree(entry.path)
    assert root.tag == "robot"
    if entry.tip is None:
        return
    links = {link.get("name") for link in root.findall("link")}
    assert entry.tip in links, f"{entry.name}: no link {entry.tip!r} in {entry.path}"
    parent_joint = {j.find("child").get("link"): j for j in root.findall("joint")}
    # Walk from the tip to the root: every step a joint the chain can use, at least one of them moving.
    kinds, link, seen = [], entry.tip, set()
    while link in parent_joint:
        assert link not in seen, f"{entry.name}: a loop through {link}"
        seen.add(link)
        joint = parent_joint[link]
        kinds.append(joint.get("type"))
        link = joint.find("parent").get("link")
    assert link in links and link not in parent_joint
    assert not {"floating", "planar"} & set(kinds), f"{entry.name}: the chain to {entry.tip} crosses {kinds}"
    assert {"revolute", "continuous", "prismatic"} & set(kinds), f"{entry.name}: nothing moves up to {entry.tip}"


def test_textbook_table_agrees_with_textbook_oracles():
    from textbook import ROBOTS

    for name, tb in ROBOTS.items():
        entry = BY_NAME[name]
        assert entry.source == robots.BUNDLED
        assert entry.path == robots.robots_dir() / tb.urdf
        assert entry.tip == tb.tip


# ---------------------------------------------------------------------------------------------- lookups
def test_lookup_by_name_and_case():
    assert robots.lookup("scara").path.name == "scara.urdf"
    assert robots.lookup("SCARA") == robots.lookup("scara")
    assert robots.lookup("no_such_robot") is None


@needs_erd
def test_lookup_example_robot_data():
    panda = robots.lookup("panda")
    assert panda.source == robots.EXAMPLE_ROBOT_DATA
    assert panda.tip == "panda_hand"
    assert panda.path == ERD / "panda_description" / "urdf" / "panda.urdf"
    assert robots.lookup("ur5").path.name == "ur5_robot.urdf"
    assert robots.lookup("ur5_limited").path.name == "ur5_joint_limited_robot.urdf"


def test_close_matches():
    assert robots.close_matches("scra")[0] == "scara"
    assert "planar_2r" in robots.close_matches("planar")
    assert robots.close_matches("qqqqqqqq") == []


def test_robots_dir_holds_the_table_and_erd_dir_is_the_cmeel_layout():
    assert (robots.robots_dir() / robots.TABLE).is_file()
    if ERD is not None:
        assert ERD.parts[-4:] == ("cmeel.prefix", "share", "example-robot-data", "robots")


# ---------------------------------------------------------------------------------------------- resolve
def test_resolve_a_name():
    path, entry = robots.resolve("elbow")
    assert path == robots.robots_dir() / "elbow.urdf"
    assert entry.name == "elbow" and entry.tip == "tool"


def test_resolve_one_of_our_paths_finds_its_entry():
    path, entry = robots.resolve(str(robots.robots_dir() / "stanford.urdf"))
    assert path.is_file()
    assert entry is not None and entry.name == "stanford"


def test_resolve_a_foreign_path(tmp_path):
    urdf = tmp_path / "mine.urdf"
    urdf.write_text('<robot name="mine"><link name="a"/></robot>')
    assert robots.resolve(urdf) == (urdf, None)
    assert robots.resolve(str(urdf)) == (urdf, None)


def test_an_existing_file_wins_over_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("scara").write_text('<robot name="not_the_scara"><link name="a"/></robot>')
    path, entry = robots.resolve("scara")
    assert path == Path("scara") and entry is None


def test_resolve_a_typo_suggests_close_names():
    with pytest.raises(ScrewError) as e:
        robots.resolve("scra")
    message = str(e.value)
    assert message == "no such file or robot name 'scra'; did you mean scara? (screw robots lists the names)"


@needs_erd
def test_resolve_pnda():
    with pytest.raises(ScrewError, match=r"^no such file or robot name 'pnda'; did you mean panda\b"):
        robots.resolve("pnda")


def test_resolve_without_any_close_name():
    with pytest.raises(ScrewError) as e:
        robots.resolve("qqqqqqqq")
    assert str(e.value) == "no such file or robot name 'qqqqqqqq' (screw robots lists the names)"


def test_resolve_a_missing_path():
    with pytest.raises(ScrewError, match=r"^no such file 'nowhere/robot\.urdf'$"):
        robots.resolve("nowhere/robot.urdf")


def test_resolve_a_directory(tmp_path):
    with pytest.raises(ScrewError, match="is a directory, not a URDF file"):
        robots.resolve(tmp_path)


def test_every_message_is_one_line(tmp_path):
    for robot in ("pnda", "qqqqqqqq", "nowhere/robot.urdf", str(tmp_path)):
        with pytest.raises(ScrewError) as e:
            robots.resolve(robot)
        assert "\n" not in str(e.value)


def test_a_name_without_example_robot_data_says_what_to_install(monkeypatch):
    monkeypatch.setattr(robots, "example_robot_data_dir", lambda: None)
    assert all(e.source == robots.BUNDLED for e in robots.entries())
    assert robots.lookup("panda") is None
    with pytest.raises(ScrewError, match="example-robot-data, which is not installed: pip install example-robot-data"):
        robots.resolve("panda")


# ---------------------------------------------------------------------------------------------- cheapness
def test_names_need_neither_numpy_nor_yourdfpy():
    """``screw robots`` and name resolution must stay fast: no heavy imports, no URDF parsing."""
    code = (
        "import sys; from screwcli.model import robots; robots.entries(); robots.resolve('scara');\n"
        "heavy = [m for m in ('numpy', 'yourdfpy', 'lxml', 'trimesh') if m in sys.modules]\n"
        "assert not heavy, heavy"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parent.parent)
