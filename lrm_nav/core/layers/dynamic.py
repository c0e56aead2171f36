"""Moving hazards from the live depth stream: people in PPE, carts, anything not in the prior map.

A cell is a moving hazard (100) when at least ``min_points`` depth returns in
it lie ``z_min``..``z_max`` above the chair's ground plane on a surface that is
not ground-like (rising steeper than ``max_ground_angle``, as RTAB-Map's
normal segmentation tells ground from obstacles: a slope patch ahead is ground,
not a wall) and it is
not within ``static_margin`` of a static obstacle. It clears when a later frame sees
through it (a ray passes it at body height on its way to something farther)
or when it has not been seen for ``decay`` seconds, so a person who walked on
leaves no wall behind. Cells seen empty recently are 0; the rest unknown.
"""

from __future__ import annotations

import math

import numpy as np

from lrm_nav.core.camera import DepthCamera, Intrinsics, Pose3
from lrm_nav.core.compiled import jit
from lrm_nav.core.grid import GridGeometry, resample
from lrm_nav.core.layers.rolling import RollingGrid

LETHAL = 100.0


def dilate(mask: np.ndarray, radius_cells: int) -> np.ndarray:
    """``mask`` grown by a disc of ``radius_cells`` (one shifted OR per offset in the disc)."""
    if radius_cells <= 0:
        return mask.copy()
    out = mask.copy()
    rows, cols = mask.shape
    for dr in range(-radius_cells, radius_cells + 1):
        for dc in range(-radius_cells, radius_cells + 1):
            if (dr or dc) and dr * dr + dc * dc <= radius_cells * radius_cells:
                src = mask[max(0, -dr) : rows - max(0, dr), max(0, -dc) : cols - max(0, dc)]
                out[max(0, dr) : rows - max(0, -dr), max(0, dc) : cols - max(0, -dc)] |= src
    return out


@jit
def _see_through(cx, cy, cam_height, rx, ry, ray_heights, step, max_range, z_max, x0, y0, resolution, seen):
    """Marks in ``seen`` the cells that rays from the camera at (cx, cy) pass on their way to their returns
    (rx, ry, at ray_heights), sampled every ``step`` m of ground track and stopping one cell short; a
    sample where the ray is above ``z_max`` proves nothing about the cell."""
    rows, cols = seen.shape
    n_steps = int(math.ceil(max_range / step))
    for i in range(rx.shape[0]):
        dist = math.hypot(rx[i] - cx, ry[i] - cy)
        for n in range(n_steps):
            t = (n + 0.5) * step
            if t >= dist - resolution:
                break
            along = t / max(dist, 1e-6)
            if cam_height + along * (ray_heights[i] - cam_height) > z_max:
                continue
            u = (cx + along * (rx[i] - cx) - x0) / resolution
            v = (cy + along * (ry[i] - cy) - y0) / resolution
            if u >= 0.0 and v >= 0.0 and u < cols and v < rows:
                seen[int(v), int(u)] = True


class DynamicMapper:
    """The dynamic layer's state: detections and see-through evidence on one rolling window."""

    def __init__(self, window_size: float, resolution: float, z_min: float = 0.10, z_max: float = 1.80,
                 static_margin: float = 0.30, decay: float = 1.0, min_range: float = 0.3, max_range: float = 8.0,
                 min_points: int = 3, max_rays: int = 5000, max_ground_angle_deg: float = 35.0):
        self.hits = RollingGrid(window_size, resolution)
        self.free = RollingGrid(window_size, resolution)
        self.z_min, self.z_max = z_min, z_max
        self.static_margin = static_margin
        self.decay = decay
        self.min_range, self.max_range = min_range, max_range
        self.min_points = min_points
        self.max_rays = max_rays  # see-through rays per frame: a 640x480 frame is subsampled to these
        # Returns from a surface tilted less than this from level are ground (a slope patch), not a hazard.
        self.max_ground_angle = math.radians(max_ground_angle_deg)
        self.static: tuple[np.ndarray, GridGeometry] | None = None

    def set_static(self, risk: np.ndarray, geometry: GridGeometry) -> None:
        """The static layer (risk 0..100, NaN unknown): returns near its obstacles are not moving hazards."""
        self.static = (risk, geometry)

    def _near_static(self, window: GridGeometry) -> np.ndarray:
        if self.static is None:
            return np.zeros(window.shape, dtype=bool)
        lethal = resample(self.static[0], self.static[1], window) >= LETHAL
        return dilate(lethal, int(math.ceil(self.static_margin / window.resolution - 1e-9)))

    def add_frame(self, camera: DepthCamera, depth_m: np.ndarray, intrinsics: Intrinsics, base_in_world: Pose3,
                  now: float) -> int:
        """Fold one depth frame in; returns the number of cells detected as moving hazards."""
        x0, y0 = base_in_world.translation[0], base_in_world.translation[1]
        window = self.hits.recentre(x0, y0)
        self.free.recentre(x0, y0)
        proj = camera.back_project(depth_m, intrinsics, base_in_world, self.min_range, self.max_range)
        steep = camera.steep_surface(depth_m, intrinsics, base_in_world, self.max_ground_angle)[proj.mask]
        band = (proj.height >= self.z_min) & (proj.height <= self.z_max) & steep
        cells = proj.cells(window, band)
        counts = np.bincount(cells[cells >= 0], minlength=window.width * window.height)
        detected = (counts >= self.min_points).reshape(window.shape) & ~self._near_static(window)

        # See-through: sample a subset of rays from the camera to their returns, stopping one cell short.
        cx, cy = float(proj.origin[0]), float(proj.origin[1])
        cam_height = camera.mount.translation[2]
        stride = max(1, proj.x.size // self.max_rays)
        rx, ry, ray_heights = proj.x[::stride], proj.y[::stride], proj.height[::stride]
        seen_free = np.zeros(window.shape, dtype=bool)
        _see_through(cx, cy, cam_height, np.ascontiguousarray(rx, np.float64), np.ascontiguousarray(ry, np.float64),
                     np.ascontiguousarray(ray_heights, np.float64), window.resolution / 2.0, self.max_range,
                     self.z_max, window.origin_x, window.origin_y, window.resolution, seen_free)
        seen_free &= ~detected
        self.hits.set(detected, LETHAL, now)
        self.free.set(seen_free, 0.0, now)
        return int(detected.sum())

    def window(self, x: float, y: float, now: float):
        """(risk grid: 100 moving hazard, 0 seen empty, NaN unknown; geometry) around the chair at (x, y)."""
        geometry = self.hits.recentre(x, y)
        self.free.recentre(x, y)
        hit, free = self.hits.stamp, self.free.stamp
        out = np.full(geometry.shape, np.nan, dtype=np.float32)
        out[now - np.maximum(hit, free) <= self.decay] = 0.0
        out[(now - hit <= self.decay) & (hit > free)] = LETHAL
        return out, geometry
