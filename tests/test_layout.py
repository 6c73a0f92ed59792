"""The house's import directions (issue 10): the core never imports the workflow layer, and no
two files, nor two folders of the workflow layer, import each other (lazy imports included)."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "src" / "optocell"
WORKFLOW = ("specs", "io", "fit", "batch", "plot", "cli", "analysis", "reproduce", "maps")


def _structure():
    """``scripts/structure.py`` (the structure counts of the issue-21 note): one import graph for both."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("structure", PKG.parents[1] / "scripts" / "structure.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _module_of(rel: str) -> str:
    return _structure().module_of(rel)


def _graph() -> dict:
    """``{file: {files it imports}}`` over src/optocell, paths relative to the package (lazy
    imports included)."""
    return _structure().graph(PKG)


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
    # issue 21: specs and fit are side by side (the specs read presets from the core; the fit layer
    # takes a FitProblem as plain data and is passed in where the specs need it: a decay fit)
    assert ("specs", "fit") not in arrows, sorted(a for a, deps in g.items() for b in deps
                                                  if _area(a) == "specs" and _area(b) == "fit")
    # reproduce (issue 23) sits just below cli: it may use specs, fit, analysis, io and plot; only cli imports it
    assert {a for a, b in arrows if b == "reproduce"} <= {"cli"}, sorted(arrows)
    # maps (issue 18): cli > batch > maps > specs > fit > io (maps may import specs, fit, io)
    assert not {(low, "maps") for low in ("specs", "fit", "io")} & arrows


# -- public surfaces (issue 21 item 5) ----------------------------------------------------------
#: modules whose ``__all__`` another helper adds this round (issue 21 item 3 rewrites them); an
#: entry must go once the module defines ``__all__`` (checked below)
ALL_PENDING: set = set()


def _tree(f: str) -> ast.Module:
    return ast.parse((PKG / f).read_text(encoding="utf-8"))


def _dunder_all(tree: ast.Module):
    """The names of a module's ``__all__`` (a literal list/tuple, or ``sorted(<dict>)`` of a
    module-level dict literal), or None if it has none."""
    consts = {}
    for node in tree.body:
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if isinstance(t, ast.Name):
                    consts[t.id] = node.value
    value = consts.get("__all__")
    if value is None:
        return None
    if isinstance(value, ast.Call) and getattr(value.func, "id", "") == "sorted" and isinstance(value.args[0], ast.Name):
        value = consts[value.args[0].id]
    if isinstance(value, ast.Dict):
        return {k.value for k in value.keys}
    names = set()
    for e in value.elts:  # a literal, or *TABLE (the keys of a module-level dict)
        names |= {k.value for k in consts[e.value.id].keys} if isinstance(e, ast.Starred) else {e.value}
    return names


def _public_files() -> list:
    return sorted(p.relative_to(PKG).as_posix() for p in PKG.rglob("*.py")
                  if not p.name.startswith("_") or p.name == "__init__.py")


def test_every_public_module_defines_all():
    missing = [f for f in _public_files() if f not in ALL_PENDING and _dunder_all(_tree(f)) is None]
    assert not missing, missing
    # a module's __all__ names its own definitions (only a package __init__ offers others')
    foreign = {f: sorted(names - _defined_names(_tree(f))) for f in _public_files() if not f.endswith("__init__.py")
               and (names := _dunder_all(_tree(f)) or set()) - _defined_names(_tree(f))}
    assert not foreign, foreign
    done = sorted(f for f in ALL_PENDING if (PKG / f).exists() and _dunder_all(_tree(f)) is not None)
    assert not done, f"{done} define __all__ now: remove them from ALL_PENDING"


def _module_level(tree: ast.Module):
    """The statements run at import (nested ``if``/``try`` included, function bodies not)."""
    todo = list(tree.body)
    while todo:
        node = todo.pop()
        yield node
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            todo += [c for c in ast.iter_child_nodes(node) if isinstance(c, ast.stmt)]


def _imported_names(tree: ast.Module) -> set:
    """Names of optocell code a module binds at import time by importing them."""
    return {a.asname or a.name for node in _module_level(tree) if isinstance(node, ast.ImportFrom)
            and (node.level or (node.module or "").startswith("optocell")) for a in node.names}


