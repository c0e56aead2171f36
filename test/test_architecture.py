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


def layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in ("core", "io", "sim", "nodes") else "app"


# Who may import whom inside the package: core nothing else; io and sim the core only; the rest anything.
ALLOWED = {"core": {"core"}, "io": {"core", "io"}, "sim": {"core", "sim"}}


def test_imports_run_one_way():
    bad = []
    for name, path in modules():
        mine = layer(name)
        for imported in imports(path):
            if imported.startswith("lrm_nav."):
                theirs = layer(imported)
                if mine in ALLOWED and theirs not in ALLOWED[mine]:
                    bad.append(f"{name} imports {imported}")
                if theirs == "nodes" and mine != "nodes" and imported != "lrm_nav.nodes":
                    bad.append(f"{name} imports the node {imported}")
                if mine == "nodes" and theirs == "nodes" and imported != name:
                    bad.append(f"{name} imports another node, {imported}")
    assert not bad, "\n".join(bad)


def test_ros_code_lives_in_io_nodes_and_the_apps_only():
    bad = [f"{name} imports {imported}" for name, path in modules() if layer(name) in ("core", "sim")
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


@pytest.mark.parametrize("part", ["core", "io", "sim", "study"])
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
