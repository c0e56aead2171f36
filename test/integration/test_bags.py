"""bag_replay: a real rosbag2 (sqlite3), our recorded field bag (mcap) through the stack, and bad bags."""

import shutil
import time
from pathlib import Path

import numpy as np
from geometry_msgs.msg import Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from std_msgs.msg import String

from lrm_nav.io.config import node_files
from lrm_nav.io.ros import LIVE_QOS
from lrm_nav.orchestration.process import wait_for

JACKAL = Path(__file__).resolve().parents[1] / "data" / "jackal_odom_imu_rosbag2"
FIELD_BAG = Path(__file__).resolve().parents[1] / "data" / "field_intake_bag"
BAG_CAMERAS = ["cam_left", "cam_right"]  # the field bag was recorded with the forward pair only


def test_replays_a_real_rosbag2_with_its_timing_sped_up(ros, launch):
    stamps = []
    ros.node.create_subscription(Odometry, "/jackal_velocity_controller/odom",
                                 lambda m: stamps.append((time.monotonic(), m)), 100)
    proc = launch("bag_replay", params={"bag": str(JACKAL), "rate": 10.0,
                                        "topics": ["/jackal_velocity_controller/odom"]})
    assert wait_for(lambda: len(stamps) > 300, 20.0), proc.log()
    assert stamps[0][1].header.frame_id == "odom" and stamps[0][1].child_frame_id == "base_link"
    # Recorded at 50 Hz: played at x10, 300 messages (6 s of the drive) take about 0.6 s.
    wall = stamps[300][0] - stamps[0][0]
    bag = (stamps[300][1].header.stamp.sec + stamps[300][1].header.stamp.nanosec * 1e-9
           - stamps[0][1].header.stamp.sec - stamps[0][1].header.stamp.nanosec * 1e-9)
    assert abs(wall - bag / 10.0) < 0.25, (wall, bag)
    assert "playing" in proc.log()


def test_bad_bags_are_one_clear_error(launch, tmp_path):
    truncated = tmp_path / "truncated"
    shutil.copytree(JACKAL, truncated)
    db = next(truncated.glob("*.db3"))
    db.write_bytes(db.read_bytes()[:4096])
    cases = [("missing", tmp_path / "none", "bag not found"),
             ("truncated", truncated, "bag_replay:"),
             ("filter", JACKAL, "nothing to play")]
    procs = []
    for name, path, reason in cases:
        params = {"bag": str(path)}
        if name == "filter":
            params["topics"] = ["/no_such_topic"]
        procs.append((launch("bag_replay", params=params), reason))
    for proc, reason in procs:
        assert wait_for(lambda: not proc.alive(), 20.0), proc.log()
        assert proc.returncode() == 1 and reason in proc.log() and "Traceback" not in proc.log(), proc.log()


