"""Laws and PA profiles are objects: nothing in ``src/`` dispatches on their names.

A static (AST) check over every module of ``src/optocell``: a law's or a profile's name (every
string of the registries: :data:`optocell.laws.LAW_CLASSES` and ``LAW_ALIASES``, the profile
classes of :mod:`optocell.activation` and their aliases) must not appear

* in a comparison (``==``, ``!=``, ``in``, ``not in``, against a string or a tuple/list/set of
  strings),
* as a ``match`` case, or
* as a key of a dict literal (dispatch by name),

outside the law/profile classes themselves and the one registry lookup of each (the alias
tables and the lookup functions). Strings that are also the names of *other* concepts (the
``rectangle`` pattern, the ``exponential`` decay shape, ``none`` of other options) are listed
below with their reason, per module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from optocell import activation, laws

SRC = Path(__file__).resolve().parents[1] / "src" / "optocell"

#: the registry strings
LAW_NAMES = set(laws.LAW_CLASSES) | set(laws.LAW_ALIASES)
PROFILE_NAMES = {a for a, _ in activation._ALIAS_TO_NAME.items()} | set(activation.PROFILE_ALIASES.values())
NAMES = LAW_NAMES | PROFILE_NAMES

#: where a name may be compared: the classes and the registry (module → class/function/variable names)
REGISTRY_SCOPES = {
    "laws.py": {*(c.__name__ for c in laws.LAW_CLASSES.values()), "Law", "canonical_law", "get_law", "LAW_ALIASES"},
    "activation.py": {*(c.__name__ for c in activation._REGISTRY.values()), "_Profile", "profile_class",
                      "canonical_profile"},
}

#: (module, string): why the same string there is another concept's name
OTHER_CONCEPTS = {
    ("__init__.py", "rectangle"): "the lazy attribute table: optocell.rectangle is the pattern constructor",
    ("patterns.py", "rectangle"): "the rectangle pattern's constructor in the pattern registry",
    ("laws.py", "exponential"): "an alias of the exact (exponential) integrator, not of the profile",
    ("fit/baseline.py", "exponential"): "the exponential displacement-decay model of the l_p fit",
    ("analysis/samples.py", "exponential"): "the exponential displacement-decay shape of synthetic samples",
    ("analysis/decay.py", "none"): "decay --model none (no model fitted for l_p)",
}


def _strings(node) -> list:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return [e.value for e in node.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)]
    return []


def _hits(node) -> list:
    """The registry strings a node compares, matches or dispatches on."""
    if isinstance(node, ast.Compare) and all(isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn)) for op in node.ops):
        return [s for side in (node.left, *node.comparators) for s in _strings(side) if s in NAMES]
    if isinstance(node, ast.MatchValue):
        return [s for s in _strings(node.value) if s in NAMES]
    if isinstance(node, ast.Dict):
        return [k.value for k in node.keys if isinstance(k, ast.Constant) and k.value in NAMES]
    return []


def _scope_names(tree) -> dict:
    """id(node) → names of the enclosing top-level class/function/assignment."""
    out = {}
    for top in tree.body:
        if isinstance(top, (ast.ClassDef, ast.FunctionDef)):
            label = top.name
        elif isinstance(top, (ast.Assign, ast.AnnAssign)):
            targets = top.targets if isinstance(top, ast.Assign) else [top.target]
            label = next((t.id for t in targets if isinstance(t, ast.Name)), "")
        else:
            label = ""
        for node in ast.walk(top):
            out[id(node)] = label
    return out


def violations(source: str, module: str) -> list:
    tree = ast.parse(source)
    scope = _scope_names(tree)
    allowed_scopes = REGISTRY_SCOPES.get(module, set())
    out = []
    for node in ast.walk(tree):
        for s in _hits(node):
            if scope.get(id(node)) in allowed_scopes or (module, s) in OTHER_CONCEPTS:
                continue
            out.append(f"{module}:{node.lineno}: {s!r} in `{ast.unparse(node)[:80]}`")
    return out


def test_no_law_or_profile_name_is_compared_as_a_string():
    found = []
    for f in sorted(SRC.rglob("*.py")):
        found += violations(f.read_text(encoding="utf-8"), f.relative_to(SRC).as_posix())
    assert not found, "dispatch on the object, not its name:\n" + "\n".join(found)


@pytest.mark.parametrize("code", [
    'if law == "maxwell":\n    pass',
    'x = profile.name in ("rectangular", "exponential")',
    'y = name != "double-sigmoid"',
    'z = {"kelvin-voigt": 1}',
    'match p:\n    case "sigmoid":\n        pass',
])
def test_the_check_finds_each_kind_of_name_dispatch(code):
    assert len(violations(code, "somewhere.py")) >= 1


def test_the_registry_itself_and_other_concepts_pass():
    assert violations('def get_law(n):\n    return n == "maxwell"', "laws.py") == []
    assert violations('def get_law(n):\n    return n == "maxwell"', "fit/x.py") != []  # only in its own module
    assert violations('M = ("bessel", "exponential")\nok = m in M or m == "exponential"', "fit/baseline.py") == []
    assert "rectangular" in NAMES and "sigmoid" in NAMES and "kv" in NAMES and "none" in NAMES
