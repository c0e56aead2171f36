"""``static_layer``: static obstacles from the prior map, latched on ``/lrm/risk/static``.

The map comes from a PLY file (``map_file``, as RTAB-Map exports it) and/or a
``sensor_msgs/PointCloud2`` topic (``cloud_topic``, such as RTAB-Map's
``cloud_map``), both in ``world_frame``. Published when activated (from the file) and
again whenever a new cloud arrives. ``keepout`` polygons are always lethal. A refused
cloud (wrong frame, malformed, too large) leaves the published map as it was.
"""

from __future__ import annotations

import sys

import numpy as np
from nav_msgs.msg import OccupancyGrid
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from lrm_nav.core.grid import LETHAL, GridGeometry
from lrm_nav.core.layers.static import static_layer
from lrm_nav.core.stack import StaticLayerSettings
from lrm_nav.io.grid_msg import msg_from_grid
from lrm_nav.io.inputs import InputGuard
from lrm_nav.io.lifecycle import ManagedNode
from lrm_nav.io.ply import PlyError, read_ply_points
from lrm_nav.io.ros import LATCHED_QOS, OK, NodeStartupError, run_node


class StaticLayerNode(ManagedNode):
    SETTINGS = StaticLayerSettings

    def __init__(self):
        super().__init__("static_layer")

    def configure(self, s: StaticLayerSettings) -> None:
        if not s.map_file and not s.cloud_topic:
            raise NodeStartupError("static map not published: neither map_file nor cloud_topic is set: no prior "
                                   "map to build from")
        try:
            self.file_points = read_ply_points(s.map_file) if s.map_file else np.zeros((0, 3))
        except PlyError as err:
            raise NodeStartupError(f"static map not published: {err}") from None
        self.geometry = GridGeometry.covering(*s.area.extent, s.window.resolution)
        self.world_frame = s.window.world_frame
        self.guard = InputGuard(self.status, s.bounds, self.world_frame)
        self.pub = self.publisher(OccupancyGrid, "/lrm/risk/static", LATCHED_QOS)
        if s.cloud_topic:
            # Volatile reliable matches both latched and plain publishers of the cloud.
            self.subscription(PointCloud2, s.cloud_topic, self._on_cloud,
                              QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))

    _logged_lethal = None  # the lethal count last logged: one line when the map changes, not per cloud

    def activate(self) -> None:
        if self.settings.map_file:
            self._publish(self.file_points, f"{len(self.file_points)} points from {self.settings.map_file}")

    def _on_cloud(self, msg: PointCloud2) -> None:
        points = self.guard.cloud("cloud", msg)
        if points is None or not self.active:
            return
        self.guard.accept("cloud", f"{len(points)} points")
        self._publish(np.concatenate([self.file_points, points]), f"{len(points)} cloud points"
                      + (f" and {len(self.file_points)} from the map file" if len(self.file_points) else ""))

    def _publish(self, points: np.ndarray, source: str) -> None:
        risk = static_layer(points, self.geometry, self.settings.band)
        self.pub.publish(msg_from_grid(risk, self.geometry, self.world_frame, self.get_clock().now().to_msg()))
        lethal = int((risk >= LETHAL).sum())
        zones = len(self.settings.band.keepouts())
        # The numbers go in the detail: a cloud a second must not make a log line and a /diagnostics change each.
        self.status.report("map", OK, f"published {self.geometry.width}x{self.geometry.height} static map "
                                      f"with {zones} keep-out zones", detail=f"from {source}: {lethal} lethal cells")
        if self._logged_lethal != lethal:
            self._logged_lethal = lethal
            self.get_logger().info(f"static map from {source}: {lethal} lethal cells")


def main(args=None):
    sys.exit(run_node(StaticLayerNode, args, StaticLayerSettings))


if __name__ == "__main__":
    main()
