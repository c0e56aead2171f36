"""``dynamic_layer``: moving hazards from the live depth stream, on ``/lrm/risk/dynamic`` around the chair.

Depth returns in the clearance band that are not near a static obstacle (from
the latched ``/lrm/risk/static``) are lethal; cells clear when seen through or
after ``decay`` seconds. Publishes while frames arrive and the pose is fresh.
"""

from __future__ import annotations

import sys

from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node

from lrm_nav.core.pipeline import DynamicStage
from lrm_nav.core.settings import SettingsError
from lrm_nav.core.stack import DynamicLayerSettings
from lrm_nav.io.camera_inputs import CameraInputs, OdomTracker, placed_frames, publish_window
from lrm_nav.io.grid_msg import GridMessageError, drop_reason, grid_in_frame
from lrm_nav.io.ros import ERROR, LATCHED_QOS, LIVE_QOS, OK, NodeStartupError, StatusReporter, run_node
from lrm_nav.io.ros_params import declare_settings


class DynamicLayerNode(Node):
    def __init__(self):
        super().__init__("dynamic_layer")
        self.status = StatusReporter(self)
        try:
            settings = declare_settings(self, DynamicLayerSettings)
        except SettingsError as err:
            raise NodeStartupError(f"dynamic_layer cannot start: {err}") from None
        camera = settings.camera
        self.world_frame = camera.window.world_frame
        self.odom_timeout = camera.odom_timeout
        self.stage = DynamicStage(settings)
        self.inputs = CameraInputs(self, self.status, self.stage.cameras, None, sync_slop=0.0)
        self.odom = OdomTracker(self, self.status, self.world_frame)
        self.create_subscription(OccupancyGrid, "/lrm/risk/static", self._on_static, LATCHED_QOS)
        self.pub = self.create_publisher(OccupancyGrid, "/lrm/risk/dynamic", LIVE_QOS)
        self.create_timer(1.0 / camera.rate, self._on_timer)
        self.create_timer(1.0, self.status.publish)
        self.get_logger().info(f"moving hazards from cameras {list(self.stage.cameras)}")

    def _on_static(self, msg: OccupancyGrid) -> None:
        try:
            self.stage.set_static(*grid_in_frame(msg, self.world_frame))
        except GridMessageError as err:
            self.status.report("static map", ERROR, drop_reason(err))
            return
        self.status.report("static map", OK, "static obstacles known")

    def _on_timer(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        placed = placed_frames(self.inputs, self.odom, self.status, now, self.odom_timeout, "dynamic")
        if not placed:
            return
        for frame, pose in placed:
            self.stage.add_frame(frame.camera, frame.depth_m, frame.intrinsics, pose, now)
        publish_window(self, self.pub, self.stage, self.odom, self.world_frame, now)
        self.status.report("dynamic", OK, "publishing")


def main(args=None):
    sys.exit(run_node(DynamicLayerNode, args, DynamicLayerSettings))


if __name__ == "__main__":
    main()
