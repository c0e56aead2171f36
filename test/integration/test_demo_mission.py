"""The demo's graph (field_sim, the four layers, risk_fusion, safety_monitor, mppi_controller) over DDS, a
short mission."""

import time
from pathlib import Path

import numpy as np
import yaml

from lrm_nav.orchestration.bringup import run
from lrm_nav.demo.cli import bringup_spec, recorded_cameras
from lrm_nav.sim.world import generate_world
from lrm_nav.sim.world_files import load_layout, write_world


MODEL = (Path(__file__).resolve().parents[1] / "data" / "models" / "ade20k_deeplabv3_mnv2"
         / "deeplabv3_mnv2_ade20k_150.onnx")


def test_a_short_mission_is_reached_through_the_real_graph(tmp_path, ros_domain, monkeypatch, launch):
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
        recorders.append(MissionRecorder(node, site, world.wall_boxes(), tmp_path / "bag", recorded_cameras()))
        return recorders[-1]

    code, results = run(path, log_dir=tmp_path / "logs", quiet=True, recorder_factory=recorder)
    recorders[0].close()
    logs = "\n".join(p.read_text()[-2000:] for p in (tmp_path / "logs").glob("*.log"))
    assert code == 0, logs
    assert len(results) == 1 and results[0].reached and results[0].goals_reached == 2
    end = results[0].path[-1]
    assert abs(end[1] - -22.0) < 0.5 and abs(end[2] - -4.0) < 0.5
    # What the demo records: a bag a reader opens with every topic it names, and a picture per mission.
    from lrm_nav.io.bags import open_bag, read_messages

    reader = open_bag(tmp_path / "bag")
    counts = {c.topic: c.msgcount for c in reader.connections}
    depth_topic = "/cam_side_left/depth/image_raw/compressedDepth"
    stamps = [stamp for _, stamp, _ in read_messages(reader, [depth_topic])]
    reader.close()
    cameras = [f"/{ns}/color/image_raw/compressed" for ns in recorded_cameras()]
    for topic in ("/lrm/risk/slope", "/lrm/risk/static", "/lrm/risk/terrain", "/lrm/risk/dynamic", "/lrm/risk/fused",
                  "/lrm/route", "/lrm/mppi/plan", "/odom", "/cmd_vel", "/cmd_vel_nav", "/lrm/safety/state",
                  "/lrm/mission/status", "/cam_left/depth/image_raw/compressedDepth", "/lrm/pose", "/lrm/sim/truth",
                  "/tf", "/tf_static", *cameras):
        assert counts.get(topic, 0) > 0, (topic, counts)
    # The frames a viewer shows the chair and its cameras by: map -> odom -> base_link -> each camera.
    from lrm_nav.io.tf_buffer import TfBuffer

    reader = open_bag(tmp_path / "bag")
    frames = TfBuffer(cache_time=1e9)
    for topic, _, msg in read_messages(reader, ["/tf", "/tf_static"]):
        frames.add_message(msg, static=topic == "/tf_static")
    reader.close()
    for ns in recorded_cameras():
        assert frames.can_transform("map", f"{ns}_color_optical_frame"), (ns, frames.frames())
    assert counts["/lrm/risk/slope"] == 1  # latched, once
    assert "/cam_left/depth/image_raw" not in counts  # the cameras go in compressed, not raw too
    # Every frame: field_sim renders at 5 Hz.
    rate = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9)
    assert 4.0 < rate < 6.0, rate
    replay_into_the_camera_consumers(tmp_path / "bag", launch, ros_domain)
    row = recorders[0].rows[0]
    # Ride comfort as the summary gives it: the gate keeps the ride within max_accel and max_decel.
    assert 0.0 < row["accel_p95"] <= 1.0 + 0.05 and row["jerk_peak"] > 0.0 and row["safety_stops"] >= 0
    images = recorders[0].write(tmp_path / "pictures")
    assert len(images) == 1 and Path(images[0]).stat().st_size > 20_000


def replay_into_the_camera_consumers(bag, launch, domain: int):
    """The demo's bag played into terrain_layer (the real ADE20K model on the decoded colour), dynamic_layer
    and the safety monitor, each reading image_transport's compressed topics as from a field bag."""
    from nav_msgs.msg import OccupancyGrid
    from std_msgs.msg import String

    from lrm_nav.io.config import node_files
    from lrm_nav.io.ros import LIVE_QOS
    from lrm_nav.io.spin import BackgroundNode
    from lrm_nav.orchestration.process import wait_for

    compressed = {"image_transport": "compressed", "image_qos": "sensor_data"}
    with BackgroundNode("demo_bag_watcher", domain_id=domain) as watcher:
        terrain = watcher.collect(OccupancyGrid, "/lrm/risk/terrain", LIVE_QOS)
        dynamic = watcher.collect(OccupancyGrid, "/lrm/risk/dynamic", LIVE_QOS)
        states = watcher.collect(String, "/lrm/safety/state", LIVE_QOS)
        nodes = [launch("terrain_layer", params_file=node_files("terrain_layer"),
                        params={"model_path": str(MODEL), **compressed}),
                 launch("dynamic_layer", params_file=node_files("dynamic_layer"), params=compressed),
                 launch("safety_monitor", params_file=node_files("safety_monitor"), params=compressed)]
        for proc, started in zip(nodes, ("terrain from", "moving hazards", "guarding")):
            assert wait_for(lambda: started in proc.log(), 90.0), proc.log()
        time.sleep(2.0)
        replay = launch("bag_replay", params={"bag": str(bag), "loop": True})
        assert wait_for(lambda: len(terrain) > 3 and len(dynamic) > 5, 60.0), replay.log() + nodes[0].log()
        # The model's labels became costs on the ground before the chair (the demo starts on clear ground).
        assert max(int((np.array(m.data) >= 0).sum()) for m in terrain) > 20
        # The monitor got every camera's depth, the side ones too: it left "no depth" behind.
        assert wait_for(lambda: states and "no depth" not in states[-1].data and "stale" not in states[-1].data,
                        20.0), (states[-1].data if states else None, nodes[2].log())
    assert all("Traceback" not in p.log() and "refused" not in p.log() for p in nodes), [p.log() for p in nodes]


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
    # 33-79 s here on an idle machine, and two of seven runs over 90 s (2.5 m to go at 80 s; CI timed out
    # at 90 s too): the chair turns on the spot after the gaps the person leaves (up to 485 degrees one
    # way) before it gets across. The twirling critic (not on by default) cut that; the time is the stack's.
    (tmp_path / "missions.yaml").write_text(yaml.safe_dump({"missions": {"crossing": {
        "start": "triage", "goals": [[-24.0, -4.0], [-22.0, -4.5]], "timeout": 150.0}}}))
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
