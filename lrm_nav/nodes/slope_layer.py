"""``slope_layer``: terrain slope tiers from a DEM, latched on ``/lrm/risk/slope``.

Reads a GeoTIFF DEM with rasterio (any CRS: projected in metres, or geographic such as FABDEM's
EPSG:4326), computes slope as ``gdaldem slope`` does, places the DEM in ``world_frame`` with
``dem_origin`` / ``dem_yaw``, samples it over ``extent`` and publishes the paper's tiers once, latched.
Ground outside the DEM or next to nodata is unknown (-1).
"""

from __future__ import annotations

import sys

from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node

from lrm_nav.core.settings import SettingsError
from lrm_nav.core.stack import SlopeLayerSettings
from lrm_nav.io.dem import DemError, slope_layer_map
from lrm_nav.io.grid_msg import msg_from_grid
from lrm_nav.io.ros import LATCHED_QOS, OK, WARN, NodeStartupError, StatusReporter, run_node
from lrm_nav.io.ros_params import declare_settings


class SlopeLayerNode(Node):
    def __init__(self):
        super().__init__("slope_layer")
        self.status = StatusReporter(self)
        try:
            settings = declare_settings(self, SlopeLayerSettings)
            slope = slope_layer_map(settings)
        except (SettingsError, DemError) as err:
            raise NodeStartupError(f"slope map not published: {err}") from None

        geometry = slope.geometry
        self.pub = self.create_publisher(OccupancyGrid, "/lrm/risk/slope", LATCHED_QOS)
        self.pub.publish(msg_from_grid(slope.risk, geometry, settings.window.world_frame,
                                       self.get_clock().now().to_msg()))
        summary = (f"published {geometry.width}x{geometry.height} slope map at {geometry.resolution} m from "
                   f"{settings.dem_file} ({slope.dem.crs_name}, origin {list(slope.origin)}), "
                   f"{100 * slope.covered:.0f}% of the extent covered")
        self.get_logger().info(summary)
        if slope.covered < 1.0:
            self.status.report("dem", WARN, f"the DEM covers {100 * slope.covered:.0f}% of the extent; the rest is "
                                            "unknown")
        else:
            self.status.report("dem", OK, summary)
        self.create_timer(1.0, self.status.publish)


def main(args=None):
    sys.exit(run_node(SlopeLayerNode, args, SlopeLayerSettings))


if __name__ == "__main__":
    main()
