"""MPPI critics: each scores every rollout at once (``score(data) -> (k,)``), as Nav2's critics do.

The rollout cost is the paper's, J_k = w_risk * sum_t mu(x_t, y_t) + w_terminal * |p_H - p_goal| +
w_heading * wrap(bearing - theta_H)^2, with the risk read over the chair's footprint, and a rollout whose
footprint touches a lethal cell or leaves the known map marked as a collision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.q500m import Footprint

# Lookups at or above BLOCKED are within the footprint's reach of a lethal cell (BLOCKED + how deep, in m);
# OFF_MAP is off the known map.
BLOCKED = np.float32(2.0)
OFF_MAP = np.float32(100.0)
FINE = 6  # footprint collision is checked on a grid this many times finer than the map (0.05 m at 0.30 m)


def wrap_angle(a):
    """Angles wrapped to [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


class FootprintCostMap:
    """The fused map prepared for the critics, once per map (not per rollout).

    One float32 table on a grid ``FINE`` times finer than the map: the highest fused risk within the
    reach of a footprint circle centred there (the 3 x 3 cells around it), or ``BLOCKED`` where a circle
    centred anywhere in that fine cell could touch a lethal cell's square. The circles cover the padded
    outline, so an unblocked pose keeps the whole chair ``padding`` clear of every lethal cell. Per
    rollout step the critics then need one lookup per circle, whatever the map's size.
    """

    def __init__(self, mu: np.ndarray, geometry: GridGeometry, footprint: Footprint, lethal: float = 1.0):
        if geometry.origin_yaw != 0.0:
            raise ValueError("the fused map must be axis-aligned")
        self.geometry = geometry
        self.offsets, self.radius = footprint.circles()
        mu = np.asarray(mu, dtype=np.float32)
        # Unknown cells (NaN) are not known to be safe: off the known map.
        lethal_cells = ~(mu < lethal)
        padded = np.pad(np.nan_to_num(mu, nan=1.0), 1, mode="edge")
        rows, cols = mu.shape
        near = np.max([padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
                       for dr in (-1, 0, 1) for dc in (-1, 0, 1)], axis=0)
        fine_risk = np.repeat(np.repeat(near, FINE, axis=0), FINE, axis=1)
        self.fine_resolution = geometry.resolution / FINE
        self.footprint = footprint
        # The lethal squares on the fine grid, for the exact outline test of a chair already too close.
        self.lethal_fine = np.pad(np.repeat(np.repeat(lethal_cells, FINE, axis=0), FINE, axis=1), 1,
                                  constant_values=True).reshape(-1)
        if lethal_cells.any():
            fine_lethal = np.repeat(np.repeat(lethal_cells, FINE, axis=0), FINE, axis=1)
            # Distance from a fine cell's centre to the nearest lethal square, less what a point anywhere in
            # that fine cell can gain (half a fine cell to the square's edge, half a diagonal inside the
            # cell): a circle centred anywhere in an unblocked fine cell clears every lethal square.
            dist = (distance_transform_edt(~fine_lethal) - 0.5 - math.sqrt(0.5)) * self.fine_resolution
            # Blocked cells carry how deep a circle there would reach into the clearance (m), so that a
            # chair already too close (the map changed under it) may back out but never go deeper.
            blocked = dist < self.radius
            fine_risk[blocked] = BLOCKED + (self.radius - dist[blocked])
        # A border all round: a lookup clipped into it is off the known map, deeper than any clearance.
        self.table = np.pad(fine_risk, 1, constant_values=OFF_MAP).astype(np.float32).reshape(-1)
        self._stride = cols * FINE + 2
        self._max_u, self._max_v = cols * FINE + 1, rows * FINE + 1
        self._x0 = geometry.origin_x - self.fine_resolution
        self._y0 = geometry.origin_y - self.fine_resolution

    def _index(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        # u, v: fine-grid coordinates from the padded origin, clipped (in place) into the BLOCKED border
        # when outside; the row and column are clipped apart, so an index can never wrap into another row.
        np.clip(u, 0, self._max_u, out=u)
        np.clip(v, 0, self._max_v, out=v)
        index = v.astype(np.int32)
        index *= np.int32(self._stride)
        index += u.astype(np.int32)
        return index

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Table values at world points (any shape); BLOCKED off the map."""
        inv = np.float32(1.0 / self.fine_resolution)
        u = (np.asarray(x, np.float32) - np.float32(self._x0)) * inv
        v = (np.asarray(y, np.float32) - np.float32(self._y0)) * inv
        return self.table[self._index(u, v)]

    def outline_hits(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, spacing: float = 0.05) -> np.ndarray:
        """Per pose (any shape): how many points of the chair's real (unpadded) outline, sampled every
        ``spacing`` m, lie in a lethal square or off the map. Exact at the fine grid; costlier than the
        circles."""
        fp = self.footprint
        hl, hw = fp.length / 2.0, fp.width / 2.0
        corners = np.array([[hl, hw], [hl, -hw], [-hl, -hw], [-hl, hw]]) + [fp.x_offset, 0.0]
        pts = []
        for a, b in zip(corners, np.roll(corners, -1, axis=0)):
            n = max(2, int(np.ceil(np.hypot(*(b - a)) / spacing)))
            pts.append(a + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b - a))
        pts = np.vstack(pts).astype(np.float32)
        inv = np.float32(1.0 / self.fine_resolution)
        u0 = (x - np.float32(self._x0)) * inv
        v0 = (y - np.float32(self._y0)) * inv
        c, s = np.cos(yaw), np.sin(yaw)
        hits = np.zeros(np.shape(x), dtype=np.int32)
        for px, py in pts:
            u = u0 + (px * c - py * s) * inv
            v = v0 + (px * s + py * c) * inv
            hits += np.take(self.lethal_fine, self._index(u, v))
        return hits

    def footprint_values(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Per pose (any shape), the highest table value over the footprint's circles."""
        inv = np.float32(1.0 / self.fine_resolution)
        # Fine-grid coordinates of the pose, shared by all circles; each circle adds offset * heading.
        u0 = (x - np.float32(self._x0)) * inv
        v0 = (y - np.float32(self._y0)) * inv
        c, s = np.cos(yaw), np.sin(yaw)
        reach = float(np.max(np.abs(self.offsets))) * inv
        # Usually every circle of every pose lies on the map: then no clipping is needed (an exact shortcut).
        inside = (u0.min() - reach >= 0 and u0.max() + reach < self._max_u
                  and v0.min() - reach >= 0 and v0.max() + reach < self._max_v)
        u, v = np.empty_like(u0), np.empty_like(v0)
        worst = None
        for offset in self.offsets:
            k = np.float32(offset) * inv
            np.multiply(c, k, out=u)
            u += u0
            np.multiply(s, k, out=v)
            v += v0
            if inside:
                index = v.astype(np.int32)
                index *= np.int32(self._stride)
                index += u.astype(np.int32)
            else:
                index = self._index(u, v)
            value = np.take(self.table, index)
            worst = value if worst is None else np.maximum(worst, value, out=worst)
        return worst


class RouteField:
    """Distance (m) from each cell of the fused window to the global route, for the route critic."""

    def __init__(self, route: np.ndarray, geometry: GridGeometry):
        self.geometry = geometry
        on_route = np.zeros(geometry.shape, dtype=bool)
        # Densify the polyline to half a cell, so every cell it crosses is marked.
        pts = [route[:1]]
        for a, b in zip(route[:-1], route[1:]):
            n = max(1, int(np.ceil(np.hypot(*(b - a)) / (geometry.resolution / 2))))
            pts.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
        pts = np.vstack(pts)
        col, row = geometry.world_to_cell(pts[:, 0], pts[:, 1])
        inside = geometry.contains_cell(col, row)
        on_route[row[inside], col[inside]] = True
        if on_route.any():
            dist = distance_transform_edt(~on_route) * geometry.resolution
        else:  # the route lies outside the window: no guidance inside it
            dist = np.zeros(geometry.shape)
        self.table = np.append(dist.astype(np.float32).reshape(-1), np.float32(0.0))

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        from lrm_nav.core.camera import cell_index

        return self.table[cell_index(self.geometry, x, y)]


@dataclass
class CriticData:
    """What the critics share in one cycle (Nav2's CriticData): the batch and the goal."""

    x: np.ndarray  # (h, k) poses after each step, time-major
    y: np.ndarray
    yaw: np.ndarray
    costmap: FootprintCostMap
    target: tuple  # (x, y): what the terminal terms aim at (a point on the route, or the goal)
    footprint_risk: np.ndarray | None = None  # (h, k), filled by RiskCritic
    collision: np.ndarray | None = None  # (k,), filled by RiskCritic
    start_depth: float = -1.0  # how deep the chair's pose now reaches into a clearance (m); < 0: clear
    start_hits: int = 0  # outline points of the chair's pose now in lethal cells (when start_depth >= 0)
    route: RouteField | None = None


class RiskCritic:
    """w_risk * sum_t mu over the footprint; marks rollouts that touch lethal cells or leave the map."""

    def __init__(self, weight: float = 1.0):
        self.weight = weight

    # Cost per metre of clearance intrusion per step, so that a chair that is too close moves out.
    INTRUSION = np.float32(200.0)

    def score(self, data: CriticData) -> np.ndarray:
        values = data.costmap.footprint_values(data.x, data.y, data.yaw)
        deepest = values.max(axis=0)
        if data.start_depth < 0.0:
            data.collision = deepest >= BLOCKED
            extra = 0.0
        else:
            # Already inside a clearance (the map changed under the chair): the circles cannot tell a way
            # out from a way in, so the real outline is tested exactly: no rollout may put more of it in
            # lethal cells than is there now (none, unless a new obstacle appeared on the chair), and it
            # pays to stay inside.
            hits = data.costmap.outline_hits(data.x, data.y, data.yaw)
            data.collision = (hits > data.start_hits).any(axis=0) | (deepest >= OFF_MAP)
            extra = self.INTRUSION * np.maximum(values - BLOCKED, 0.0).sum(axis=0)
        data.footprint_risk = np.minimum(values, np.float32(1.0), out=values)
        return np.float32(self.weight) * data.footprint_risk.sum(axis=0) + extra


class TerminalDistanceCritic:
    """w_terminal * |p_H - target|: progress towards the target at the end of the horizon."""

    def __init__(self, weight: float = 12.0):
        self.weight = weight

    def score(self, data: CriticData) -> np.ndarray:
        return np.float32(self.weight) * np.hypot(data.x[-1] - np.float32(data.target[0]),
                                                  data.y[-1] - np.float32(data.target[1]))


class HeadingCritic:
    """w_heading * wrap(bearing from p_H to the target - theta_H)^2; nothing once p_H is at the target."""

    def __init__(self, weight: float = 0.5, near: float = 0.3):
        self.weight = weight
        self.near = near

    def score(self, data: CriticData) -> np.ndarray:
        dx = np.float32(data.target[0]) - data.x[-1]
        dy = np.float32(data.target[1]) - data.y[-1]
        error = wrap_angle(np.arctan2(dy, dx) - data.yaw[-1])
        return np.where(np.hypot(dx, dy) > self.near, np.float32(self.weight) * error * error, np.float32(0.0))


class RouteCritic:
    """w_route * mean_t distance from the route (beyond the paper): keeps rollouts on the global route, so
    the chair goes straight out of a door before it turns, rather than cutting the corner into the jamb."""

    def __init__(self, weight: float = 2.0):
        self.weight = weight

    def score(self, data: CriticData) -> np.ndarray:
        if data.route is None or self.weight == 0.0:
            return np.zeros(data.x.shape[1], dtype=np.float32)
        return np.float32(self.weight) * data.route.lookup(data.x, data.y).mean(axis=0)


def lethal_from_percent(lethal_cost: float) -> float:
    """The lethal threshold on mu (0..1) for ``lethal_cost`` on the 0..100 grid."""
    if not 0.0 < lethal_cost <= 100.0 or not math.isfinite(lethal_cost):
        raise ValueError(f"lethal_cost must be in (0, 100], got {lethal_cost}")
    return lethal_cost / 100.0
