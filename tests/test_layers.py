"""The layers of the design card, checked on the source: no module imports from a layer above its own."""

from __future__ import annotations

import ast
import functools
import re
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "screwcli"

# The folders are the layers, lower number = lower layer; the few top-level modules are the ground floor.
# The kinematics layer works on arrays only (the POE engine, measures, subproblems, numeric IK), so the model
# (reading a URDF into a Chain) sits above it and calls it; the analyses take a Chain. The visual model (meshes,
# through yourdfpy and trimesh) sits above them all, so nothing kinematic can reach it.
LAYERS = {
    "errors": 0, "constants": 0, "_array": 0, "_parallel": 0, "_deferred": 0, "_interrupts": 0,
    "lie": 1,
    "kinematics": 2,
    "model": 3,
    "analysis": 4,
    "visual": 5,
    "cli": 6, "__main__": 6,
}


@functools.cache
def _nodes(path: Path) -> tuple[ast.AST, ...]:
    """The import statements and string constants of ``path`` (what the tests below read), anywhere in it: the
    file parsed and walked once for all the tests that read it (a walk of every node is most of their time)."""
    return tuple(node for node in ast.walk(ast.parse(path.read_text()))
                 if isinstance(node, (ast.Import, ast.ImportFrom, ast.Constant)))


def _layer(module: str) -> int:
    return LAYERS[module.split(".")[0]]


def _imports(path: Path) -> set[str]:
    """The folders (or top-level modules) of screwcli that ``path`` imports (``cli.render`` -> ``cli``)."""
    rel = path.relative_to(PACKAGE).with_suffix("")
    here = list(rel.parts[:-1])
    found = set()
    for node in _nodes(path):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - (node.level - 1)] if node.level > 1 else here
                parts = base + (node.module.split(".") if node.module else [])
                if parts:
                    found.add(parts[0])
                else:  # from . import so3, se3
                    found.update(alias.name for alias in node.names)
            elif node.module and node.module.startswith("screwcli"):
                rest = node.module.split(".")[1:]
                found.update([rest[0]] if rest else [alias.name for alias in node.names])
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("screwcli."):
                    found.add(alias.name.split(".")[1])
    return {m for m in found if m in LAYERS or m == "__version__"} - {"__version__"}


SOURCES = sorted(p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py" or p.parent != PACKAGE)


def test_every_module_has_a_layer():
    names = {p.relative_to(PACKAGE).parts[0].removesuffix(".py") for p in SOURCES}
    assert names <= set(LAYERS), names - set(LAYERS)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_import_from_a_layer_above(path):
    own = _layer(path.relative_to(PACKAGE).parts[0].removesuffix(".py"))
    above = {m for m in _imports(path) if _layer(m) > own}
    assert not above, f"{path.name} (layer {own}) imports {above} from above"


def test_the_library_never_imports_the_cli():
    for path in SOURCES:  # __main__.py is the console script's entry into the CLI, not library
        if path.relative_to(PACKAGE).parts[0] not in ("cli", "__main__.py"):
            assert "cli" not in _imports(path), path


def test_constants_need_no_numpy():
    """The command line reads its choices from screwcli.constants before numpy is imported."""
    code = "import sys, screwcli.constants as c; assert c.FRAMES and 'numpy' not in sys.modules, sorted(sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True)


# ---------------------------------------------------------------------------------------------- circles, names
def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _graph() -> dict[str, set[str]]:
    """Module -> the screwcli modules it imports, anywhere in it (deferred imports in functions too).

    ``from .a import b`` is an edge to ``a.b`` when that is a module, else to ``a``; the parent packages that
    Python imports on the way are not edges (they are not what the module asked for).
    """
    graph = {}
    for name, path in MODULES.items():
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        found = set()
        for node in _nodes(path):
            if isinstance(node, ast.ImportFrom):
                target = node.module or ""
                if node.level:
                    base = package[: len(package) - (node.level - 1)]
                    target = ".".join(base + (target.split(".") if target else []))
                found.update(f"{target}.{a.name}" if f"{target}.{a.name}" in MODULES else target for a in node.names)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
        graph[name] = {m for m in found if m in MODULES and m != name}
    return graph


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_circle_finder_finds_circles():
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _circles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_deferred_and_submodule_imports():
    graph = _graph()
    assert "screwcli.cli.render.picture" in graph["screwcli.cli.commands.draw"]  # inside a function
    assert "screwcli.analysis.scan" in graph["screwcli.cli.commands.scan"]  # from ...analysis import scan


def test_no_import_circles():
    assert _circles(_graph()) == []


def test_no_module_name_twice():
    """A module's name is unique in the package, so ``scan`` means one thing; the exception is a command module
    (cli/commands/), which carries its command's name and may share it with the library module it calls
    (``commands.scan`` calls ``analysis.scan``): only the group imports it, by the command's name."""
    names: dict[str, list[str]] = {}
    for name, path in MODULES.items():
        if path.name != "__init__.py" and path.parent != PACKAGE / "cli" / "commands":
            names.setdefault(path.stem, []).append(name)
    assert {k: v for k, v in names.items() if len(v) > 1} == {}


def _heavy_imports(path: Path) -> set[str]:
    """yourdfpy or trimesh, imported by ``path``: an import statement, importlib, or a deferred(...) name."""
    found = set()
    for node in _nodes(path):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names = [node.module]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            names = [node.value]  # importlib.import_module("trimesh"), deferred("yourdfpy")
        found.update(n.split(".")[0] for n in names if n.split(".")[0] in ("yourdfpy", "trimesh"))
    return found


def test_only_the_visual_layer_imports_yourdfpy_or_trimesh():
    importers = {str(p.relative_to(PACKAGE)) for p in SOURCES if _heavy_imports(p)}
    assert importers and all(p.startswith("visual/") for p in importers), importers


# Where an import of a module named test_* could be: the keyword and the name on one logical line (only a
# backslash continues an import's module names); a file without one is not parsed (they all were: 1 s).
_MAYBE_TEST_IMPORT = re.compile(r"\b(?:import|from)\b(?:[^\n\\]|\\.|\\\n)*?\btest_")


def test_the_prefilter_sees_every_way_to_import_a_test_module():
    for code in ("import test_a", "import os, tests.test_a as t", "from test_a import b",
                 "from tests.test_a import (\n b)", "if x: import test_a", "x = 1; import test_a",
                 "import os, \\\n    test_a", "from \\\n test_a import b"):
        assert _MAYBE_TEST_IMPORT.search(code), code
        tree = ast.parse(code)
        assert any(isinstance(n, (ast.Import, ast.ImportFrom)) for n in ast.walk(tree)), code
    assert not _MAYBE_TEST_IMPORT.search("import os\ndef test_a():\n    from screwcli import so3")


def test_no_test_module_imports_another():
    """Shared test code lives in conftest.py and the helper modules beside it (helpers, tree_oracle, ...), never
    in a test module: a test module is collected for its tests, and importing one runs (and couples) them."""
    tests = Path(__file__).resolve().parent
    offenders = {}
    for path in sorted(tests.rglob("*.py")):
        if not _MAYBE_TEST_IMPORT.search(path.read_text()):
            continue
        for node in _nodes(path):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level else [])
            bad = [n for n in names if n.split(".")[-1].startswith("test_")]
            if bad:
                offenders.setdefault(str(path.relative_to(tests)), []).extend(bad)
    assert offenders == {}, offenders
