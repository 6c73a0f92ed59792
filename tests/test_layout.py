"""The house's import directions (issue 10): the core never imports the workflow layer, and no
two files, nor two folders of the workflow layer, import each other (lazy imports included)."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "src" / "optocell"
WORKFLOW = ("specs", "io", "fit", "batch", "plot", "cli", "analysis", "reproduce", "maps")


def _module_of(rel: str) -> str:
    return rel[:-3].replace("/", ".").removesuffix(".__init__")


def _graph() -> dict:
    """``{file: {files it imports}}`` over src/optocell, paths relative to the package."""
    files = {p.relative_to(PKG).as_posix() for p in PKG.rglob("*.py")}
    by_module = {_module_of(f): f for f in files}
    graph = {}
    for f in files:
        here = _module_of(f).split(".")
        package = here if f.endswith("__init__.py") else here[:-1]
        deps = set()
        for node in ast.walk(ast.parse((PKG / f).read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
                # ``from . import table``: the module table, not the package's __init__
                targets = ([mod] if node.module else []) + [f"{mod}.{a.name}" for a in node.names]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("optocell"):
                mod = node.module.removeprefix("optocell").lstrip(".")
                targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                t = t.strip(".")
                if t in by_module and by_module[t] != f:
                    deps.add(by_module[t])
        graph[f] = deps
    return graph


def _area(f: str) -> str:
    head = f.split("/")[0]
    return head if head in WORKFLOW else "core"


def test_core_never_imports_the_workflow_layer():
    bad = {f: sorted(d for d in deps if _area(d) != "core") for f, deps in _graph().items()
           if _area(f) == "core" and f not in ("__init__.py", "__main__.py")}
    assert not {f: d for f, d in bad.items() if d}


def test_no_two_files_import_each_other():
    g = _graph()
    pairs = {frozenset({a, b}) for a, deps in g.items() for b in deps if a in g.get(b, ())}
    assert not pairs, sorted(map(sorted, pairs))


def test_workflow_folders_import_one_way():
    g = _graph()
    arrows = {(_area(a), _area(b)) for a, deps in g.items() for b in deps
              if _area(a) != _area(b) and a not in ("__init__.py", "__main__.py")}
    both = sorted({tuple(sorted(p)) for p in arrows if p[::-1] in arrows})
    assert not both, both
    # the order today: cli > batch > specs > fit > io, analysis above io; the core below all
    assert ("specs", "batch") not in arrows and ("fit", "specs") not in arrows and ("io", "specs") not in arrows
    # reproduce (issue 23) sits just below cli: it may use specs, fit, analysis, io and plot; only cli imports it
    assert {a for a, b in arrows if b == "reproduce"} <= {"cli"}, sorted(arrows)
    # maps (issue 18): cli > batch > maps > specs > fit > io (maps may import specs, fit, io)
    assert not {(low, "maps") for low in ("specs", "fit", "io")} & arrows
