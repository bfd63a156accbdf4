"""The public surface `dembody.<name>`: every name in `__all__` imports, from one home each, and
`import dembody` itself stays cheap."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

import dembody

INIT = Path(dembody.__file__)


@pytest.mark.parametrize("name", dembody.__all__)
def test_every_public_name_imports(name):
    value = getattr(dembody, name)
    assert value is not None
    if name != "__version__":
        home = dembody.PUBLIC_HOMES[name]
        assert getattr(sys.modules[home], name) is value, f"dembody.{name} is not {home}.{name}"


def test_all_lists_version_and_every_home():
    assert sorted(dembody.__all__) == sorted(["__version__", *dembody.PUBLIC_HOMES])


def test_star_import_gives_all_names():
    namespace: dict = {}
    exec("from dembody import *", namespace)
    assert set(dembody.__all__) <= set(namespace)


def test_type_checking_imports_match_the_lazy_homes():
    """The `if TYPE_CHECKING:` block (what readers and type checkers see) names the same homes as
    the lazy loader."""
    tree = ast.parse(INIT.read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", "") == "TYPE_CHECKING")
    seen = {a.name: n.module for n in block.body if isinstance(n, ast.ImportFrom) for a in n.names}
    assert seen == dembody.PUBLIC_HOMES


def test_unknown_name_lists_the_public_ones():
    with pytest.raises(AttributeError, match="no attribute 'Simulator'; public names: .*Simulation"):
        _ = dembody.Simulator


def test_import_dembody_loads_neither_engine_nor_schema():
    """`import dembody` sets the threading layer only; the engine and pydantic load on first use."""
    code = ("import sys, dembody; heavy = [m for m in ('dembody.engine.simulation', 'dembody.io.case', "
            "'pydantic') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(INIT.parents[1])})
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
