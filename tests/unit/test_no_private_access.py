"""No module reaches into another module's private names.

The rule, checked on the syntax tree of every file in dembody/, benchmarks/ and tests/: an
attribute whose name starts with one underscore (`obj._name`, also as `getattr(obj, "_name")`; dunder
names such as `__dict__` are free) may be used on `self` or `cls` anywhere, and on any other object only inside the module that
defines that name (as a function, a class, a module-level assignment or an assignment to
`self._name` / `cls._name`). So a class may use the private parts of other instances of itself and
a module its own private helpers, but `sim._tri_world` outside dembody/engine/ is an error: such
data needs a public, documented name (e.g. `sim.meshes.tri_world`).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FOLDERS = ("dembody", "benchmarks", "tests")


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _defined_names(tree: ast.AST) -> set[str]:
    """Private names the module itself defines."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif (isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store)
              and isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
            names.add(node.attr)
    return {n for n in names if _private(n)}


def private_reach_ins(path: Path) -> list[str]:
    """`file:line: expression` for every use of another module's private attribute in `path`."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    own = _defined_names(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            obj, name = node.value, node.attr
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id in ("getattr", "hasattr", "setattr") and len(node.args) >= 2
              and isinstance(node.args[1], ast.Constant) and isinstance(node.args[1].value, str)):
            obj, name = node.args[0], node.args[1].value   # getattr(obj, "_name"): the same reach-in
        else:
            continue
        if not _private(name) or name in own:
            continue
        if isinstance(obj, ast.Name) and obj.id in ("self", "cls"):
            continue
        found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_no_module_reads_private_attributes_of_another():
    """Every file of dembody/, benchmarks/ and tests/ keeps to the rule of the module docstring."""
    files = [f for folder in FOLDERS for f in sorted((ROOT / folder).rglob("*.py"))]
    assert len(files) > 100   # the walk found the tree
    found = [line for f in files for line in private_reach_ins(f)]
    assert found == [], "private attributes of other modules (give them public names):\n" + "\n".join(found)


def test_rule_catches_a_reach_in(tmp_path):
    """Control: a read of another module's private attribute is reported, one on self or of a name
    the module defines is not."""
    global ROOT
    saved, ROOT = ROOT, tmp_path
    try:
        f = tmp_path / "m.py"
        f.write_text("class A:\n    def __init__(self):\n        self._own = 1\n\n"
                     "    def same(self, other):\n        return other._own + self._x + other.__dict__\n\n"
                     "def f(sim):\n    return sim._tri_world, getattr(sim, '_partners', None)\n")
        assert private_reach_ins(f) == ["m.py:9: sim._tri_world", "m.py:9: getattr(sim, '_partners', None)"]
    finally:
        ROOT = saved
