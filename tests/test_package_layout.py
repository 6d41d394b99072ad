"""The README's Layout table is the import order of the code: a package imports only those below it."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).parents[1]
PACKAGE = ROOT / "fmireach"


def _layers() -> list[list[str]]:
    """Return the rows of the README's Layout table, top first, each the paths it names (``fmireach/reach``)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    table = [line for line in section.splitlines() if line.startswith("|")]
    rows = []
    for line in table[2:]:
        first = line.split("|")[1]
        names = re.findall(r"`([^`]+)`", first)
        rows.append([n if n.startswith("fmireach/") else f"fmireach/{n}" for n in names])
    return rows


def _unit(module: str) -> str:
    """Return the path of the package or top-level module that holds ``module`` (``fmireach.reach.x`` -> ``fmireach/reach``)."""
    parts = module.split(".")
    if len(parts) == 1:
        return "fmireach/__init__.py"
    return f"fmireach/{parts[1]}" + ("" if (PACKAGE / parts[1]).is_dir() else ".py")


def _imports() -> dict[str, set[str]]:
    """Return, per unit of the package, the other units its code imports (module level and inside functions)."""
    found: dict[str, set[str]] = {}
    for path in PACKAGE.rglob("*.py"):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                # ``from fmireach import cache`` imports the module fmireach/cache.py, not the package's API
                targets |= ({f"fmireach.{a.name}" for a in node.names} if node.module == "fmireach" else {node.module})
        unit = _unit(module)
        found.setdefault(unit, set()).update(_unit(t) for t in targets if t.split(".")[0] == "fmireach")
        found[unit].discard(unit)
    return found


def test_every_package_is_in_the_layout_table():
    listed = {p for row in _layers() for p in row}
    units = {_unit(".".join(p.relative_to(ROOT).with_suffix("").parts)) for p in PACKAGE.rglob("*.py")}
    assert units <= listed, f"not in the README's Layout table: {sorted(units - listed)}"


def test_imports_run_down_the_layout_table():
    rank = {p: i for i, row in enumerate(_layers()) for p in row}
    upward = sorted(f"{unit} imports {target}" for unit, targets in _imports().items() for target in targets
                    if rank[target] <= rank[unit] and target != unit)
    assert upward == [], "imports that do not run down the README's Layout table:\n" + "\n".join(upward)


def test_test_modules_have_unique_names():
    """pytest imports test modules by their basename (the folders are not packages): two alike fail collection."""
    names = {}
    for path in sorted((ROOT / "tests").rglob("*.py")):
        if path.name != "conftest.py" and "__pycache__" not in path.parts:
            names.setdefault(path.name, []).append(str(path.relative_to(ROOT)))
    assert {n: p for n, p in names.items() if len(p) > 1} == {}
