"""``static_layer``: static obstacles from the prior map, latched on ``/lrm/risk/static``.

The map comes from a PLY file (``map_file``, as RTAB-Map exports it) and/or a
``sensor_msgs/PointCloud2`` topic (``cloud_topic``, such as RTAB-Map's
``cloud_map``), both in ``world_frame``. Published at start (from the file) and
again whenever a new cloud arrives. ``keepout`` polygons are always lethal.
"""

from __future__ import annotations

import sys

import numpy as np
from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from lrm_nav.core.grid import LETHAL, GridGeometry
from lrm_nav.core.layers.static import static_layer
from lrm_nav.core.settings import SettingsError
from lrm_nav.core.stack import StaticLayerSettings
from lrm_nav.io.cloud_msg import CloudMessageError, points_from_cloud
from lrm_nav.io.grid_msg import msg_from_grid
from lrm_nav.io.ply import PlyError, read_ply_points
from lrm_nav.io.ros import ERROR, LATCHED_QOS, OK, NodeStartupError, StatusReporter, run_node
from lrm_nav.io.ros_params import declare_settings


class StaticLayerNode(Node):
    def __init__(self):
        super().__init__("static_layer")
        self.status = StatusReporter(self)
        try:
            self.settings = s = declare_settings(self, StaticLayerSettings)
            if not s.map_file and not s.cloud_topic:
                raise ValueError("neither map_file nor cloud_topic is set: no prior map to build from")
            self.geometry = GridGeometry.covering(*s.area.extent, s.window.resolution)
            self.file_points = read_ply_points(s.map_file) if s.map_file else np.zeros((0, 3))
        except (SettingsError, ValueError, PlyError) as err:
            raise NodeStartupError(f"static map not published: {err}") from None
        self.world_frame = s.window.world_frame
        self.pub = self.create_publisher(OccupancyGrid, "/lrm/risk/static", LATCHED_QOS)
        if s.cloud_topic:
            # Volatile reliable matches both latched and plain publishers of the cloud.
            self.create_subscription(PointCloud2, s.cloud_topic, self._on_cloud,
                                     QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        if s.map_file:
            self._publish(self.file_points, f"{len(self.file_points)} points from {s.map_file}")
        self.create_timer(1.0, self.status.publish)

    def _on_cloud(self, msg: PointCloud2) -> None:
        if msg.header.frame_id != self.world_frame:
            self.status.report("cloud", ERROR, f"dropped a cloud in frame '{msg.header.frame_id}', expected "
                                               f"world_frame '{self.world_frame}'")
            return
        try:
            points = points_from_cloud(msg)
        except CloudMessageError as err:
            self.status.report("cloud", ERROR, f"dropped a malformed cloud: {err}")
            return
        self._publish(np.concatenate([self.file_points, points]), f"{len(points)} cloud points"
                      + (f" and {len(self.file_points)} from the map file" if len(self.file_points) else ""))

    def _publish(self, points: np.ndarray, source: str) -> None:
        risk = static_layer(points, self.geometry, self.settings.band)
        self.pub.publish(msg_from_grid(risk, self.geometry, self.world_frame, self.get_clock().now().to_msg()))
        lethal = int((risk >= LETHAL).sum())
        zones = len(self.settings.band.keepouts())
        self.status.report("map", OK, f"published {self.geometry.width}x{self.geometry.height} static map from "
                                      f"{source}: {lethal} lethal cells, {zones} keep-out zones")
        self.get_logger().info(f"static map from {source}: {lethal} lethal cells")


def main(args=None):
    sys.exit(run_node(StaticLayerNode, args, StaticLayerSettings))


if __name__ == "__main__":
    main()
