"""The layers of the design card, checked on the source: no module imports from a layer above its own."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "screwcli"

# The folders are the layers, lower number = lower layer; the few top-level modules are the ground floor.
# The kinematics layer works on arrays only (the POE engine, measures, subproblems, numeric IK), so the model
# (reading a URDF into a Chain) sits above it and calls it; the analyses take a Chain.
LAYERS = {
    "errors": 0, "constants": 0, "_array": 0, "_parallel": 0, "_deferred": 0,
    "lie": 1,
    "kinematics": 2,
    "model": 3,
    "analysis": 4,
    "cli": 5, "__main__": 5,
}


def _layer(module: str) -> int:
    return LAYERS[module.split(".")[0]]


def _imports(path: Path) -> set[str]:
    """The folders (or top-level modules) of screwcli that ``path`` imports (``cli.render`` -> ``cli``)."""
    rel = path.relative_to(PACKAGE).with_suffix("")
    here = list(rel.parts[:-1])
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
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
