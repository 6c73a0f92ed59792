"""Structure counts of ``src/optocell`` (the note of issue 21 quotes them before and after).

Run from a checkout: ``python scripts/structure.py [SRC_DIR]``. It reads imports as text (lazy
imports inside functions included) and prints: modules and packages, import layers (the longest
chain of the package/module import graph, the core's flat modules counted one by one), file
circles (strongly connected groups), imports pointing back up (against the documented order
``cli > reproduce, batch > maps > specs > fit > io`` and core below all), modules with
``__all__``, functions longer than 60 lines, and re-export lines (comments naming moved code).
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

WORKFLOW = ("cli", "reproduce", "batch", "maps", "analysis", "specs", "fit", "plot", "io")
#: allowed direction: a workflow package may import those ranked lower (and the core)
RANK = {"cli": 9, "reproduce": 8, "batch": 7, "maps": 6, "analysis": 5, "specs": 5, "fit": 4,
        "plot": 3, "io": 2, "core": 0}


def module_of(rel: str) -> str:
    return rel[:-3].replace("/", ".").removesuffix(".__init__")


def graph(pkg: Path) -> dict[str, set[str]]:
    files = {p.relative_to(pkg).as_posix() for p in pkg.rglob("*.py")}
    by_module = {module_of(f): f for f in files}
    out = {}
    for f in files:
        here = module_of(f).split(".")
        package = here if f.endswith("__init__.py") else here[:-1]
        deps = set()
        for node in ast.walk(ast.parse((pkg / f).read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
                targets = ([mod] if node.module else []) + [f"{mod}.{a.name}" for a in node.names]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("optocell"):
                mod = node.module.removeprefix("optocell").lstrip(".")
                targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name.removeprefix("optocell").lstrip(".") for a in node.names
                           if a.name.startswith("optocell.")]
            else:
                continue
            for t in targets:
                t = t.strip(".")
                if t in by_module and by_module[t] != f:
                    deps.add(by_module[t])
        out[f] = deps
    return out


def area(f: str) -> str:
    head = f.split("/")[0]
    return head if head in WORKFLOW else "core"


def circles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected groups of more than one file (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v, counter=[0]):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    sys.setrecursionlimit(10000)
    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def layers(g: dict[str, set[str]]) -> int:
    """Longest import chain over units (a workflow package is one unit, a core module one)."""
    unit = lambda f: area(f) if area(f) != "core" else f  # noqa: E731
    ug: dict[str, set[str]] = {}
    for a, deps in g.items():
        if a in ("__init__.py", "__main__.py"):
            continue
        ug.setdefault(unit(a), set()).update(unit(b) for b in deps if unit(b) != unit(a)
                                             and b not in ("__init__.py", "__main__.py"))
    depth: dict[str, int] = {}

    def d(u, seen=()):
        if u in depth:
            return depth[u]
        if u in seen:
            return 0
        depth[u] = 1 + max((d(w, seen + (u,)) for w in ug.get(u, ())), default=0)
        return depth[u]

    return max(d(u) for u in ug)


def back_up(g: dict[str, set[str]]) -> list[tuple[str, str]]:
    bad = []
    for a, deps in g.items():
        if a in ("__init__.py", "__main__.py"):
            continue
        for b in deps:
            ra, rb = RANK[area(a)], RANK[area(b)]
            if area(a) != area(b) and rb >= ra:
                bad.append((a, b))
    return sorted(bad)


def long_functions(pkg: Path, limit: int = 60) -> list[str]:
    out = []
    for p in sorted(pkg.rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > limit:
                    out.append(f"{p.relative_to(pkg)}:{node.name} ({n} lines)")
    return out


def main(argv: list[str]) -> int:
    pkg = Path(argv[1] if len(argv) > 1 else "src/optocell").resolve()
    g = graph(pkg)
    files = sorted(g)
    packages = sorted({f.split("/")[0] for f in files if "/" in f})
    with_all = [f for f in files if re.search(r"^__all__\s*[:=]", (pkg / f).read_text(encoding="utf-8"), re.M)]
    reexport = [f"{f}:{i}" for f in files
                for i, line in enumerate((pkg / f).read_text(encoding="utf-8").splitlines(), 1)
                if re.search(r"re-export|former name|home was here|their home", line, re.I)]
    print(f"modules (.py files)        {len(files)}  ({len(files) - sum('/' in f for f in files)} core/top-level, "
          f"{len(packages)} packages: {', '.join(packages)})")
    print(f"import layers              {layers(g)}")
    cyc = circles(g)
    print(f"import circles             {len(cyc)}" + "".join(f"\n    {' <-> '.join(c)}" for c in cyc))
    up = back_up(g)
    print(f"imports pointing back up   {len(up)}" + "".join(f"\n    {a} -> {b}" for a, b in up))
    print(f"modules with __all__       {len(with_all)} of {len(files)}")
    print(f"re-export lines            {len(reexport)}" + "".join(f"\n    {r}" for r in reexport))
    lf = long_functions(pkg)
    print(f"functions over 60 lines    {len(lf)}" + "".join(f"\n    {x}" for x in lf))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
