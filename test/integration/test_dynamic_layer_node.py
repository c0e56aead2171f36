"""dynamic_layer as its own process: a person in the depth stream, the static margin, clearing, bad input."""

import numpy as np
from helpers.camera_publisher import CameraPublisher
from nav_msgs.msg import OccupancyGrid

from lrm_nav.core.camera import Intrinsics
from lrm_nav.core.grid import GridGeometry
from lrm_nav.io.grid_msg import msg_from_grid
from lrm_nav.io.ros import LATCHED_QOS, LIVE_QOS
from lrm_nav.orchestration.process import wait_for

# As in test/core/layers/test_dynamic.py: a forward camera 0.6 m up, 20 x 10 pixels, f = 10; a person
# 3.1 m ahead in columns 8..11 fills window cells (rows 15..18, column 27).
K = Intrinsics(10.0, 10.0, 9.5, 4.5, 20, 10)
PARAMS = {"camera.xyz": [0.0, 0.0, 0.6], "camera.rpy": [0.0, 0.0, 0.0]}
PERSON_CELLS = {(15, 27), (16, 27), (17, 27), (18, 27)}


def person():
    depth = np.full((10, 20), np.nan, np.float32)
    depth[:, 8:12] = 3.1
    return depth


def lethal(msg):
    grid = np.array(msg.data).reshape(msg.info.height, msg.info.width)
    return {tuple(c) for c in np.argwhere(grid == 100)}


def test_person_detected_cleared_and_bad_frames_dropped(ros, launch):
    cam = CameraPublisher(ros.node, intrinsics=K)
    grids = ros.collect(OccupancyGrid, "/lrm/risk/dynamic", LIVE_QOS)
    scene = {"depth": person(), "encoding": "32FC1"}

    def tick():
        cam.publish_odom()
        cam.publish_frame(scene["depth"], depth_encoding=scene["encoding"])

    ros.every(0.05, tick)
    proc = launch("dynamic_layer", params=PARAMS)
    assert wait_for(lambda: grids and lethal(grids[-1]) == PERSON_CELLS, 20.0), proc.log()
    assert (grids[-1].info.origin.position.x, grids[-1].info.origin.position.y) == (-5.1, -5.1)

    # The person walks away: the camera now sees a wall 4.5 m ahead through where they stood.
    scene["depth"] = np.full((10, 20), 4.5, np.float32)
    n = len(grids)
    assert wait_for(lambda: len(grids) > n + 2 and not (lethal(grids[-1]) & PERSON_CELLS), 10.0)
    grid = np.array(grids[-1].data).reshape(34, 34)
    assert all(grid[c] == 0 for c in PERSON_CELLS)

    # A depth image in an encoding that is no depth: one error line, dropped, the node lives on.
    scene["encoding"] = "mono8"
    scene["depth"] = np.zeros((10, 20))
    line = "camera/depth/image_raw: refused: image encoding unsupported ('mono8'"
    assert wait_for(lambda: line in proc.log(), 10.0), proc.log()
    assert proc.log().count(line) == 1 and proc.alive()


def test_static_obstacles_are_not_moving_hazards(ros, launch):
    static_g = GridGeometry(0.3, 34, 34, -5.1, -5.1)
    static = np.zeros(static_g.shape, np.float32)
    static[16, 27] = 100.0  # a tent pole where the "person" stands: it is the pole the camera sees
    ros.node.create_publisher(OccupancyGrid, "/lrm/risk/static", LATCHED_QOS).publish(
        msg_from_grid(static, static_g, "map"))
    cam = CameraPublisher(ros.node, intrinsics=K)
    grids = ros.collect(OccupancyGrid, "/lrm/risk/dynamic", LIVE_QOS)

    def tick():
        cam.publish_odom()
        cam.publish_frame(person(), depth_encoding="16UC1")

    ros.every(0.05, tick)
    proc = launch("dynamic_layer", params=PARAMS)
    assert wait_for(lambda: "static obstacles known" in proc.log() or len(grids) > 10, 20.0)
    assert wait_for(lambda: grids and lethal(grids[-1]) == {(18, 27)}, 20.0), \
        f"{lethal(grids[-1]) if grids else None}\n{proc.log()}"
