"""Imports flow one way: fcctl's layers, read from the source (function-level imports too).

The layers are those of docs/architecture.md. A package may import its own modules and those
of lower layers; nothing imports upward, so there is no cycle, and the controller meets the
world only through `fcctl.ports`.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "fcctl"

#: Bottom to top. Units in one layer do not import each other unless listed in SIDEWAYS.
LAYERS: tuple[frozenset[str], ...] = (
    frozenset(
        {
            "errors",
            "status",
            "ports",
            "signals",
            "spatial",
            "pose_rows",
            "linalg",
            "motion",
            "files",
            "addresses",
        }
    ),
    frozenset({"schema"}),
    frozenset({"sensor_design"}),
    frozenset({"config"}),
    frozenset({"model"}),
    frozenset({"control", "plant", "robot", "compiled", "logs", "drivers"}),
    frozenset({"experiment"}),
    frozenset({"plots"}),
    frozenset({"comparisons", "sweeps"}),
    frozenset({"directories"}),
    frozenset({"cli", "bench", "progress", "__main__", "__init__", "api", "sil"}),
)
#: Allowed imports between units of the same layer (importer, imported).
SIDEWAYS = frozenset(
    {
        ("spatial", "linalg"),
        ("signals", "status"),
        ("addresses", "errors"),  # a bad HOST:PORT is a located ConfigError
        ("plant", "robot"),  # the simulated world: the plant steps the robot's servo
        ("plant", "compiled"),
        ("robot", "compiled"),
        ("comparisons", "sweeps"),  # a comparison runs its variants as a sweep
        ("cli", "bench"),
        ("cli", "progress"),  # the command line's progress displays
        ("__main__", "cli"),
        ("__init__", "api"),  # the package exports the Python API, imported on first use
    }
)
#: What the controller may see of the rest of fcctl.
CONTROL_SEES = frozenset({"ports", "config", "model", "spatial", "linalg", "motion", "errors"})


def unit_of(module: str) -> str | None:
    """The unit of a dotted module name inside fcctl: its subpackage or top-level module."""
    parts = module.split(".")
    if parts[0] != "fcctl":
        return None
    if len(parts) == 1:
        return "__init__"
    return "compiled" if parts[1] == "_sim" else parts[1]  # the kernels and their bridge


def imports_of(path: Path, module: str) -> Iterable[str]:
    """Every fcctl module `path` imports, at any depth of the file (functions included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            if target != "fcctl":  # `from fcctl import x`: the package root runs for any import
                yield target
            # `from fcctl import ports` imports the module fcctl.ports
            yield from (f"{target}.{alias.name}" for alias in node.names)


def unit_graph(root: Path = PACKAGE) -> dict[str, set[str]]:
    """Unit → the other units it imports."""
    graph: dict[str, set[str]] = {}
    for path in sorted(root.rglob("*.py")):
        relative = path.relative_to(root.parent).with_suffix("")
        module = ".".join(relative.parts).removesuffix(".__init__")
        unit = unit_of(module)
        assert unit is not None
        edges = graph.setdefault(unit, set())
        for imported in imports_of(path, module):
            target = unit_of(imported)
            if target is None or target == unit:
                continue
            if (root / target).is_dir() or (root / f"{target}.py").is_file():
                edges.add(target)
    return graph


def find_cycle(graph: Mapping[str, Iterable[str]]) -> list[str] | None:
    """One cycle of the directed graph as a path [a, b, ..., a], or None."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)) is not None:
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)) is not None:
            return cycle
    return None


def layer_of(unit: str) -> int:
    for i, layer in enumerate(LAYERS):
        if unit in layer:
            return i
    raise AssertionError(f"fcctl.{unit} is in no layer of tests/test_architecture.py")


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "d": {"a", "c"}}) is None


def test_the_graph_sees_function_level_imports(tmp_path: Path) -> None:
    root = tmp_path / "fcctl"
    (root / "alpha").mkdir(parents=True)
    (root / "beta").mkdir()
    (root / "__init__.py").write_text("")
    (root / "alpha" / "__init__.py").write_text("def f():\n    from fcctl.beta import g\n")
    (root / "beta" / "__init__.py").write_text("from ..alpha import f\n")
    graph = unit_graph(root)
    assert graph["alpha"] == {"beta"} and graph["beta"] == {"alpha"}
    assert find_cycle(graph) == ["alpha", "beta", "alpha"]


def test_no_import_cycle_between_fcctl_units() -> None:
    cycle = find_cycle(unit_graph())
    assert cycle is None, "import cycle: " + " → ".join(f"fcctl.{u}" for u in cycle or ())


def test_imports_flow_down_the_layers() -> None:
    upward = []
    for unit, imported in unit_graph().items():
        for target in imported:
            if layer_of(target) > layer_of(unit) or (
                layer_of(target) == layer_of(unit) and (unit, target) not in SIDEWAYS
            ):
                upward.append(f"fcctl.{unit} imports fcctl.{target}")
    assert not upward, "; ".join(sorted(upward))


@pytest.mark.parametrize("unit", ["ports", "signals", "status"])
def test_the_foundation_imports_nothing_of_fcctl_above_it(unit: str) -> None:
    graph = unit_graph()
    if unit not in graph:
        pytest.skip(f"fcctl.{unit} does not exist")
    assert graph[unit] <= {"errors", "status"}, graph[unit]


def test_the_controller_meets_the_world_only_through_the_ports() -> None:
    seen = unit_graph()["control"]
    assert seen <= CONTROL_SEES, f"fcctl.control imports {sorted(seen - CONTROL_SEES)}"
