"""``static_layer``: static obstacles from the prior map, latched on ``/lrm/risk/static``.

The map comes from a PLY file (``map_file``, as RTAB-Map exports it) and/or a
``sensor_msgs/PointCloud2`` topic (``cloud_topic``, such as RTAB-Map's
``cloud_map``), both in ``world_frame``. Published at start (from the file) and
again whenever a new cloud arrives. ``keepout`` polygons are always lethal.
"""

from __future__ import annotations

import sys

import numpy as np
import yaml
from nav_msgs.msg import OccupancyGrid
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.layers.static import apply_keepouts, polygon_mask, static_grid
from lrm_nav.io.cloud_msg import CloudMessageError, points_from_cloud
from lrm_nav.io.grid_msg import msg_from_grid
from lrm_nav.io.ply import PlyError, read_ply_points
from lrm_nav.io.ros import ERROR, LATCHED_QOS, OK, NodeStartupError, StatusReporter, run_node

_DOUBLES = ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE_ARRAY)


def parse_keepouts(text: str) -> list:
    """``keepout`` as Nav2 writes footprints: a YAML/JSON string, a list of polygons of [x, y] points."""
    if not text.strip():
        return []
    try:
        polygons = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError(f"keepout is not a list of polygons: {err}") from None
    if not isinstance(polygons, list):
        raise ValueError(f"keepout must be a list of polygons [[[x, y], ...], ...], got {text!r}")
    probe = GridGeometry(1.0, 1, 1)
    for polygon in polygons:
        polygon_mask(probe, polygon)  # raises with the reason when a polygon is malformed
    return polygons


class StaticLayerNode(Node):
    def __init__(self):
        super().__init__("static_layer")
        self.declare_parameter("map_file", "")
        self.declare_parameter("cloud_topic", "")
        self.declare_parameter("z_min", 0.05)
        self.declare_parameter("z_max", 1.80)
        self.declare_parameter("extent", [-50.0, -50.0, 50.0, 50.0], _DOUBLES)
        self.declare_parameter("keepout", "")
        self.declare_parameter("resolution", 0.30)
        self.declare_parameter("window_size", 10.0)  # taken by every grid node; the static map is whole
        self.declare_parameter("world_frame", "map")
        p = lambda name: self.get_parameter(name).value  # noqa: E731
        self.status = StatusReporter(self)
        self.world_frame = p("world_frame")
        self.z_min, self.z_max = float(p("z_min")), float(p("z_max"))
        try:
            extent = list(p("extent"))
            if len(extent) != 4:
                raise ValueError(f"extent must be [xmin, ymin, xmax, ymax], got {extent}")
            self.geometry = GridGeometry.covering(*extent, float(p("resolution")))
            if not self.z_max > self.z_min:
                raise ValueError(f"z_max ({self.z_max}) must exceed z_min ({self.z_min})")
            self.keepouts = parse_keepouts(p("keepout"))
            if not p("map_file") and not p("cloud_topic"):
                raise ValueError("neither map_file nor cloud_topic is set: no prior map to build from")
            self.file_points = read_ply_points(p("map_file")) if p("map_file") else np.zeros((0, 3))
        except (ValueError, PlyError) as err:
            raise NodeStartupError(f"static map not published: {err}") from None

        self.pub = self.create_publisher(OccupancyGrid, "/lrm/risk/static", LATCHED_QOS)
        if p("cloud_topic"):
            # Volatile reliable matches both latched and plain publishers of the cloud.
            self.create_subscription(PointCloud2, p("cloud_topic"), self._on_cloud,
                                     QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        if p("map_file"):
            self._publish(self.file_points, f"{len(self.file_points)} points from {p('map_file')}")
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
        risk = apply_keepouts(static_grid(points, self.geometry, self.z_min, self.z_max), self.geometry,
                              self.keepouts)
        self.pub.publish(msg_from_grid(risk, self.geometry, self.world_frame, self.get_clock().now().to_msg()))
        lethal = int((risk >= 100).sum())
        self.status.report("map", OK, f"published {self.geometry.width}x{self.geometry.height} static map from "
                                      f"{source}: {lethal} lethal cells, {len(self.keepouts)} keep-out zones")
        self.get_logger().info(f"static map from {source}: {lethal} lethal cells")


def main(args=None):
    sys.exit(run_node(StaticLayerNode, args))


if __name__ == "__main__":
    main()
