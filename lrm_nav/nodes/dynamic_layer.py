"""``dynamic_layer``: moving hazards from the live depth stream, on ``/lrm/risk/dynamic`` around the chair.

Depth returns in the clearance band that are not near a static obstacle (from
the latched ``/lrm/risk/static``) are lethal; cells clear when seen through or
after ``decay`` seconds. Publishes while frames arrive and the pose is fresh.
"""

from __future__ import annotations

import sys

from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node

from lrm_nav.core.layers.dynamic import DynamicMapper
from lrm_nav.io.camera_inputs import CameraInputs, OdomTracker, declare_cameras, placed_frames, publish_window
from lrm_nav.io.grid_msg import GridMessageError, drop_reason, grid_in_frame
from lrm_nav.io.ros import ERROR, LATCHED_QOS, LIVE_QOS, OK, NodeStartupError, StatusReporter, run_node


class DynamicLayerNode(Node):
    def __init__(self):
        super().__init__("dynamic_layer")
        self.declare_parameter("z_min", 0.10)
        self.declare_parameter("z_max", 1.80)
        self.declare_parameter("static_margin", 0.30)
        self.declare_parameter("decay", 1.0)
        self.declare_parameter("min_range", 0.3)
        self.declare_parameter("max_range", 8.0)
        self.declare_parameter("rate", 15.0)
        # Beyond INTERFACES.md: returns a cell needs to count as a hazard (depth noise is not a person).
        self.declare_parameter("min_points", 3)
        # Beyond INTERFACES.md: a surface rising less steeply than this is ground (a slope), not a hazard.
        self.declare_parameter("max_ground_angle", 35.0)
        self.declare_parameter("odom_timeout", 0.5)
        self.declare_parameter("resolution", 0.30)
        self.declare_parameter("window_size", 10.0)
        self.declare_parameter("world_frame", "map")
        p = lambda name: self.get_parameter(name).value  # noqa: E731
        self.status = StatusReporter(self)
        self.world_frame = p("world_frame")
        self.odom_timeout = float(p("odom_timeout"))
        try:
            for name in ("decay", "min_range", "max_range", "rate", "resolution", "window_size"):
                if not float(p(name)) > 0.0:
                    raise ValueError(f"{name} must be positive, got {p(name)}")
            if not p("z_max") > p("z_min"):
                raise ValueError(f"z_max ({p('z_max')}) must exceed z_min ({p('z_min')})")
            self.cameras = declare_cameras(self)
        except ValueError as err:
            raise NodeStartupError(f"dynamic_layer cannot start: {err}") from None
        self.mapper = DynamicMapper(float(p("window_size")), float(p("resolution")), float(p("z_min")),
                                    float(p("z_max")), float(p("static_margin")), float(p("decay")),
                                    float(p("min_range")), float(p("max_range")), int(p("min_points")),
                                    max_ground_angle_deg=float(p("max_ground_angle")))
        self.inputs = CameraInputs(self, self.status, self.cameras, None)
        self.odom = OdomTracker(self, self.status, self.world_frame)
        self.create_subscription(OccupancyGrid, "/lrm/risk/static", self._on_static, LATCHED_QOS)
        self.pub = self.create_publisher(OccupancyGrid, "/lrm/risk/dynamic", LIVE_QOS)
        self.create_timer(1.0 / float(p("rate")), self._on_timer)
        self.create_timer(1.0, self.status.publish)
        self.get_logger().info(f"moving hazards from cameras {list(self.cameras)}")

    def _on_static(self, msg: OccupancyGrid) -> None:
        try:
            self.mapper.set_static(*grid_in_frame(msg, self.world_frame))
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
            self.mapper.add_frame(self.cameras[frame.camera], frame.depth_m, frame.intrinsics, pose, now)
        publish_window(self, self.pub, self.mapper, self.odom, self.world_frame, now)
        self.status.report("dynamic", OK, "publishing")


def main(args=None):
    sys.exit(run_node(DynamicLayerNode, args))


if __name__ == "__main__":
    main()