def _defined_names(tree: ast.Module) -> set:
    out = set()
    for node in _module_level(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                out |= {n.id for n in ast.walk(t) if isinstance(n, ast.Name)}
    return out


def test_no_module_re_exports_a_name_it_imports():
    """``from optocell.X import name`` must name X's own definition (the code's home), unless X
    is a package ``__init__`` that lists ``name`` in ``__all__`` (its public façade)."""
    files = {_module_of(f): f for f in (p.relative_to(PKG).as_posix() for p in PKG.rglob("*.py"))}
    trees = {f: _tree(f) for f in files.values()}
    borrowed = {f: _imported_names(t) - _defined_names(t) for f, t in trees.items()}
    sources = [(f"src/optocell/{f}", t, f) for f, t in trees.items()]
    root = PKG.parents[1]
    for d in ("tests", "benchmarks", "docs", "examples", "scripts"):
        sources += [(p.relative_to(root).as_posix(), ast.parse(p.read_text(encoding="utf-8")), None)
                    for p in sorted((root / d).rglob("*.py"))]
    bad = []
    for where, tree, f in sources:
        here = _module_of(f).split(".") if f else []
        package = (here if f and f.endswith("__init__.py") else here[:-1])
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                mod = ".".join(package[: len(package) - node.level + 1] + ([node.module] if node.module else []))
            elif (node.module or "").startswith("optocell"):
                mod = node.module.removeprefix("optocell").lstrip(".")
            else:
                continue
            target = files.get(mod.strip(".") or "__init__")
            if target is not None:
                bad += [f"{where}: {mod or 'optocell'}.{a.name}" for a in node.names
                        if a.name in borrowed[target] and a.name not in _facade(trees, target)]
            # ``from optocell import patterns`` then ``patterns.Circle``: the same, as an attribute
            for a in node.names:
                sub = files.get(f"{mod.strip('.')}.{a.name}".strip("."))
                if sub is not None:
                    bad += [f"{where}: {a.name}.{n.attr}" for n in ast.walk(tree)
                            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
                            and n.value.id == (a.asname or a.name) and n.attr in borrowed[sub]
                            and n.attr not in _facade(trees, sub)]
    assert not bad, "\n".join(sorted(set(bad)))


def _facade(trees: dict, target: str) -> set:
    """The names a package ``__init__`` offers (its ``__all__``); none for a plain module."""
    return (_dunder_all(trees[target]) or set()) if target.endswith("__init__.py") else set()


def test_lazy_package_names_point_to_their_home():
    """A package's lazy ``_EXPORTS`` / ``_LAZY`` table names the module that defines each name."""
    bad = []
    for init in sorted(PKG.rglob("__init__.py")):
        tree = ast.parse(init.read_text(encoding="utf-8"))
        table = next((n.value for n in tree.body if isinstance(n, ast.Assign) and isinstance(n.value, ast.Dict)
                      and getattr(n.targets[0], "id", "") in ("_EXPORTS", "_LAZY")), None)
        if table is None:
            continue
        for k, v in zip(table.keys, table.values):
            if not isinstance(v, ast.Constant) or v.value is None:
                continue  # a submodule of the package itself
            home = init.parent / (v.value.replace(".", "/") + ".py")
            if k.value not in _defined_names(ast.parse(home.read_text(encoding="utf-8"))):
                bad.append(f"{init.relative_to(PKG)}: {k.value} -> {v.value}")
    assert not bad, bad


#: the one package whose ``__init__`` holds code: the console-script entry point ``optocell.cli:main``
INIT_WITH_CODE = {"cli/__init__.py"}


def test_package_inits_are_facades():
    """One ``__init__`` style: a docstring, ``__all__`` and, optionally, the names the package
    offers (a lazy ``_EXPORTS`` table with ``__getattr__``, or imports of its own modules'
    names); no logic of its own."""
    allowed_names = {"__all__", "_EXPORTS", "_LAZY", "__version__"}
    bad = []
    for init in sorted(PKG.rglob("__init__.py")):
        rel = init.relative_to(PKG).as_posix()
        if rel in INIT_WITH_CODE:
            continue
        tree = ast.parse(init.read_text(encoding="utf-8"))
        if ast.get_docstring(tree) is None:
            bad.append(f"{rel}: no docstring")
        for node in tree.body[1:]:
            ok = (isinstance(node, ast.ImportFrom) and (node.level or node.module == "__future__")
                  or isinstance(node, ast.Import) and [a.name for a in node.names] == ["importlib"]
                  or isinstance(node, ast.Assign) and {getattr(t, "id", "") for t in node.targets} <= allowed_names
                  or isinstance(node, ast.FunctionDef) and node.name in ("__getattr__", "__dir__"))
            if not ok:
                bad.append(f"{rel}:{node.lineno}: {ast.unparse(node).splitlines()[0][:60]}")
    assert not bad, bad


def test_no_function_over_60_lines():
    """Issue 21: functions short enough to read at once (docstring included), everywhere in src/."""
    long = []
    for p in sorted(PKG.rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno >= 60:
                long.append(f"{p.relative_to(PKG)}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert not long, long
