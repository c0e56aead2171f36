"""``slope_layer``: the slope risk map from a DEM, published once, latched, on ``/lrm/risk/slope``.

Reads a GeoTIFF (projected or geographic CRS) with rasterio, computes slope as
gdaldem does, places the DEM in ``world_frame`` through ``dem_origin`` and
``dem_yaw``, samples it at ``resolution`` over ``extent`` and maps it to the
tiers. A missing or unusable DEM is one fatal log line and exit code 1.
"""

from __future__ import annotations

import sys

from nav_msgs.msg import OccupancyGrid
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node

from lrm_nav.core.layers.slope import DEFAULT_TIER_BOUNDS, DEFAULT_TIER_RISKS, validate_tiers
from lrm_nav.io.dem import DemError, dem_centre, read_dem, slope_risk_grid
from lrm_nav.io.grid_msg import msg_from_grid
from lrm_nav.io.ros import LATCHED_QOS, OK, WARN, NodeStartupError, StatusReporter, run_node

_DOUBLES = ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE_ARRAY)


class SlopeLayerNode(Node):
    def __init__(self):
        super().__init__("slope_layer")
        self.declare_parameter("dem_file", "")
        self.declare_parameter("dem_origin", [float("nan"), float("nan")], _DOUBLES)
        self.declare_parameter("dem_yaw", 0.0)
        self.declare_parameter("extent", [-50.0, -50.0, 50.0, 50.0], _DOUBLES)
        self.declare_parameter("tier_bounds", list(DEFAULT_TIER_BOUNDS), _DOUBLES)
        self.declare_parameter("tier_risks", list(DEFAULT_TIER_RISKS), _DOUBLES)
        self.declare_parameter("resolution", 0.30)
        self.declare_parameter("window_size", 10.0)  # taken by every grid node; the slope map is whole
        self.declare_parameter("world_frame", "map")
        p = lambda name: self.get_parameter(name).value  # noqa: E731

        self.status = StatusReporter(self)
        extent = list(p("extent"))
        bounds, risks = list(p("tier_bounds")), list(p("tier_risks"))
        try:
            validate_tiers(bounds, risks)
            if len(extent) != 4 or not (extent[2] > extent[0] and extent[3] > extent[1]):
                raise ValueError(f"extent must be [xmin, ymin, xmax, ymax] with max > min, got {extent}")
            if not p("resolution") > 0.0:
                raise ValueError(f"resolution must be positive, got {p('resolution')}")
            if not p("dem_file"):
                raise ValueError("dem_file is not set")
            dem = read_dem(p("dem_file"))
            origin = list(p("dem_origin"))
            if len(origin) != 2:
                raise ValueError(f"dem_origin must be [x, y] in the DEM's CRS, got {origin}")
            if origin[0] != origin[0]:  # NaN: not given, so world (0, 0) is the DEM's centre
                origin = list(dem_centre(dem))
            risk, geometry, covered = slope_risk_grid(dem, origin, float(p("dem_yaw")), extent,
                                                       float(p("resolution")), bounds, risks)
        except (ValueError, DemError) as err:
            raise NodeStartupError(f"slope map not published: {err}") from None

        self.pub = self.create_publisher(OccupancyGrid, "/lrm/risk/slope", LATCHED_QOS)
        self.pub.publish(msg_from_grid(risk, geometry, p("world_frame"), self.get_clock().now().to_msg()))
        summary = (f"published {geometry.width}x{geometry.height} slope map at {geometry.resolution} m from "
                   f"{p('dem_file')} ({dem.crs_name}, origin {origin}), {100 * covered:.0f}% of the extent covered")
        self.get_logger().info(summary)
        if covered < 1.0:
            self.status.report("dem", WARN, f"the DEM covers {100 * covered:.0f}% of the extent; the rest is unknown")
        else:
            self.status.report("dem", OK, summary)
        self.create_timer(1.0, self.status.publish)


def main(args=None):
    sys.exit(run_node(SlopeLayerNode, args))


if __name__ == "__main__":
    main()
