"""static_layer as its own process: a PLY prior map and a live PointCloud2 in, the latched grid out."""

import numpy as np
from nav_msgs.msg import OccupancyGrid
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from lrm_nav.io.cloud_msg import cloud_from_points
from lrm_nav.io.ply import write_ply_points
from lrm_nav.io.ros import LATCHED_QOS
from lrm_nav.orchestration.process import wait_for


def grid(msg):
    return np.array(msg.data).reshape(msg.info.height, msg.info.width)


def test_prior_map_keepout_and_cloud_updates(ros, launch, tmp_path):
    # Ground everywhere in x, y in [0, 4) at 0.25 m spacing, and a 1 m tall wall along x = 2.1.
    gx, gy = np.meshgrid(np.arange(0.125, 4.0, 0.25), np.arange(0.125, 4.0, 0.25))
    ground = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    wall = np.array([[2.1, y, z] for y in np.arange(0.05, 2.0, 0.1) for z in (0.3, 0.9)])
    roof = np.array([[3.5, 3.5, 2.6]])  # above the clearance band
    ply = write_ply_points(tmp_path / "map.ply", np.vstack([ground, wall, roof]))
    keepout = "[[[0.0, 3.0], [1.0, 3.0], [1.0, 4.0], [0.0, 4.0]]]"
    proc = launch("static_layer", params={"map_file": str(ply), "extent": [0.0, 0.0, 6.0, 4.0],
                                          "resolution": 0.5, "keepout": keepout})
    grids = ros.collect(OccupancyGrid, "/lrm/risk/static", LATCHED_QOS)
    assert wait_for(lambda: grids, 20.0), proc.log()
    g = grid(grids[-1])
    assert g.shape == (8, 12)
    # Cells are 0.5 m: the wall at x = 2.1 is column 4, rows 0..3 (y < 2); ground elsewhere in x < 4.
    assert (g[0:4, 4] == 100).all() and (g[4:, 4] == 0).all()
    assert (g[0:6, 0:4] == 0).all()
    assert (g[6:8, 0:2] == 100).all()  # the keep-out square x in [0, 1], y in [3, 4] ...
    assert (g[6:8, 3] == 0).all()  # ... and no more
    assert (g[:, 8:] == -1).all()  # x >= 4: never observed (the roof point alone does not count)

    # A live cloud (RTAB-Map's cloud_map) adds a post at (5.2, 1.2) on observed ground; republished.
    pub = ros.node.create_publisher(PointCloud2, "/cloud_map", QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
    proc2 = launch("static_layer", params={"map_file": str(ply), "cloud_topic": "/cloud_map",
                                           "extent": [0.0, 0.0, 6.0, 4.0], "resolution": 0.5})
    cloud = cloud_from_points(np.array([[5.2, 1.2, 0.0], [5.2, 1.2, 0.5], [5.7, 1.2, 0.0]]), "map")
    before = len(grids)
    assert wait_for(lambda: len(grids) > before, 20.0), proc2.log()  # proc2's file-only map
    n = len(grids)

    def sent():
        pub.publish(cloud)
        return len(grids) > n

    assert wait_for(sent, 20.0, interval=0.3), proc2.log()
    g = grid(grids[-1])
    assert g[2, 10] == 100 and g[2, 11] == 0 and g[0:4, 4].min() == 100
    # A cloud in another frame is dropped with one line, and the node lives on.
    pub.publish(cloud_from_points(np.zeros((1, 3)), "odom"))
    assert wait_for(lambda: "cloud: refused: cloud in the wrong frame (frame 'odom'" in proc2.log(), 10.0)
    assert proc.alive() and proc2.alive()


def test_no_map_source_or_bad_keepout_is_one_fatal_line(launch, tmp_path):
    a = launch("static_layer")
    b = launch("static_layer", params={"map_file": str(tmp_path / "none.ply")})
    c = launch("static_layer", params={"cloud_topic": "/cloud_map", "keepout": "[[[0, 0], [1, 1]]]"})
    for proc, reason in ((a, "neither map_file nor cloud_topic"), (b, "PLY file not found"), (c, "at least 3")):
        assert wait_for(lambda: not proc.alive(), 20.0)
        assert proc.returncode() == 1 and reason in proc.log() and "Traceback" not in proc.log(), proc.log()
