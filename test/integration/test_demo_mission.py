"""The demo's graph (field_sim, the four layers, risk_fusion, safety_monitor, mppi_controller) over DDS, a
short mission."""

from pathlib import Path

import yaml

from lrm_nav.orchestration.bringup import run
from lrm_nav.demo.cli import bringup_spec
from lrm_nav.sim.world import generate_world
from lrm_nav.sim.world_files import load_layout, write_world


def test_a_short_mission_is_reached_through_the_real_graph(tmp_path, ros_domain, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(ros_domain))
    world = generate_world(1, 1.0, load_layout())
    files = write_world(world, tmp_path / "world")
    # From the triage zone (facing east) 3 m south, then 2 m on to the east: two goals on clear ground
    # (seed 1 has a steep hill 5 m east of triage and mud to the north).
    (tmp_path / "missions.yaml").write_text(yaml.safe_dump({"missions": {"short": {
        "start": "triage", "goals": [[-24.0, -3.0], [-22.0, -4.0]], "timeout": 60.0}}}))
    spec = bringup_spec(world, files, "noisy_or", ["short"], 0.3, camera_size=(48, 36))
    spec["missions_file"] = str(tmp_path / "missions.yaml")
    path = tmp_path / "bringup.yaml"
    path.write_text(yaml.safe_dump(spec))
    from lrm_nav.core.grid import GridGeometry
    from lrm_nav.demo.recorder import MissionRecorder
    from lrm_nav.sim.world_files import site_extent

    site = GridGeometry.covering(*site_extent(world, 0.3), 0.3)
    recorders = []

    def recorder(node):
        recorders.append(MissionRecorder(node, site, world.wall_boxes(), tmp_path / "bag", ["cam_left", "cam_right"]))
        return recorders[-1]

    code, results = run(path, log_dir=tmp_path / "logs", quiet=True, recorder_factory=recorder)
    recorders[0].close()
    logs = "\n".join(p.read_text()[-2000:] for p in (tmp_path / "logs").glob("*.log"))
    assert code == 0, logs
    assert len(results) == 1 and results[0].reached and results[0].goals_reached == 2
    end = results[0].path[-1]
    assert abs(end[1] - -22.0) < 0.5 and abs(end[2] - -4.0) < 0.5
    # What the demo records: a bag a reader opens with every topic it names, and a picture per mission.
    from lrm_nav.io.bags import open_bag

    reader = open_bag(tmp_path / "bag")
    counts = {c.topic: c.msgcount for c in reader.connections}
    reader.close()
    for topic in ("/lrm/risk/slope", "/lrm/risk/static", "/lrm/risk/terrain", "/lrm/risk/dynamic", "/lrm/risk/fused",
                  "/lrm/route", "/lrm/mppi/plan", "/odom", "/cmd_vel", "/cmd_vel_nav", "/lrm/safety/state",
                  "/lrm/mission/status",
                  "/cam_left/depth/image_raw", "/cam_right/color/image_raw"):
        assert counts.get(topic, 0) > 0, (topic, counts)
    assert counts["/lrm/risk/slope"] == 1  # latched, once
    assert counts["/cam_left/depth/image_raw"] < counts["/lrm/risk/fused"] / 5  # cameras at a reduced rate
    row = recorders[0].rows[0]
    # Ride comfort as the summary gives it: the gate keeps the ride within max_accel and max_decel.
    assert 0.0 < row["accel_p95"] <= 1.0 + 0.05 and row["jerk_peak"] > 0.0 and row["safety_stops"] >= 0
    images = recorders[0].write(tmp_path / "pictures")
    assert len(images) == 1 and Path(images[0]).stat().st_size > 20_000


def test_a_person_crossing_the_chairs_path_is_let_by_and_the_mission_reached(tmp_path, ros_domain, monkeypatch):
    """A person who notices the chair late paces to and fro across its way south from triage; the chair
    waits or goes round, never touches them, and reaches both goals."""
    import json
    import time

    from geometry_msgs.msg import PoseArray
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Int32

    from lrm_nav.io.spin import BackgroundNode

    monkeypatch.setenv("ROS_DOMAIN_ID", str(ros_domain))
    layout = load_layout()
    layout["walkers"] = [{"waypoints": [[-26.5, -1.8], [-21.5, -1.8]], "speed": 1.0, "phase": 1.0, "kind": "late"}]
    layout_file = tmp_path / "layout.yaml"
    layout_file.write_text(yaml.safe_dump(layout))
    world = generate_world(1, 1.0, layout)
    files = write_world(world, tmp_path / "world")
    (tmp_path / "missions.yaml").write_text(yaml.safe_dump({"missions": {"crossing": {
        "start": "triage", "goals": [[-24.0, -4.0], [-22.0, -4.5]], "timeout": 90.0}}}))
    spec = bringup_spec(world, files, "noisy_or", ["crossing"], 0.3, camera_size=(48, 36))
    spec["missions_file"] = str(tmp_path / "missions.yaml")
    next(n for n in spec["nodes"] if n["executable"] == "field_sim")["params"]["layout"] = str(layout_file)
    path = tmp_path / "bringup.yaml"
    path.write_text(yaml.safe_dump(spec))
    with BackgroundNode("crossing_watcher", domain_id=ros_domain) as watcher:
        people = watcher.collect(PoseArray, "/lrm/sim/people", 10)
        odom = watcher.collect(Odometry, "/odom", 10)
        contacts = watcher.collect(Int32, "/lrm/sim/contacts", 10)
        code, results = run(path, log_dir=tmp_path / "logs", quiet=True)
        time.sleep(0.2)
    logs = "\n".join(p.read_text()[-3000:] for p in (tmp_path / "logs").glob("*.log"))
    assert code == 0 and results[0].reached, (results[0].reason if results else None, logs)
    # The person did cross the chair's way while it drove: within 2 m of it (the people are stamped with
    # the odometry they were placed beside).
    chair = {(o.header.stamp.sec, o.header.stamp.nanosec): o.pose.pose.position for o in odom}
    gaps = [min(((q.position.x - c.x) ** 2 + (q.position.y - c.y) ** 2) ** 0.5 for q in m.poses)
            for m in people if (c := chair.get((m.header.stamp.sec, m.header.stamp.nanosec))) is not None]
    assert gaps and min(gaps) < 2.0, min(gaps, default=None)
    assert contacts and contacts[-1].data == 0, json.dumps([c.data for c in contacts[-5:]])
