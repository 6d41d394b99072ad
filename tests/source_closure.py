"""The files a cache key's source digest must cover: those reached by ``from fmireach... import`` from some starts."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "fmireach"


def _module_file(module: str) -> Path:
    path = ROOT.joinpath(*module.split(".")[1:])
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


def uncovered(sources, starts) -> list[str]:
    """Return the files under fmireach/ that ``starts`` (paths relative to it) import, directly or not, and that
    ``sources`` (names as a cache's digest lists them: files, or folders for all their files) leave out."""
    covered = set()
    for name in sources:
        path = ROOT / name
        covered |= set(path.rglob("*.py")) if path.is_dir() else {path}
    todo, seen = [ROOT / s for s in starts], set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "fmireach":
                if node.module != "fmireach":
                    todo.append(_module_file(node.module))
                todo += [f for a in node.names if (f := _module_file(f"{node.module}.{a.name}")).is_file()]
    return sorted(p.relative_to(ROOT).as_posix() for p in seen - covered)
