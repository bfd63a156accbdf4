"""The package's floors (docs/architecture.md): no import circles between modules and no import from a
lower floor to a higher one. The graph is read from the source with `ast`: every `import` and
`from ... import` counts, at module level, inside functions and under `if TYPE_CHECKING:` alike (a
lazy or type-only import is still a dependency a reader has to follow)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2] / "dembody"

# Floor of each top-level room of dembody/ (a module may import its own floor and the ones below).
LAYERS: dict[str, float] = {
    "_version": 0,  # the version string, readable from any floor
    "physics": 1, "particles": 1, "geometry": 1, "materials": 1,
    "bodies": 2, "mbs": 2,
    "fmi": 2.5,  # FMUs are machine models (built on mbs' protocol and integrators)
    "engine": 3,
    "coupling": 4,
    "io": 5, "studies": 5,
    "elevator": 6, "calibration": 6, "rig": 6,
    "cli": 7, "verify_cli": 7,
    "dembody": 7,  # the package root: the public front door, beside the CLI
}
# The command-line modules still live inside their rooms (issue 17 moves them into dembody/cli/);
# they are on the CLI floor wherever they sit.
CLI_MODULES = {"dembody.geometry.bucket_cli", "dembody.fmi.cli", "dembody.elevator.cli", "dembody.calibration.cli"}

# Known edges that break a rule, each with its reason; remove an entry when its edge is gone.
EXCEPTIONS: dict[tuple[str, str], str] = {
    # compatibility: dembody.io.case still offers build_simulation/build_coupled (loaded on first use
    # through the module's __getattr__) for callers of the path they had before io/build.py.
    ("dembody.io.case", "dembody.io.build"): "compatibility re-export of the builders",
}


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in ROOT.rglob("*.py")}


def layer(module: str) -> float:
    if module in CLI_MODULES:
        return LAYERS["cli"]
    parts = module.split(".")
    return LAYERS[parts[1] if len(parts) > 1 else parts[0]]


def imports_of(module: str) -> set[str]:
    """The dembody modules `module` imports (a name imported from a package resolves to its
    submodule when there is one)."""
    path = MODULES[module]
    is_package = path.name == "__init__.py"
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative import
                anchor = module.split(".") if is_package else module.split(".")[:-1]
                anchor = anchor[:len(anchor) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in MODULES:  # `import dembody.a.b` of a non-module name: its package
                t = t.rpartition(".")[0]
            if t.startswith("dembody") and t != module:
                out.add(t)
    return out


GRAPH = {m: imports_of(m) - {t for (s, t) in EXCEPTIONS if s == m} for m in MODULES}


def test_layer_map_covers_every_room():
    rooms = {m.split(".")[1] if "." in m else m for m in MODULES}
    assert rooms <= set(LAYERS), f"rooms without a floor in LAYERS: {sorted(rooms - set(LAYERS))}"


def test_exceptions_are_still_needed():
    """An exception whose edge no longer exists is stale and must be removed."""
    stale = [edge for edge in EXCEPTIONS if edge[1] not in imports_of(edge[0])]
    assert not stale, f"stale exceptions: {stale}"


def test_no_import_from_a_lower_floor_to_a_higher_one():
    upward = sorted((f"{m} ({layer(m):g}) -> {t} ({layer(t):g})")
                    for m, targets in GRAPH.items() for t in targets if layer(t) > layer(m))
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_no_import_circles():
    # Tarjan's strongly connected components: any component with more than one module is a circle.
    index, low, on_stack, stack, circles = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(GRAPH[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not circles, "import circles:\n" + "\n".join(" <-> ".join(c) for c in circles)


@pytest.mark.parametrize("source, target", [("dembody.io.case", "dembody.io.build"),
                                            ("dembody.elevator.design", "dembody.elevator.result")])
def test_graph_sees_known_edges(source, target):
    """The reader finds real edges (guards against a graph that is empty by mistake)."""
    assert target in imports_of(source)