def test_unknown_message_type_is_refused(launch, tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer

    path = tmp_path / "custom"
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection("/thing", "no_such_msgs/msg/Thing", msgdef="int32 value",
                                 rihs01="RIHS01_" + "0" * 64)
    writer.write(conn, 1, b"\x00\x01\x00\x00\x2a\x00\x00\x00")
    writer.close()
    proc = launch("bag_replay", params={"bag": str(path)})
    assert wait_for(lambda: not proc.alive(), 20.0)
    assert "unknown message type 'no_such_msgs/msg/Thing'" in proc.log(), proc.log()


def test_recorded_field_bag_through_layers_fusion_and_controller(ros, launch):
    """The bag of an intake drive (scripts/record_bag, 48 x 36 cameras) replayed through terrain_layer
    (label topic), dynamic_layer, risk_fusion and mppi_controller, as CI's end-to-end check."""
    terrain = ros.collect(OccupancyGrid, "/lrm/risk/terrain", LIVE_QOS)
    dynamic = ros.collect(OccupancyGrid, "/lrm/risk/dynamic", LIVE_QOS)
    fused = ros.collect(OccupancyGrid, "/lrm/risk/fused", LIVE_QOS)
    status = ros.collect(String, "/lrm/mission/status", LIVE_QOS)
    cmds = ros.collect(Twist, "/cmd_vel_nav", LIVE_QOS)
    nodes = [
        # The bag's cameras were recorded best effort: the layers subscribe as image_qos sensor_data says.
        (launch("terrain_layer", params_file=node_files("terrain_layer"),
                params={"label_source": "topic", "image_qos": "sensor_data"}), "terrain from"),
        (launch("dynamic_layer", params_file=node_files("dynamic_layer"),
                params={"image_qos": "sensor_data", "cameras": BAG_CAMERAS}),
         "moving hazards"),
        (launch("risk_fusion", params_file=node_files("risk_fusion"),
                params={"required_layers": ["terrain", "dynamic"]}), "fusing"),
        (launch("mppi_controller", params_file=node_files("mppi_controller")), "MPPI 1000 x 40"),
    ]
    # Every node up (and a moment for discovery) before the bag plays: its first goal must not be missed.
    for proc, started in nodes:
        assert wait_for(lambda: started in proc.log(), 60.0), proc.log()
    time.sleep(2.0)
    # In a loop: the bag's goals are in its first two seconds, and on a loaded machine the controller can
    # take longer than that to discover a publisher that has just started (CI once lost all three).
    replay = launch("bag_replay", params={"bag": str(FIELD_BAG), "rate": 1.0, "loop": True})
    assert wait_for(lambda: len(fused) > 10 and len(terrain) > 5 and len(dynamic) > 5, 40.0), replay.log()
    # Terrain: the costs of what the sim's cameras see (road 5, path 5, earth 40, grass 20, dirt track 35,
    # rock 65, tent and person 100), unknown elsewhere.
    seen = set()
    for msg in terrain:
        seen |= set(np.unique(np.array(msg.data)).tolist())
    assert seen <= {-1, 0, 5, 20, 35, 40, 65, 100} and len(seen - {-1}) >= 1
    assert max(int((np.array(m.data) >= 0).sum()) for m in terrain) > 30
    for msg in dynamic:
        assert set(np.unique(np.array(msg.data)).tolist()) <= {-1, 0, 100}
    assert all((m.info.width, m.info.height) == (34, 34) for m in fused)
    # The controller took the bag's goal and drove towards it.
    assert wait_for(lambda: any(c.linear.x > 0.05 for c in cmds), 20.0)
    assert any('"state": "active"' in s.data for s in status)


def compressed_copy(source: Path, target: Path, depth_topic: str) -> dict:
    """The field bag as a field bag from a real driver holds it: colour as image_transport's compressed (JPEG),
    depth as compressedDepth (PNG) under ``<ns>/<depth_topic>``, the rest unchanged. Returns the sizes
    (bytes) of the cameras' images before and after."""
    from sensor_msgs.msg import Image

    from lrm_nav.io.bags import BagWriter, open_bag, read_messages
    from lrm_nav.io.image_msg import color_from_msg, compressed_depth_msg, compressed_msg

    sizes = {"raw": 0, "compressed": 0}
    reader = open_bag(source)
    writer = BagWriter(target)
    try:
        for topic, stamp, msg in read_messages(reader):
            if isinstance(msg, Image) and topic.endswith("/depth/image_raw"):
                ns = topic[: -len("/depth/image_raw")]
                depth = np.frombuffer(bytes(msg.data), np.uint16).reshape(msg.height, msg.width)
                out = compressed_depth_msg(depth, msg.header.frame_id, msg.header.stamp)
                topic = f"{ns}/{depth_topic}/compressedDepth"
            elif isinstance(msg, Image) and topic.endswith("/color/image_raw"):
                out = compressed_msg(color_from_msg(msg), msg.header.frame_id, msg.header.stamp)
                topic += "/compressed"
            else:
                writer.write(topic, msg, stamp)
                continue
            sizes["raw"] += len(msg.data)
            sizes["compressed"] += len(out.data)
            writer.write(topic, out, stamp)
    finally:
        writer.close()
        reader.close()
    return sizes


def test_a_field_bag_of_compressed_realsense_topics_feeds_the_camera_layers(ros, launch, tmp_path):
    """A bag as a RealSense on the chair records it (compressed colour, compressedDepth aligned depth) is
    replayed into the camera layers and the safety monitor, with only depth_topic and image_transport set."""
    sizes = compressed_copy(FIELD_BAG, tmp_path / "compressed", "aligned_depth_to_color/image_raw")
    assert sizes["compressed"] < sizes["raw"] / 2
    terrain = ros.collect(OccupancyGrid, "/lrm/risk/terrain", LIVE_QOS)
    dynamic = ros.collect(OccupancyGrid, "/lrm/risk/dynamic", LIVE_QOS)
    states = ros.collect(String, "/lrm/safety/state", LIVE_QOS)
    camera = {"image_qos": "sensor_data", "depth_topic": "aligned_depth_to_color/image_raw",
              "image_transport": "compressed", "cameras": BAG_CAMERAS}
    nodes = [launch("terrain_layer", params_file=node_files("terrain_layer"),
                    params={"label_source": "topic", **camera}),
             launch("dynamic_layer", params_file=node_files("dynamic_layer"), params=camera),
             launch("safety_monitor", params_file=node_files("safety_monitor"), params={**camera, "imu_topic": ""})]
    for proc, started in zip(nodes, ("terrain from", "moving hazards", "guarding")):
        assert wait_for(lambda: started in proc.log(), 60.0), proc.log()
    time.sleep(2.0)
    replay = launch("bag_replay", params={"bag": str(tmp_path / "compressed"), "loop": True})
    assert wait_for(lambda: len(terrain) > 5 and len(dynamic) > 5, 40.0), replay.log() + nodes[0].log()
    assert max(int((np.array(m.data) >= 0).sum()) for m in terrain) > 30
    # The monitor sees depth: it leaves "no depth yet" behind (the bag has no /cmd_vel_nav to pass on).
    assert wait_for(lambda: states and "no depth" not in states[-1].data, 20.0), nodes[2].log()
    assert all("Traceback" not in p.log() for p in nodes)
