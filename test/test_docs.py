"""docs/INTERFACES.md is generated from the code: a change to a topic or a parameter that is not
regenerated into it fails here (run scripts/interfaces_doc)."""

from lrm_nav.tools.interfaces_doc import DOC, render


def test_interfaces_doc_is_up_to_date():
    assert DOC.read_text() == render(), "docs/INTERFACES.md is out of date: run scripts/interfaces_doc"


def test_interfaces_doc_lists_every_parameter_and_topic_of_every_executable():
    from lrm_nav.core.settings import parameters
    from lrm_nav.executables import EXECUTABLES, TOPICS, settings_class

    text = render()
    for name in EXECUTABLES:
        section = text.split(f"### `{name}`")[1].split("### `")[0]
        for p in parameters(settings_class(name)):
            assert f"| `{p.name}` |" in section, (name, p.name)
        for topic in TOPICS[name]:
            assert f"| `{topic.name}` | `{topic.type}` |" in section, (name, topic.name)


def test_the_rviz_config_shows_every_layer_the_route_the_plan_and_the_goal():
    import yaml

    from lrm_nav.io.paths import config_path

    displays = yaml.safe_load(config_path("lrm_nav.rviz").read_text())["Visualization Manager"]["Displays"]
    topics = {d["Topic"]["Value"]: d for d in displays if "Topic" in d}
    for layer in ("slope", "terrain", "static", "dynamic", "fused"):
        display = topics[f"/lrm/risk/{layer}"]
        assert display["Class"] == "rviz_default_plugins/Map" and display["Color Scheme"] == "costmap"
        latched = layer in ("slope", "static")
        assert display["Topic"]["Durability Policy"] == ("Transient Local" if latched else "Volatile")
    assert topics["/lrm/route"]["Class"] == topics["/lrm/mppi/plan"]["Class"] == "rviz_default_plugins/Path"
    assert topics["/goal_pose"]["Class"] == "rviz_default_plugins/Pose"
    assert topics["/lrm/safety/zones"]["Class"] == "rviz_default_plugins/MarkerArray"
    assert topics["/odom"]["Topic"]["Reliability Policy"] == "Best Effort"  # matches the sensor-data /odom
