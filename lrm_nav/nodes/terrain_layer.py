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

from nav_msgs.msg import OccupancyGrid

from lrm_nav.core.layers.terrain import CostTableError
from lrm_nav.core.pipeline import TerrainStage
from lrm_nav.core.stack import TerrainLayerSettings
from lrm_nav.io.camera_inputs import CameraInputs, OdomTracker, placed_frames, publish_window
from lrm_nav.io.config import load_cost_table
from lrm_nav.io.inputs import InputGuard
from lrm_nav.io.lifecycle import ManagedNode
from lrm_nav.io.ros import LIVE_QOS, OK, NodeStartupError, run_node


class TerrainLayerNode(ManagedNode):
    SETTINGS = TerrainLayerSettings

    def __init__(self):
        super().__init__("terrain_layer")

    def configure(self, settings: TerrainLayerSettings) -> None:
        self.segmenter = None
        labels = None
        try:
            if settings.label_source == "segformer":
                from lrm_nav.io.segformer import SegformerSegmenter, SegmenterError

                if not settings.model_path:
                    raise ValueError("label_source is segformer but model_path is not set")
                try:
                    self.segmenter = SegformerSegmenter(settings.model_path, settings.device)
                except SegmenterError as err:
                    raise ValueError(str(err)) from None
                labels = self.segmenter.id2label
            table = load_cost_table(settings.cost_table or None, labels)
        except (ValueError, CostTableError) as err:
            raise NodeStartupError(f"terrain_layer cannot start: {err}") from None
        camera = settings.camera
        self.world_frame = camera.window.world_frame
        self.odom_timeout = camera.odom_timeout
        self.stage = TerrainStage(settings, table)
        guard = InputGuard(self.status, settings.bounds, self.world_frame)
        self.inputs = CameraInputs(self, guard, self.stage.cameras, "color" if self.segmenter else "labels",
                                   settings.sync_slop)
        self.odom = OdomTracker(self, guard)
        self.pub = self.publisher(OccupancyGrid, "/lrm/risk/terrain", LIVE_QOS)
        self.timer(1.0 / camera.rate, self._on_timer)
        where = (f"SegFormer {settings.model_path} on {self.segmenter.device}" if self.segmenter
                 else "segmentation topics")
        self.get_logger().info(f"terrain from {where}, cameras {list(self.stage.cameras)}, {len(table.names)} "
                               "classes")

    def cleanup(self) -> None:
        self.segmenter = self.stage = None

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_timer(self) -> None:
        if not self.active:
            return
        now = self._now()
        placed = placed_frames(self.inputs, self.odom, self.status, now, self.odom_timeout, "terrain")
        if not placed:
            return
        if self.segmenter is not None:
            label_images = self.segmenter.segment([frame.image for frame, _ in placed])
        else:
            label_images = [frame.image for frame, _ in placed]
        for (frame, pose), labels in zip(placed, label_images):
            self.stage.add_frame(frame.camera, labels, frame.depth_m, frame.intrinsics, pose, now)
        publish_window(self, self.pub, self.stage, self.odom, self.world_frame, now)
        self.status.report("terrain", OK, "publishing")


def main(args=None):
    sys.exit(run_node(TerrainLayerNode, args, TerrainLayerSettings))


if __name__ == "__main__":
    main()
