"""terrain_layer as its own process: label images (topic) or a real SegFormer forward pass, checked by hand."""

import numpy as np
from helpers.camera_publisher import LOOK_DOWN_PARAMS, CameraPublisher
from nav_msgs.msg import OccupancyGrid
from helpers.segformer_model import tiny_segformer

from lrm_nav.io.ros import LIVE_QOS
from lrm_nav.orchestration.process import wait_for

GRASS, ROAD = 9, 6


def lit(msg):
    grid = np.array(msg.data).reshape(msg.info.height, msg.info.width)
    return grid, np.argwhere(grid >= 0)


def cell_value(msg, grid, x, y):
    col = int((x - msg.info.origin.position.x) // msg.info.resolution)
    row = int((y - msg.info.origin.position.y) // msg.info.resolution)
    return grid[row, col]


def test_label_topic_cells_by_hand_and_bad_frames(ros, launch):
    cam = CameraPublisher(ros.node)
    grids = ros.collect(OccupancyGrid, "/lrm/risk/terrain", LIVE_QOS)
    labels = np.full((20, 20), ROAD, np.uint8)
    labels[:, :10] = GRASS  # image left = the chair's left (+y)
    depth = np.full((20, 20), 2.0)
    state = {"bad": False}

    def tick():
        cam.publish_odom()
        if state["bad"]:
            cam.publish_frame(depth, labels=np.zeros((20, 20, 3), np.uint8), label_encoding="rgb8",
                              depth_encoding="32FC1")
        else:
            cam.publish_frame(depth, labels=labels)

    ros.every(0.05, tick)
    proc = launch("terrain_layer", params={"label_source": "topic", **LOOK_DOWN_PARAMS})
    assert wait_for(lambda: len(grids) >= 3, 20.0), proc.log()
    msg = grids[-1]
    assert msg.header.frame_id == "map" and (msg.info.width, msg.info.height) == (34, 34)
    grid, cells = lit(msg)
    # The 20 x 20 footprint covers x, y in [-0.95, 0.95]: the 8 x 8 cells from -1.2 to 1.2.
    assert len(cells) == 64
    for x in (-1.05, -0.45, 0.15, 1.05):
        assert cell_value(msg, grid, x, 0.15) == 20 and cell_value(msg, grid, x, 1.05) == 20
        assert cell_value(msg, grid, x, -0.15) == 5 and cell_value(msg, grid, x, -1.05) == 5
    assert cell_value(msg, grid, 2.0, 2.0) == -1

    # A label image in an encoding that holds no class ids: one error line, frames dropped, node alive.
    state["bad"] = True
    line = "camera/segmentation/image_raw: refused: image encoding unsupported ('rgb8'"
    assert wait_for(lambda: line in proc.log(), 10.0), proc.log()
    assert proc.alive()
    assert proc.log().count(line) == 1


def test_segformer_forward_pass_feeds_the_layer(ros, launch, tmp_path):
    model = tiny_segformer(tmp_path / "grass_model", force_class=GRASS)
    cam = CameraPublisher(ros.node)
    grids = ros.collect(OccupancyGrid, "/lrm/risk/terrain", LIVE_QOS)
    rgb = np.random.default_rng(0).integers(0, 256, (20, 20, 3), dtype=np.uint8)

    def tick():
        cam.publish_odom()
        cam.publish_frame(np.full((20, 20), 2.0), rgb=rgb)

    ros.every(0.1, tick)
    proc = launch("terrain_layer", params={"label_source": "segformer", "model_path": str(model),
                                           "device": "auto", "rate": 5.0, **LOOK_DOWN_PARAMS})
    assert wait_for(lambda: grids, 60.0), proc.log()
    grid, cells = lit(grids[-1])
    assert len(cells) == 64 and set(grid[grid >= 0].tolist()) == {20}
    assert "SegFormer" in proc.log() and "on cpu" in proc.log()


def test_missing_model_or_cost_table_is_one_fatal_line(launch, tmp_path):
    a = launch("terrain_layer", params={"label_source": "segformer", "model_path": str(tmp_path / "none")})
    table = tmp_path / "costs.yaml"
    table.write_text("classes:\n  0: [wall, 100]\n  2: [sky, null]\n")
    b = launch("terrain_layer", params={"label_source": "topic", "cost_table": str(table)})
    for proc, reason in ((a, "no SegFormer model at"), (b, "no cost for class ids [1]")):
        assert wait_for(lambda: not proc.alive(), 60.0)
        assert proc.returncode() == 1
        assert reason in proc.log() and "Traceback" not in proc.log(), proc.log()

