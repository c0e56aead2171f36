"""``terrain_layer``: semantic traversability from RGB-D, on ``/lrm/risk/terrain`` around the chair.

Class ids come from SegFormer (``label_source: segformer``; every camera's
newest colour image in one forward pass) or from ``<ns>/segmentation/image_raw``
(``label_source: topic``). Each class costs what ``cost_table`` says; valid
pixels are back-projected through ``camera_info``, the mount and the chair's
pose onto the live window. Publishes at most ``rate`` Hz, and only while frames
arrive and the pose is fresh, so a dead camera shows up as a stale layer.
"""

from __future__ import annotations

import sys

import yaml
from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node

from lrm_nav.core.layers.terrain import CostTable, CostTableError, TerrainMapper
from lrm_nav.io.camera_inputs import CameraInputs, OdomTracker, declare_cameras, placed_frames, publish_window
from lrm_nav.io.paths import config_path
from lrm_nav.io.ros import LIVE_QOS, OK, NodeStartupError, StatusReporter, run_node

LABEL_SOURCES = ("segformer", "topic")


def load_cost_table(path, labels=None) -> CostTable:
    """The class -> cost YAML (``classes: {id: [name, cost]}``) checked against ``labels`` ({id: name})."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as err:
        raise CostTableError(f"cannot read cost table {path}: {err}") from None
    if not isinstance(data, dict) or not isinstance(data.get("classes"), dict):
        raise CostTableError(f"cost table {path} has no 'classes' mapping")
    return CostTable.from_mapping(data["classes"], labels)


class TerrainLayerNode(Node):
    def __init__(self):
        super().__init__("terrain_layer")
        self.declare_parameter("label_source", "segformer")
        self.declare_parameter("model_path", "")
        self.declare_parameter("device", "auto")
        self.declare_parameter("cost_table", "")  # empty: the package's config/ade20k_costs.yaml
        self.declare_parameter("min_range", 0.3)
        self.declare_parameter("max_range", 8.0)
        self.declare_parameter("memory", 5.0)
        self.declare_parameter("rate", 15.0)
        # Beyond INTERFACES.md: points higher than this above the chair's ground plane (an awning, a
        # tent roof) are not ground and do not block it.
        self.declare_parameter("max_height", 1.8)
        self.declare_parameter("odom_timeout", 0.5)
        self.declare_parameter("sync_slop", 0.05)
        self.declare_parameter("resolution", 0.30)
        self.declare_parameter("window_size", 10.0)
        self.declare_parameter("world_frame", "map")
        p = lambda name: self.get_parameter(name).value  # noqa: E731
        self.status = StatusReporter(self)
        self.world_frame = p("world_frame")
        self.odom_timeout = float(p("odom_timeout"))
        source = p("label_source")
        try:
            if source not in LABEL_SOURCES:
                raise ValueError(f"label_source must be one of {', '.join(LABEL_SOURCES)}, got {source!r}")
            for name in ("min_range", "max_range", "memory", "rate", "resolution", "window_size"):
                if not float(p(name)) > 0.0:
                    raise ValueError(f"{name} must be positive, got {p(name)}")
            if not p("max_range") > p("min_range"):
                raise ValueError("max_range must exceed min_range")
            self.cameras = declare_cameras(self)
            self.segmenter = None
            labels = None
            if source == "segformer":
                from lrm_nav.io.segformer import SegformerSegmenter, SegmenterError

                if not p("model_path"):
                    raise ValueError("label_source is segformer but model_path is not set")
                try:
                    self.segmenter = SegformerSegmenter(p("model_path"), p("device"))
                except SegmenterError as err:
                    raise ValueError(str(err)) from None
                labels = self.segmenter.id2label
            table = load_cost_table(p("cost_table") or config_path("ade20k_costs.yaml"), labels)
        except (ValueError, CostTableError) as err:
            raise NodeStartupError(f"terrain_layer cannot start: {err}") from None

        self.mapper = TerrainMapper(table, float(p("window_size")), float(p("resolution")), float(p("memory")),
                                    float(p("min_range")), float(p("max_range")), float(p("max_height")))
        self.inputs = CameraInputs(self, self.status, self.cameras, "color" if self.segmenter else "labels",
                                   float(p("sync_slop")))
        self.odom = OdomTracker(self, self.status, self.world_frame)
        self.pub = self.create_publisher(OccupancyGrid, "/lrm/risk/terrain", LIVE_QOS)
        self.create_timer(1.0 / float(p("rate")), self._on_timer)
        self.create_timer(1.0, self.status.publish)
        where = f"SegFormer {p('model_path')} on {self.segmenter.device}" if self.segmenter else "segmentation topics"
        self.get_logger().info(f"terrain from {where}, cameras {list(self.cameras)}, {len(table.names)} classes")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_timer(self) -> None:
        now = self._now()
        placed = placed_frames(self.inputs, self.odom, self.status, now, self.odom_timeout, "terrain")
        if not placed:
            return
        if self.segmenter is not None:
            label_images = self.segmenter.segment([frame.image for frame, _ in placed])
        else:
            label_images = [frame.image for frame, _ in placed]
        for (frame, pose), labels in zip(placed, label_images):
            self.mapper.add_frame(self.cameras[frame.camera], labels, frame.depth_m, frame.intrinsics, pose, now)
        publish_window(self, self.pub, self.mapper, self.odom, self.world_frame, now)
        self.status.report("terrain", OK, "publishing")


def main(args=None):
    sys.exit(run_node(TerrainLayerNode, args))


if __name__ == "__main__":
    main()
