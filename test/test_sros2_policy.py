"""Who may drive, as files (INTERFACES.md, "Safety"): the SROS2 policy is generated from the executable
registry and gives each node exactly its own topics, the launch file and bring-up run each node in its
enclave when SROS2 is on, and both keep DDS discovery on the chair unless remote tools are asked for."""

import xml.etree.ElementTree as ET
from pathlib import Path

from lrm_nav.tools import sros2_policy
from lrm_nav.orchestration.bringup import enclave_args, keep_discovery_on_the_chair
from lrm_nav.core.settings import to_flat
from lrm_nav.executables import DEMO_GRAPH
from lrm_nav.executables import EXECUTABLES, SERVICES, settings_class, topics_of
from lrm_nav.io.config import load_settings

ROOT = Path(__file__).resolve().parents[1]


def policy() -> dict:
    """{node: {"publish": set, "subscribe": set, "reply": set, "request": set}} of config/sros2_policy.xml."""
    tree = ET.parse(ROOT / "config" / "sros2_policy.xml")
    out = {}
    for enclave in tree.getroot().iter("enclave"):
        profile = enclave.find("profiles/profile")
        rules = {"publish": set(), "subscribe": set(), "reply": set(), "request": set()}
        for group in profile:
            for kind in rules:
                if group.get(kind) == "ALLOW":
                    rules[kind] |= {e.text for e in group}
        assert enclave.get("path") == f"/lrm_nav/{profile.get('node')}"
        out[profile.get("node")] = rules
    return out


def test_the_shipped_policy_is_the_generated_one():
    assert (ROOT / "config" / "sros2_policy.xml").read_text() == sros2_policy.render(), \
        "config/sros2_policy.xml is out of date: run python -m lrm_nav.tools.sros2_policy"


def test_each_node_may_use_exactly_its_own_topics_and_services():
    rules = policy()
    assert set(EXECUTABLES) <= set(rules)
    for name in EXECUTABLES:
        values = to_flat(load_settings(settings_class(name), name))
        mine = {"out": set(), "in": set()}
        for topic, spec in topics_of(name, values):
            mine[spec.direction].add(topic)
        assert mine["out"] <= rules[name]["publish"] and mine["in"] <= rules[name]["subscribe"], name
        extra_pub = rules[name]["publish"] - mine["out"] - set(sros2_policy.COMMON_PUBLISH)
        extra_sub = rules[name]["subscribe"] - mine["in"] - set(sros2_policy.COMMON_SUBSCRIBE)
        assert not extra_pub and not extra_sub, (name, extra_pub, extra_sub)
        assert {s.name for s in SERVICES.get(name, ())} <= rules[name]["reply"]


def test_only_the_safety_monitor_drives_and_only_named_nodes_stop():
    rules = policy()

    def publishers(topic):
        return {node for node, r in rules.items() if topic in r["publish"]}

    assert publishers("/cmd_vel") == {"safety_monitor"}
    assert publishers("/cmd_vel_nav") == {"mppi_controller"}
    assert publishers("/lrm/estop") == set(sros2_policy.ESTOP_PUBLISHERS)
    assert {node for node, r in rules.items() if "/lrm/estop/reset" in r["request"]} == \
        set(sros2_policy.ESTOP_PUBLISHERS)
    # Every wildcard is absent: a rule names a topic, never a pattern that could let a stranger in.
    assert not any("*" in name for r in rules.values() for names in r.values() for name in names)


def launched_nodes(env: dict, monkeypatch) -> list:
    """The Node actions launch/lrm_nav.launch.py returns (their keyword arguments), under ``env``."""
    import importlib.util
    import sys
    import types

    def recorder(*args, **kwargs):
        return {"args": args, **kwargs}

    fakes = {"launch": {"LaunchDescription": lambda actions: actions},
             "launch.actions": {"DeclareLaunchArgument": recorder, "SetEnvironmentVariable": recorder},
             "launch.conditions": {"IfCondition": recorder, "UnlessCondition": recorder},
             "launch.substitutions": {"LaunchConfiguration": recorder},
             "launch_ros.actions": {"Node": lambda **kwargs: {"node": True, **kwargs}},
             "ament_index_python.packages": {"get_package_share_directory": lambda name: str(ROOT)},
             "launch_ros": {}, "ament_index_python": {}}
    for name, attrs in fakes.items():
        module = types.ModuleType(name)
        module.__dict__.update(attrs)
        monkeypatch.setitem(sys.modules, name, module)
    monkeypatch.delenv("ROS_SECURITY_ENABLE", raising=False)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    spec = importlib.util.spec_from_file_location("lrm_nav_launch", ROOT / "launch" / "lrm_nav.launch.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return [a for a in module.generate_launch_description() if isinstance(a, dict) and a.get("node")]


def test_launch_and_bringup_run_each_node_in_its_enclave_and_keep_discovery_on_the_chair(monkeypatch):
    assert enclave_args("safety_monitor", {"ROS_SECURITY_ENABLE": "true"}) == ["--enclave", "/lrm_nav/safety_monitor"]
    assert enclave_args("safety_monitor", {}) == []
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    assert keep_discovery_on_the_chair(env, remote_tools=False) == "LOCALHOST"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert keep_discovery_on_the_chair(env, remote_tools=True) == "SUBNET"
    # The launch file starts the demo's graph, each node in its enclave (run here against stand-ins for
    # launch and launch_ros, which PyPI does not have: what it would hand ros2 launch).
    nodes = launched_nodes({"ROS_SECURITY_ENABLE": "true"}, monkeypatch)
    assert [n["executable"] for n in nodes if n["package"] == "lrm_nav"] == list(DEMO_GRAPH)
    for n in nodes:
        if n["package"] == "lrm_nav":
            assert n["ros_arguments"] == ["--enclave", f"/lrm_nav/{n['executable']}"], n
            assert Path(n["parameters"][0]).name == f"{n['executable']}.yaml"
    assert all(not n.get("ros_arguments") for n in launched_nodes({}, monkeypatch))
    source = (ROOT / "launch" / "lrm_nav.launch.py").read_text()
    assert '"ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"' in source
