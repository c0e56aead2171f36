"""MPPI critics: each scores every rollout at once (``score(data) -> (k,)``), as Nav2's critics do.

The rollout cost is the paper's, J_k = w_risk * sum_t mu(x_t, y_t) + w_terminal * |p_H - p_goal| +
w_heading * wrap(bearing - theta_H)^2, with the risk read over the chair's footprint, and a rollout whose
footprint touches a lethal cell or leaves the known map marked as a collision.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt  # the route field

from lrm_nav.core.compiled import jit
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
        rows, cols = mu.shape
        self.fine_resolution = geometry.resolution / FINE
        self.footprint = footprint
        # A border all round: a lookup clipped into it is off the known map, deeper than any clearance.
        table = np.full((rows * FINE + 2, cols * FINE + 2), OFF_MAP, dtype=np.float32)
        # The lethal squares on the fine grid, for the exact outline test of a chair already too close.
        lethal_fine = np.ones(table.shape, dtype=bool)
        _fill_fine(mu, lethal_cells, FINE, table, lethal_fine)
        if lethal_cells.any():
            _stamp_clearance(lethal_cells, FINE, np.float32(self.fine_resolution), np.float32(self.radius),
                             table[1:-1, 1:-1])
        self.table = table.reshape(-1)
        self.lethal_fine = lethal_fine.reshape(-1)
        self._stride = cols * FINE + 2
        self._max_u, self._max_v = cols * FINE + 1, rows * FINE + 1
        self._x0 = geometry.origin_x - self.fine_resolution
        self._y0 = geometry.origin_y - self.fine_resolution
        # Circle offsets and outline points in fine cells, as the compiled lookups take them.
        inv = np.float32(1.0 / self.fine_resolution)
        self._fine_offsets = (self.offsets * inv).astype(np.float32)
        self._fine_outline = (footprint_outline(footprint) * inv).astype(np.float32)

    def _frame(self):
        inv = np.float32(1.0 / self.fine_resolution)
        return (np.float32(self._x0), np.float32(self._y0), inv, self._stride, np.float32(self._max_u),
                np.float32(self._max_v))

    def footprint_values(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, cos=None, sin=None) -> np.ndarray:
        """Per pose (2-D arrays, e.g. (h, k)), the highest table value over the footprint's circles.
        ``cos``/``sin`` of ``yaw`` may be passed when the caller has them (a rollout does)."""
        x, y, cos, sin = _poses(x, y, yaw, cos, sin)
        out = np.empty(x.shape, dtype=np.float32)
        _circles_max(x, y, cos, sin, self._fine_offsets, self.table, *self._frame(), out)
        return out

    def outline_hits(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, cos=None, sin=None,
                     values=None) -> np.ndarray:
        """Per pose (2-D arrays): how many points of the chair's real (unpadded) outline, sampled every
        5 cm, lie in a lethal square or off the map. Exact at the fine grid; costlier than the circles.
        ``values`` (the poses' ``footprint_values``) skips the poses whose circles are clear: the circles
        cover the outline, so none of its points can be in a lethal square there."""
        x, y, cos, sin = _poses(x, y, yaw, cos, sin)
        values = np.full(x.shape, BLOCKED, np.float32) if values is None else _as_2d(values)
        out = np.empty(x.shape, dtype=np.int32)
        _outline_count(x, y, cos, sin, values, self._fine_outline, self.lethal_fine, *self._frame(), out)
        return out

    def collisions(self, r, start_depth: float = -1.0, start_hits: int = 0, values=None) -> np.ndarray:
        """(k,) whether each rollout ``r`` (a models.Rollout, (h, k)) collides: a circle within reach of a
        lethal cell or off the map at any step; or, for a chair already inside a clearance
        (``start_depth`` >= 0, the map changed under it), more of its real outline in lethal cells than the
        ``start_hits`` there now, or off the map. ``values``: the rollout's footprint_values, if known."""
        values = self.footprint_values(r.x, r.y, r.yaw, r.cos, r.sin) if values is None else values
        deepest = values.max(axis=0)
        if start_depth < 0.0:
            return deepest >= BLOCKED
        # The circles cannot tell a way out from a way in: the real outline is tested exactly, each
        # rollout only until it is known to collide.
        x, y, cos, sin = _poses(r.x, r.y, r.yaw, r.cos, r.sin)
        out = np.empty(x.shape[1], dtype=np.bool_)
        _outline_collides(x, y, cos, sin, _as_2d(values), self._fine_outline, self.lethal_fine, *self._frame(),
                          start_hits, out)
        return out


def _poses(x, y, yaw, cos, sin):
    """x, y, cos(yaw), sin(yaw) as 2-D float32 arrays (cos/sin computed unless given)."""
    return (_as_2d(x), _as_2d(y), _as_2d(np.cos(yaw) if cos is None else cos),
            _as_2d(np.sin(yaw) if sin is None else sin))


@jit
def _fill_fine(mu, lethal, fine, table, lethal_fine):
    """Inside the one-cell border: each fine cell takes the highest risk in the 3 x 3 map cells round its
    own (NaN counted as 1; the map's edge repeated), and whether its map cell is lethal."""
    rows, cols = mu.shape
    for r in range(rows):
        for c in range(cols):
            near = np.float32(0.0)
            for rr in range(max(r - 1, 0), min(r + 2, rows)):
                for cc in range(max(c - 1, 0), min(c + 2, cols)):
                    value = mu[rr, cc]
                    near = max(near, np.float32(1.0) if np.isnan(value) else value)
            for i in range(fine):
                for j in range(fine):
                    table[1 + r * fine + i, 1 + c * fine + j] = near
                    lethal_fine[1 + r * fine + i, 1 + c * fine + j] = lethal[r, c]


@jit
def _stamp_clearance(lethal, fine, fine_resolution, radius, fine_risk):
    """Marks in ``fine_risk`` the fine cells where a circle of ``radius`` centred anywhere in the cell could
    touch a lethal cell's square: BLOCKED + how deep it would reach (m). Only lethal cells on the edge of a
    lethal region are stamped (the nearest lethal point to any outside point lies on such a cell); the
    inside of every lethal square is blocked at full depth."""
    rows, cols = lethal.shape
    half_diagonal = np.float32(np.sqrt(0.5))  # fine cells: the most a point in a cell is from its centre
    reach = int(np.ceil(radius / fine_resolution + half_diagonal)) + 1
    deepest = BLOCKED + radius + half_diagonal * fine_resolution
    for r in range(rows):
        for c in range(cols):
            if not lethal[r, c]:
                continue
            fine_risk[r * fine : (r + 1) * fine, c * fine : (c + 1) * fine] = deepest
            edge = False
            for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                rr, cc = r + dr, c + dc
                if 0 <= rr < rows and 0 <= cc < cols and not lethal[rr, cc]:
                    edge = True
            if not edge:
                continue
            lo_u, hi_u, lo_v, hi_v = c * fine, (c + 1) * fine, r * fine, (r + 1) * fine
            for v in range(max(0, lo_v - reach), min(rows * fine, hi_v + reach)):
                dv = max(max(lo_v - (v + 0.5), (v + 0.5) - hi_v), 0.0)
                for u in range(max(0, lo_u - reach), min(cols * fine, hi_u + reach)):
                    du = max(max(lo_u - (u + 0.5), (u + 0.5) - hi_u), 0.0)
                    distance = (np.sqrt(du * du + dv * dv) - half_diagonal) * fine_resolution
                    if distance < radius:
                        fine_risk[v, u] = max(fine_risk[v, u], BLOCKED + radius - distance)


def _as_2d(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float32)
    return a.reshape(1, 1) if a.ndim == 0 else a


@jit
def _fine_index(u, v, stride, max_u, max_v):
    # Fine-grid coordinates from the padded origin; outside (or NaN) clipped into the border, which is
    # off the known map. Row and column are clipped apart, so an index can never wrap into another row.
    if not u >= 0.0:
        u = 0.0
    elif u > max_u:
        u = max_u
    if not v >= 0.0:
        v = 0.0
    elif v > max_v:
        v = max_v
    return int(v) * stride + int(u)


@jit
def _circles_max(x, y, cos, sin, offsets, table, x0, y0, inv, stride, max_u, max_v, out):
    rows, cols = x.shape
    for i in range(rows):
        for j in range(cols):
            u0 = (x[i, j] - x0) * inv
            v0 = (y[i, j] - y0) * inv
            c, s = cos[i, j], sin[i, j]
            worst = table[_fine_index(u0 + offsets[0] * c, v0 + offsets[0] * s, stride, max_u, max_v)]
            for n in range(1, offsets.shape[0]):
                value = table[_fine_index(u0 + offsets[n] * c, v0 + offsets[n] * s, stride, max_u, max_v)]
                worst = max(worst, value)
            out[i, j] = worst


@jit
def _outline_count(x, y, cos, sin, values, points, lethal, x0, y0, inv, stride, max_u, max_v, out):
    rows, cols = x.shape
    for i in range(rows):
        for j in range(cols):
            if values[i, j] < BLOCKED:
                out[i, j] = 0
                continue
            out[i, j] = _outline_hits_at((x[i, j] - x0) * inv, (y[i, j] - y0) * inv, cos[i, j], sin[i, j], points,
                                         lethal, stride, max_u, max_v, points.shape[0])


@jit
def _outline_collides(x, y, cos, sin, values, points, lethal, x0, y0, inv, stride, max_u, max_v, allowed, out):
    """Per rollout (column): off the map, or more than ``allowed`` outline points in lethal squares, at
    any step; a rollout's steps are walked only until it is known to collide."""
    rows, cols = x.shape
    for j in range(cols):
        out[j] = False
        for i in range(rows):
            if values[i, j] >= OFF_MAP:
                out[j] = True
                break
            if values[i, j] < BLOCKED:
                continue
            if _outline_hits_at((x[i, j] - x0) * inv, (y[i, j] - y0) * inv, cos[i, j], sin[i, j], points, lethal,
                                stride, max_u, max_v, allowed) > allowed:
                out[j] = True
                break


@jit
def _outline_hits_at(u0, v0, c, s, points, lethal, stride, max_u, max_v, limit):
    """How many outline points of the pose at fine coordinates (u0, v0), heading (c, s), lie in lethal
    squares (or off the map); counting stops once past ``limit``."""
    hits = 0
    for n in range(points.shape[0]):
        px, py = points[n, 0], points[n, 1]
        if lethal[_fine_index(u0 + px * c - py * s, v0 + px * s + py * c, stride, max_u, max_v)]:
            hits += 1
            if hits > limit:
                break
    return hits


class RouteField:
    """Distance (m) from each cell of a grid to the global route, for the route critic. Built once per
    route on the route's own grid (not per cycle on the moving window); 0 off that grid."""

    def __init__(self, route: np.ndarray, geometry: GridGeometry):
        if geometry.origin_yaw != 0.0:
            raise ValueError("the route grid must be axis-aligned")
        self.geometry = geometry
        route = np.asarray(route, dtype=np.float64).reshape(-1, 2)
        # Densify the polyline to half a cell, so every cell it crosses is marked.
        seg = np.diff(route, axis=0)
        n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / (geometry.resolution / 2))).astype(int)
        which = np.repeat(np.arange(len(seg)), n)
        frac = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 1) / np.repeat(n, n)
        pts = np.vstack([route[:1], route[which] + frac[:, None] * seg[which]])
        col, row = geometry.world_to_cell(pts[:, 0], pts[:, 1])
        inside = geometry.contains_cell(col, row)
        on_route = np.zeros(geometry.shape, dtype=bool)
        on_route[row[inside], col[inside]] = True
        if on_route.any():
            dist = distance_transform_edt(~on_route) * geometry.resolution
        else:  # the route lies outside the grid: no guidance on it
            dist = np.zeros(geometry.shape)
        self.table = dist.astype(np.float32)

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distances at world points (2-D arrays); 0 off the grid."""
        x, y = _as_2d(x), _as_2d(y)
        g = self.geometry
        out = np.empty(x.shape, dtype=np.float32)
        _cell_values(self.table, np.float32(g.origin_x), np.float32(g.origin_y), np.float32(1.0 / g.resolution),
                     x, y, np.float32(0.0), out)
        return out


@jit
def _cell_values(table, x0, y0, inv, x, y, outside, out):
    height, width = table.shape
    rows, cols = x.shape
    for i in range(rows):
        for j in range(cols):
            u = (x[i, j] - x0) * inv
            v = (y[i, j] - y0) * inv
            # The comparisons are false for NaN too: off the grid.
            if u >= 0.0 and v >= 0.0 and u < width and v < height:
                out[i, j] = table[int(v), int(u)]
            else:
                out[i, j] = outside


@dataclass
class CriticData:
    """What the critics share in one cycle (Nav2's CriticData): the batch and the goal."""

    rollout: object  # models.Rollout: x, y, yaw, cos, sin, each (h, k), time-major
    costmap: FootprintCostMap
    target: tuple  # (x, y): what the terminal terms aim at (a point on the route, or the goal)
    footprint_risk: np.ndarray | None = None  # (h, k), filled by RiskCritic
    collision: np.ndarray | None = None  # (k,), filled by RiskCritic
    start_depth: float = -1.0  # how deep the chair's pose now reaches into a clearance (m); < 0: clear
    start_hits: int = 0  # outline points of the chair's pose now in lethal cells (when start_depth >= 0)
    route: RouteField | None = None
    # The route planner's cost-to-go (then ``target`` is the goal): the terminal terms read it.
    cost_to_go: object | None = None
    _near_goal: tuple | None = None

    @property
    def x(self) -> np.ndarray:
        return self.rollout.x

    @property
    def y(self) -> np.ndarray:
        return self.rollout.y

    @property
    def yaw(self) -> np.ndarray:
        return self.rollout.yaw

    def near_goal(self):
        """(cost-to-go at p_H, weight of the straight-to-goal terms: 1 at the goal, 0 beyond NEAR_GOAL);
        read once per cycle for the terminal critics that share it."""
        if self._near_goal is None:
            value = self.cost_to_go.lookup(self.x[-1], self.y[-1])
            weight = np.clip(np.float32(2.0) - value * np.float32(2.0 / NEAR_GOAL), 0.0, 1.0).astype(np.float32)
            self._near_goal = (value, weight)
        return self._near_goal


class RiskCritic:
    """w_risk * sum_t mu over the footprint; marks rollouts that touch lethal cells or leave the map."""

    def __init__(self, weight: float = 1.0):
        self.weight = weight

    # Cost per metre of clearance intrusion per step, so that a chair that is too close moves out.
    INTRUSION = np.float32(200.0)

    def score(self, data: CriticData) -> np.ndarray:
        r = data.rollout
        values = data.costmap.footprint_values(r.x, r.y, r.yaw, r.cos, r.sin)
        # Already inside a clearance (the map changed under the chair), the outline is tested exactly and it
        # pays to get out: no rollout may put more of the chair in lethal cells than is there now.
        data.collision = data.costmap.collisions(r, data.start_depth, data.start_hits, values)
        extra = 0.0 if data.start_depth < 0.0 else self.INTRUSION * np.maximum(values - BLOCKED, 0.0).sum(axis=0)
        data.footprint_risk = np.minimum(values, np.float32(1.0), out=values)
        return np.float32(self.weight) * data.footprint_risk.sum(axis=0) + extra


# Within this cost-to-go (m) of the goal, the terminal terms blend into the paper's straight distance and
# bearing to the goal point itself (the field is coarse there: its cells are 0.3 m).
NEAR_GOAL = 1.0


class TerminalDistanceCritic:
    """w_terminal * |p_H - target|: progress towards the target at the end of the horizon. With the route's
    cost-to-go (beyond the paper; the target is then the goal), the distance is the cost-to-go from p_H: on
    open ground the same distance to the goal, but measured round walls and through doors, so no rollout
    gains by heading for the goal through a tent wall; the last metre is the straight distance."""

    def __init__(self, weight: float = 12.0):
        self.weight = weight

    def score(self, data: CriticData) -> np.ndarray:
        direct = np.hypot(data.x[-1] - np.float32(data.target[0]), data.y[-1] - np.float32(data.target[1]))
        if data.cost_to_go is None:
            return np.float32(self.weight) * direct
        value, near = data.near_goal()
        return np.float32(self.weight) * (near * direct + (np.float32(1.0) - near) * value)


class HeadingCritic:
    """w_heading * wrap(bearing from p_H to the target - theta_H)^2; nothing once p_H is at the target.
    With the cost-to-go, the bearing is the direction of travel along the cheapest way at p_H (the
    bearing to the goal in the last metre)."""

    def __init__(self, weight: float = 0.5, near: float = 0.3):
        self.weight = weight
        self.near = near

    def score(self, data: CriticData) -> np.ndarray:
        dx = np.float32(data.target[0]) - data.x[-1]
        dy = np.float32(data.target[1]) - data.y[-1]
        error = wrap_angle(np.arctan2(dy, dx) - data.yaw[-1])
        to_target = np.where(np.hypot(dx, dy) > self.near, error * error, np.float32(0.0))
        if data.cost_to_go is None:
            return np.float32(self.weight) * to_target
        _, near = data.near_goal()
        along = wrap_angle(data.cost_to_go.heading_at(data.x[-1], data.y[-1]) - data.yaw[-1])
        return np.float32(self.weight) * (near * to_target + (np.float32(1.0) - near) * along * along)


class RouteCritic:
    """w_route * mean_t distance from the route (beyond the paper): keeps rollouts on the global route, so
    the chair goes straight out of a door before it turns, rather than cutting the corner into the jamb."""

    def __init__(self, weight: float = 2.0):
        self.weight = weight

    def score(self, data: CriticData) -> np.ndarray:
        if data.route is None or self.weight == 0.0:
            return np.zeros(data.x.shape[1], dtype=np.float32)
        return np.float32(self.weight) * data.route.lookup(data.x, data.y).mean(axis=0)


@functools.lru_cache(maxsize=8)
def footprint_outline(footprint: Footprint, spacing: float = 0.05) -> np.ndarray:
    """(n, 2) points every ``spacing`` m along the chair's real (unpadded) outline, in base_link (read-only:
    one array per footprint, shared)."""
    corners = footprint.corners(0.0, 0.0, 0.0)
    pts = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        n = max(2, int(np.ceil(np.hypot(*(b - a)) / spacing)))
        pts.append(a + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b - a))
    outline = np.vstack(pts)
    outline.setflags(write=False)
    return outline


def lethal_from_percent(lethal_cost: float) -> float:
    """The lethal threshold on mu (0..1) for ``lethal_cost`` on the 0..100 grid."""
    if not 0.0 < lethal_cost <= 100.0 or not math.isfinite(lethal_cost):
        raise ValueError(f"lethal_cost must be in (0, 100], got {lethal_cost}")
    return lethal_cost / 100.0
