"""The README and docs/ as a reader meets them: short, linked, never repeating themselves, and in step with the code.

- docs/design.md's layout is drawn from the code (each folder's and module's docstring summary);
  ``python tests/test_docs.py --write`` redraws it after a module is added, moved or re-described.
- docs/cli.md names every option of every command, and no option that does not exist.
"""

from __future__ import annotations

import ast
import functools
import io
import re
import sys
import tokenize
from pathlib import Path

import click
import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGE = REPO / "screwcli"
DESIGN = REPO / "docs" / "design.md"
BEGIN, END = "<!-- layout: drawn by tests/test_docs.py -->", "<!-- /layout -->"
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]


def _docstring(text: str) -> str:
    """The module docstring of the source ``text``, as ``ast.get_docstring`` reads it, without parsing the whole
    module when the file opens with a string alone on its logical line (what every module does; parsing all of
    them was most of this file's time)."""
    tokens = (t for t in tokenize.generate_tokens(io.StringIO(text).readline)
              if t.type not in (tokenize.COMMENT, tokenize.NL, tokenize.ENCODING))
    first, after = next(tokens, None), next(tokens, None)
    if first is None or first.type != tokenize.STRING or after is None or after.type != tokenize.NEWLINE:
        return ast.get_docstring(ast.parse(text)) or ""  # anything else: the whole module, to be sure
    return ast.get_docstring(ast.parse(first.string)) or ""


def test_the_docstring_reader_is_asts():
    for text in ('"""One.\n\n    Two."""\nx = 1\n', '# c\n\n"a" "b"\n', 'x = 1\n"not a docstring"\n', "",
                 "'Lone.'", 'f"no {1}"\n', '"""A."""; x = 1\n', '(\n"p")\n', 'b"bytes"\n'):
        assert _docstring(text) == (ast.get_docstring(ast.parse(text)) or ""), text


@functools.cache  # two tests read every module's
def _summary(path: Path) -> str:
    """The docstring's first sentence, without reST markup (a period after "sec", "ch", "eq" or "e.g" goes on)."""
    doc = _docstring(path.read_text(encoding="utf-8"))
    first = " ".join(doc.split("\n\n", 1)[0].split())
    m = re.search(r"(?<!\bsec)(?<!\bch)(?<!\beq)(?<!e\.g)(?<!i\.e)\.(\s|$)", first)
    first = first[: m.start()] if m else first
    return re.sub(r":(?:func|class|mod|data|meth):`~?([^`]+)`", r"\1", first).replace("``", "").rstrip(".:")


def _row(indent: str, name: str, summary: str, width: int = 116) -> list[str]:
    """One entry of the tree, its summary wrapped under itself."""
    pad = " " * 24
    words, rows, line = summary.split(), [], f"{indent}{name}".ljust(24)
    for word in words:
        if len(line) + 1 + len(word) > width and line.strip() != f"{indent}{name}".strip():
            rows.append(line.rstrip())
            line = pad
        line += ("" if line.endswith(" ") else " ") + word
    return [*rows, line.rstrip()]


def layout() -> str:
    """The tree of screwcli/: every folder and module with its summary, folders in the order of their layers."""
    lines = []

    def walk(folder: Path, depth: int) -> None:
        modules = sorted(p for p in folder.glob("*.py") if p.name != "__init__.py")
        folders = sorted(p for p in folder.iterdir() if p.is_dir() and (p / "__init__.py").exists())
        for path in modules:
            lines.extend(_row("  " * depth, path.name, _summary(path)))
        for sub in folders:
            lines.extend(_row("  " * depth, sub.name + "/", _summary(sub / "__init__.py")))
            walk(sub, depth + 1)

    lines.extend(_row("", "screwcli/", _summary(PACKAGE / "__init__.py")))
    walk(PACKAGE, 1)
    return "```\n" + "\n".join(lines) + "\n```"


def _drawn() -> str:
    text = DESIGN.read_text(encoding="utf-8")
    assert BEGIN in text and END in text, f"docs/design.md lost its markers {BEGIN} ... {END}"
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip()


def test_the_layout_in_design_md_is_drawn_from_the_code():
    assert _drawn() == layout(), "the layout changed: run `python tests/test_docs.py --write` and commit docs/design.md"


def test_every_module_says_what_it_is_for():
    missing = [str(p.relative_to(REPO)) for p in PACKAGE.rglob("*.py") if not _summary(p)]
    assert not missing, missing


def test_the_readme_is_short():
    lines = (REPO / "README.md").read_text(encoding="utf-8").count("\n")
    assert lines <= 200, f"README.md has {lines} lines: the reference belongs in docs/"


def test_every_relative_link_and_picture_exists():
    bad = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text) + re.findall(r'<img src="([^"]+)"', text)
        for target in targets:
            if "://" not in target and not (page.parent / target).exists():
                bad.append(f"{page.relative_to(REPO)} -> {target}")
    assert not bad, bad


def _paragraphs(page: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)  # examples may repeat
    return [" ".join(p.split()) for p in text.split("\n\n") if len(" ".join(p.split())) >= 160]


def test_nothing_is_said_in_two_places():
    seen: dict[str, Path] = {}
    twice = []
    for page in PAGES:
        for paragraph in _paragraphs(page):
            if paragraph in seen and seen[paragraph] != page:
                twice.append(f"{seen[paragraph].name} and {page.name}: {paragraph[:80]}...")
            seen.setdefault(paragraph, page)
    assert not twice, twice


def _commands() -> dict[str, click.Command]:
    from screwcli.cli import cli

    ctx = click.Context(cli)
    return {name: cli.get_command(ctx, name) for name in cli.list_commands(ctx)}


def _flags(command: click.Command) -> set[str]:
    return {opt for p in command.params if isinstance(p, click.Option) for opt in p.opts if opt.startswith("--")}


CLI_MD = REPO / "docs" / "cli.md"


@pytest.mark.parametrize("name", sorted(_commands()))
def test_cli_md_documents_every_option_of(name):
    text = CLI_MD.read_text(encoding="utf-8")
    assert f"screw {name}" in text
    missing = sorted(f for f in _flags(_commands()[name]) if not re.search(rf"`{re.escape(f)}\b", text))
    assert not missing, f"docs/cli.md does not mention {missing} of `screw {name}` (write them in `backquotes`)"


def test_cli_md_names_no_option_that_does_not_exist():
    known = {"--help", "--version", "--debug"}.union(*(_flags(c) for c in _commands().values()))
    named = set(re.findall(r"`(--[a-z][a-z0-9-]*)", CLI_MD.read_text(encoding="utf-8")))
    assert not named - known, f"docs/cli.md names options no command has: {sorted(named - known)}"


if __name__ == "__main__":  # python tests/test_docs.py --write: redraw the layout in docs/design.md
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/test_docs.py --write")
    sys.path.insert(0, str(REPO))
    text = DESIGN.read_text(encoding="utf-8")
    head, rest = text.split(BEGIN, 1)
    DESIGN.write_text(f"{head}{BEGIN}\n{layout()}\n{END}{rest.split(END, 1)[1]}", encoding="utf-8")
    print("docs/design.md: layout redrawn")
