"""What the demo records of each mission over DDS: the layers as mosaics on the site's grid, the driven
path, and the measures of the summary table (path length, time, least clearance, peak fused risk on the
path, collisions, reached)."""

from __future__ import annotations

import math

import numpy as np

from lrm_nav.core.grid import GridGeometry, resample
from lrm_nav.viz import panel, risk_tile, write_png

LAYERS = ("slope", "terrain", "static", "dynamic", "fused")


class MissionRecorder:
    """Subscribes to the layers, the pose and the sim's ground truth; ``begin``/``end`` bracket a mission."""

    def __init__(self, node, site: GridGeometry):
        from nav_msgs.msg import OccupancyGrid, Odometry
        from std_msgs.msg import Float32, Int32

        from lrm_nav.io.ros import LATCHED_QOS, LIVE_QOS

        self.site = site
        self.mosaic = {name: np.full(site.shape, np.nan, dtype=np.float32) for name in LAYERS}
        self.contacts = 0
        self.clearance = math.inf
        self.pose = None
        self.fused_at_chair = 0.0
        self.rows: list = []
        self.images: list = []
        for name in LAYERS:
            qos = LATCHED_QOS if name in ("slope", "static") else LIVE_QOS
            node.create_subscription(OccupancyGrid, f"/lrm/risk/{name}", lambda m, n=name: self._on_grid(n, m), qos)
        node.create_subscription(Odometry, "/odom", self._on_odom, 10)
        node.create_subscription(Int32, "/lrm/sim/contacts", lambda m: setattr(self, "contacts", m.data), 10)
        node.create_subscription(Float32, "/lrm/sim/clearance", self._on_clearance, 10)

    def _on_grid(self, name, msg) -> None:
        from lrm_nav.io.grid_msg import GridMessageError, grid_from_msg

        try:
            risk, geometry = grid_from_msg(msg)
        except GridMessageError:
            return
        pasted = resample(risk, geometry, self.site)
        known = np.isfinite(pasted)
        self.mosaic[name][known] = pasted[known]
        if name == "fused" and self.pose is not None:
            col, row = geometry.world_to_cell(self.pose[0], self.pose[1])
            if geometry.contains_cell(col, row):
                self.fused_at_chair = max(self.fused_at_chair, float(risk[int(row), int(col)]) / 100.0)

    def _on_odom(self, msg) -> None:
        p = msg.pose.pose.position
        self.pose = (p.x, p.y)

    def _on_clearance(self, msg) -> None:
        self.clearance = min(self.clearance, float(msg.data))

    def begin(self, name: str) -> None:
        self._contacts0 = self.contacts
        self.clearance = math.inf
        self.fused_at_chair = 0.0

    def end(self, result) -> None:
        path = np.array([(x, y) for _, x, y, _ in result.path]) if result.path else np.zeros((0, 2))
        length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
        self.rows.append({
            "mission": result.name, "reached": result.reached, "time_s": round(result.ended - result.started, 1),
            "path_m": round(length, 2), "min_clearance_m": round(self.clearance, 2) if math.isfinite(self.clearance) else None,
            "peak_fused_risk": round(self.fused_at_chair, 2), "collisions": self.contacts - self._contacts0,
            "reason": result.reason})
        self.images.append((result.name, {k: v.copy() for k, v in self.mosaic.items()}, path))

    def write(self, folder) -> list:
        """One PNG per mission (the four layers and the fused map, the path drawn on each); their paths."""
        import cv2

        written = []
        for name, mosaic, path in self.images:
            cell = max(2, int(round(600 / max(self.site.width, 1))))
            tiles = []
            for layer in LAYERS:
                tile = risk_tile(mosaic[layer], f"{name}: {layer}", cell_px=cell)
                if len(path) > 1:
                    col, row = self.site.world_to_grid(path[:, 0], path[:, 1])
                    pts = np.stack([col * cell, (self.site.height - row) * cell + 28], axis=1).astype(np.int32)
                    cv2.polylines(tile, [pts], False, (255, 0, 0), 2, cv2.LINE_AA)
                tiles.append(tile)
            written.append(str(write_png(f"{folder}/{name}.png", panel(tiles, columns=3))))
        return written
