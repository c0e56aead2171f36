"""The house rules, checked over the source: imports run one way, and a parameter's default lives in
its settings field alone."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "lrm_nav"
ROS_MODULES = ("rclpy", "rcl_interfaces", "nav_msgs", "geometry_msgs", "sensor_msgs", "std_msgs",
               "diagnostic_msgs", "lifecycle_msgs", "rosgraph_msgs", "builtin_interfaces", "launch", "launch_ros",
               "ament_index_python", "luci_messages")


def modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        name = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        yield name.removesuffix(".__init__"), path


def imports(path: Path) -> set:
    """Every module ``path`` imports, at the top or inside a function."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


# The package's layers, each a folder; at the root only the executable registry (``executables``).
LAYERS = ("core", "io", "sim", "nodes", "orchestration", "study", "demo", "console", "tools")


def layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) > 1 and parts[1] in LAYERS:
        return parts[1]
    return "registry" if module in ("lrm_nav", "lrm_nav.executables") else "root"


# Who may import whom inside the package. core: nothing else (pure numpy, no ROS). io: the core (ROS
# messages, files, models) and the registry. sim: the core, and io's file writers for the world's files (no ROS).
# nodes: core, io, sim and the registry, never another node. orchestration (bring-up, missions, chaos,
# lifecycle manager, processes, DDS): core, io and the registry, never a node or the simulator. study:
# core, io, sim (it drives the core pipeline, no processes). demo and tools: anything but a node's module.
# console (the dispatch console, an app like the demo): core, io, the site's layout (sim), the mission
# runner (orchestration); the demo starts it.
ALLOWED = {"core": {"core"}, "io": {"core", "io", "registry"}, "sim": {"core", "sim", "io"},
           "nodes": {"core", "io", "sim", "nodes", "registry"},
           "orchestration": {"core", "io", "orchestration", "registry"},
           "study": {"core", "io", "sim", "study", "registry"},
           "demo": {"core", "io", "sim", "orchestration", "demo", "console", "registry"},
           "console": {"core", "io", "sim", "orchestration", "console", "registry"},
           "tools": {"core", "io", "tools", "registry"}, "registry": set()}
SIM_MAY_USE = ("lrm_nav.io.dem", "lrm_nav.io.ply", "lrm_nav.io.paths")  # file writers, no ROS


def test_the_root_holds_the_registry_and_the_layers_only():
    loose = [name for name, _ in modules() if layer(name) == "root"]
    assert not loose, f"modules outside the layers {LAYERS}: {loose}"


def test_imports_run_one_way():
    bad = []
    for name, path in modules():
        mine = layer(name)
        for imported in imports(path):
            if imported.startswith("lrm_nav."):
                theirs = layer(imported)
                if theirs not in ALLOWED[mine]:
                    bad.append(f"{name} ({mine}) imports {imported} ({theirs})")
                if mine == "sim" and theirs == "io" and imported not in SIM_MAY_USE:
                    bad.append(f"{name} imports {imported}: the simulator uses io's file writers only")
                if mine == "nodes" and theirs == "nodes" and imported != name:
                    bad.append(f"{name} imports another node, {imported}")
    assert not bad, "\n".join(bad)


def test_ros_code_lives_in_io_nodes_orchestration_and_the_apps_only():
    bad = [f"{name} imports {imported}" for name, path in modules() if layer(name) in ("core", "sim", "study", "registry")
           for imported in imports(path) if imported.split(".")[0] in ROS_MODULES]
    assert not bad, "\n".join(bad)


def test_nodes_declare_parameters_only_through_their_settings():
    # A declare_parameter call in a node (or a literal default beside it) would be a second home for a default.
    bad = []
    for name, path in modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "declare_parameter" \
                    and name != "lrm_nav.io.ros_params":
                bad.append(f"{name}:{node.lineno}")
    assert not bad, "declare_parameter outside io.ros_params: " + ", ".join(bad)


def settings_fields():
    """Every settings field name of the package's settings classes."""
    from lrm_nav.core import settings as S
    from lrm_nav.executables import EXECUTABLES, settings_class

    names = set()
    for executable in EXECUTABLES:
        names |= {p.path[-1] for p in S.parameters(settings_class(executable))}
    return names


@pytest.mark.parametrize("part", ["core", "io", "sim", "study", "orchestration", "demo", "tools"])
def test_no_function_repeats_a_settings_default(part):
    # A keyword default named like a settings field (``def f(..., decay=1.0)``) is the same default twice.
    fields = settings_fields() - {"x", "y"}
    bad = []
    for path in sorted((PACKAGE / part).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                args = node.args.args[len(node.args.args) - len(node.args.defaults):] + node.args.kwonlyargs
                defaults = node.args.defaults + node.args.kw_defaults
                for arg, default in zip(args, defaults):
                    if arg.arg in fields and isinstance(default, ast.Constant) and default.value is not None:
                        bad.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}({arg.arg}={default.value!r})")
    assert not bad, "\n".join(bad)
