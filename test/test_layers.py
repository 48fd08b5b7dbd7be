"""The layers of the package: core/ is pure (numpy/scipy, no adapter, no ROS), no module imports
itself back through others, and no module is over 500 lines."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "roll_monitor"
ADAPTERS = ("roll_monitor.io", "roll_monitor.ros", "roll_monitor.report", "roll_monitor.cli", "roll_monitor.sim")
FOREIGN_TO_CORE = (
    "rclpy",
    "rcl_interfaces",
    "diagnostic_msgs",
    "sensor_msgs",
    "geometry_msgs",
    "std_msgs",
    "matplotlib",
    "mcap",
    "time",
    "datetime",
)


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> set[str]:
    """Every module `path` imports, at any depth of the file (lazy imports in functions count)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}
GRAPH = {name: {m for m in imports(path) if m in MODULES and m != name} for name, path in MODULES.items()}


def test_core_imports_no_adapter_and_reads_no_clock():
    offenders = {
        name: sorted(m for m in imports(path) if m.startswith(ADAPTERS) or m.split(".")[0] in FOREIGN_TO_CORE)
        for name, path in MODULES.items()
        if name.startswith("roll_monitor.core")
    }
    assert not {k: v for k, v in offenders.items() if v}


def test_no_import_cycle():
    state = {}

    def visit(name, stack):
        state[name] = "open"
        for target in sorted(GRAPH[name]):
            if state.get(target) == "open":
                raise AssertionError("import cycle: " + " -> ".join([*stack[stack.index(target) :], target]))
            if target not in state:
                visit(target, [*stack, target])
        state[name] = "done"

    for name in sorted(GRAPH):
        if name not in state:
            visit(name, [name])


def test_no_module_over_500_lines():
    long = {name: n for name, path in MODULES.items() if (n := len(path.read_text().splitlines())) > 500}
    assert not long, long
