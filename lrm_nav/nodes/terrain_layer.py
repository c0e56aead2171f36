"""``terrain_layer``: semantic traversability from RGB-D, on ``/lrm/risk/terrain`` around the chair.

Class ids come from SegFormer (``label_source: segformer``; every camera's newest colour image in one
forward pass, torch or ONNX Runtime) or from ``<ns>/segmentation/image_raw`` (``label_source: topic``).
Each class costs what ``cost_table`` says; valid pixels are back-projected through ``camera_info``, the
mount and the chair's pose onto the live window. The callbacks never wait for inference: the timer takes
each camera's newest frames and hands them to a worker thread, which segments them (all cameras
batched), updates the window and publishes; frames that arrive while it works are replaced by newer
ones, and counted on ``/diagnostics``. Publishes at most ``rate`` Hz, and only while frames arrive and
the pose is fresh, so a dead camera shows up as a stale layer.
"""

from __future__ import annotations

import sys
import threading

from nav_msgs.msg import OccupancyGrid

from lrm_nav.core.layers.terrain import CostTableError
from lrm_nav.core.pipeline import TerrainStage
from lrm_nav.core.stack import TerrainLayerSettings
from lrm_nav.io.camera_inputs import CameraInputs, OdomTracker, placed_frames, publish_window
from lrm_nav.io.config import load_cost_table
from lrm_nav.io.inputs import InputGuard
from lrm_nav.io.lifecycle import ManagedNode
from lrm_nav.io.ros import ERROR, LIVE_QOS, OK, NodeStartupError, run_node


class TerrainLayerNode(ManagedNode):
    SETTINGS = TerrainLayerSettings

    def __init__(self):
        super().__init__("terrain_layer")
        self._worker = None

    def configure(self, settings: TerrainLayerSettings) -> None:
        self.segmenter = None
        labels = None
        try:
            if settings.label_source == "segformer":
                from lrm_nav.io.segformer import SegformerSegmenter, SegmenterError

                if not settings.model_path:
                    raise ValueError("label_source is segformer but model_path is not set")
                try:
                    self.segmenter = SegformerSegmenter(settings.model_path, settings.device, settings.backend)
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
                                   settings.sync_slop, camera.image_qos)
        self.odom = OdomTracker(self, guard)
        self.pub = self.publisher(OccupancyGrid, "/lrm/risk/terrain", LIVE_QOS)
        self.timer(1.0 / camera.rate, self._on_timer)
        self.timer(1.0, self._report_frames)
        self._work = threading.Condition()
        self._pending = None  # (frames with poses, node time) for the worker: only the newest is kept
        self.processed = self.replaced = 0
        self._stopping = False
        self._worker = threading.Thread(target=self._run_worker, name="terrain_inference", daemon=True)
        self._worker.start()
        where = f"SegFormer {settings.model_path}, {self.segmenter.runs_on}" if self.segmenter else \
            "segmentation topics"
        self.get_logger().info(f"terrain from {where}, cameras {list(self.stage.cameras)}, {len(table.names)} "
                               f"classes, camera QoS {camera.image_qos}")

    def cleanup(self) -> None:
        self._stop_worker()
        self.segmenter = self.stage = None

    def _stop_worker(self) -> None:
        if self._worker is not None:
            with self._work:
                self._stopping = True
                self._work.notify()
            self._worker.join(timeout=5.0)
            self._worker = None

    def destroy_node(self):
        self._stop_worker()
        return super().destroy_node()

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_timer(self) -> None:
        if not self.active:
            return
        now = self._now()
        placed = placed_frames(self.inputs, self.odom, self.status, now, self.odom_timeout, "terrain")
        if not placed:
            return
        with self._work:
            if self._pending is not None:  # the worker has not started the last batch: the newer one wins
                self.replaced += len(self._pending[0])
            self._pending = (placed, now)
            self._work.notify()

    def _run_worker(self) -> None:
        while True:
            with self._work:
                while self._pending is None and not self._stopping:
                    self._work.wait()
                if self._stopping:
                    return
                (placed, now), self._pending = self._pending, None
            try:
                self._update(placed, now)
            except Exception as err:  # the layer goes stale (ERROR on /diagnostics), the node lives on
                if not self.context.ok():
                    return  # shutting down: the node's publishers are gone
                self.status.report("terrain", ERROR, f"update failed: {type(err).__name__}: {err}")

    def _update(self, placed, now: float) -> None:
        if self.segmenter is not None:
            label_images = self.segmenter.segment([frame.image for frame, _ in placed])
        else:
            label_images = [frame.image for frame, _ in placed]
        for (frame, pose), labels in zip(placed, label_images):
            self.stage.add_frame(frame.camera, labels, frame.depth_m, frame.intrinsics, pose, now)
        self.processed += len(placed)
        if self.active:
            publish_window(self, self.pub, self.stage, self.odom, self.world_frame, self._now())
            self.status.report("terrain", OK, "publishing")

    def _report_frames(self) -> None:
        self.status.publish({"frames_processed": self.processed,
                             "frames_dropped": self.inputs.dropped + self.replaced})


def main(args=None):
    sys.exit(run_node(TerrainLayerNode, args, TerrainLayerSettings))


if __name__ == "__main__":
    main()
