"""The fused map prepared for MPPI: per fine cell, the highest risk within a footprint circle's reach, and
where a circle could touch a lethal cell. Built once per map; per rollout step one lookup per circle.

Lookups at or above ``IN_CLEARANCE`` are within the footprint's reach of a lethal cell (``IN_CLEARANCE`` +
how deep, in m); ``OFF_MAP`` is off the known map. The collision check of a batch of rollouts
(``FootprintCostMap.collisions``) is the optimizer's own step, before any critic scores.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from lrm_nav.core.bounds import check_allocation
from lrm_nav.core.compiled import jit
from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.q500m import Footprint

IN_CLEARANCE = np.float32(2.0)
OFF_MAP = np.float32(100.0)
# The footprint is checked on a grid of about this cell size (m): 6 fine cells per map cell at 0.30 m.
FINE_CELL = 0.05


def fine_factor(resolution: float) -> int:
    """Fine cells per map cell at ``resolution`` (m): the nearest whole number giving about FINE_CELL."""
    return max(1, int(round(resolution / FINE_CELL)))


class FootprintCostMap:
    """The fused map prepared for the critics, once per map (not per rollout).

    One float32 table on a grid ``fine_factor(resolution)`` times finer than the map: the highest fused risk within the
    reach of a footprint circle centred there (the 3 x 3 cells around it), or ``IN_CLEARANCE`` where a circle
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
        if mu.shape != geometry.shape or mu.size == 0:
            raise ValueError(f"the cost map needs cells: risk {mu.shape} on a grid of {geometry.shape}")
        check_allocation(mu.size * fine_factor(geometry.resolution) ** 2, "the footprint cost map")
        # Unknown cells (NaN) are not known to be safe: off the known map.
        lethal_cells = ~(mu < lethal)
        rows, cols = mu.shape
        fine = self.fine = fine_factor(geometry.resolution)
        self.fine_resolution = geometry.resolution / fine
        self.footprint = footprint
        # A border all round: a lookup clipped into it is off the known map, deeper than any clearance.
        table = np.full((rows * fine + 2, cols * fine + 2), OFF_MAP, dtype=np.float32)
        # The lethal squares on the fine grid, for the exact outline test of a chair already too close.
        lethal_fine = np.ones(table.shape, dtype=bool)
        _fill_fine(mu, lethal_cells, fine, table, lethal_fine)
        if lethal_cells.any():
            _stamp_clearance(lethal_cells, fine, np.float32(self.fine_resolution), np.float32(self.radius),
                             table[1:-1, 1:-1])
        self.table = table.reshape(-1)
        self.lethal_fine = lethal_fine.reshape(-1)
        self._stride = cols * fine + 2
        self._max_u, self._max_v = cols * fine + 1, rows * fine + 1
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
        values = np.full(x.shape, IN_CLEARANCE, np.float32) if values is None else _as_2d(values)
        out = np.empty(x.shape, dtype=np.int32)
        _outline_count(x, y, cos, sin, values, self._fine_outline, self.lethal_fine, *self._frame(), out)
        return out

    def pose_state(self, x: float, y: float, yaw: float) -> tuple[float, float, int]:
        """(lookup, start_depth, start_hits) of the chair's pose now: its footprint lookup; how deep it
        reaches into a clearance (m; -1 when clear); and how many points of its real outline are in lethal
        cells (counted only when inside a clearance). What ``collisions`` compares a rollout against."""
        pose = [np.full((1, 1), v, np.float32) for v in (x, y, yaw, math.cos(yaw), math.sin(yaw))]
        here = float(self.footprint_values(*pose)[0, 0])
        if here >= OFF_MAP or here < IN_CLEARANCE:
            return here, -1.0, 0
        return here, here - float(IN_CLEARANCE), int(self.outline_hits(*pose)[0, 0])

    def collisions(self, r, start_depth: float = -1.0, start_hits: int = 0, values=None) -> np.ndarray:
        """(k,) whether each rollout ``r`` (a models.Rollout, (h, k)) collides: a circle within reach of a
        lethal cell or off the map at any step; or, for a chair already inside a clearance
        (``start_depth`` >= 0, the map changed under it), more of its real outline in lethal cells than the
        ``start_hits`` there now, or off the map. ``values``: the rollout's footprint_values, if known."""
        values = self.footprint_values(r.x, r.y, r.yaw, r.cos, r.sin) if values is None else values
        deepest = values.max(axis=0)
        if start_depth < 0.0:
            return deepest >= IN_CLEARANCE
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
    touch a lethal cell's square: IN_CLEARANCE + how deep it would reach (m). Only lethal cells on the edge of a
    lethal region are stamped (the nearest lethal point to any outside point lies on such a cell); the
    inside of every lethal square is blocked at full depth."""
    rows, cols = lethal.shape
    half_diagonal = np.float32(np.sqrt(0.5))  # fine cells: the most a point in a cell is from its centre
    reach = int(np.ceil(radius / fine_resolution + half_diagonal)) + 1
    deepest = IN_CLEARANCE + radius + half_diagonal * fine_resolution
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
                        fine_risk[v, u] = max(fine_risk[v, u], IN_CLEARANCE + radius - distance)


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
            if values[i, j] < IN_CLEARANCE:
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
            if values[i, j] < IN_CLEARANCE:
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


