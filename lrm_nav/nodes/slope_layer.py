"""``slope_layer``: terrain slope tiers from a DEM, latched on ``/lrm/risk/slope``.

Reads a GeoTIFF DEM with rasterio (any CRS: projected in metres, or geographic such as FABDEM's
EPSG:4326), computes slope as ``gdaldem slope`` does, places the DEM in ``world_frame`` with
``dem_origin`` / ``dem_yaw``, samples it over ``extent`` and publishes the paper's tiers once, latched,
when activated. Ground outside the DEM or next to nodata is unknown (-1).
"""

from __future__ import annotations

import sys

from nav_msgs.msg import OccupancyGrid

from lrm_nav.core.stack import SlopeLayerSettings
from lrm_nav.io.dem import DemError, slope_layer_map
from lrm_nav.io.grid_msg import msg_from_grid
from lrm_nav.io.lifecycle import ManagedNode
from lrm_nav.io.ros import LATCHED_QOS, OK, WARN, NodeStartupError, run_node


class SlopeLayerNode(ManagedNode):
    SETTINGS = SlopeLayerSettings

    def __init__(self):
        super().__init__("slope_layer")

    def configure(self, settings: SlopeLayerSettings) -> None:
        try:
            self.slope = slope_layer_map(settings)
        except DemError as err:
            raise NodeStartupError(f"slope map not published: {err}") from None
        self.pub = self.publisher(OccupancyGrid, "/lrm/risk/slope", LATCHED_QOS)

    def activate(self) -> None:
        slope, settings = self.slope, self.settings
        geometry = slope.geometry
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

    def cleanup(self) -> None:
        self.slope = None


def main(args=None):
    sys.exit(run_node(SlopeLayerNode, args, SlopeLayerSettings))


if __name__ == "__main__":
    main()
