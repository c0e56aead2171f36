"""The controller's global route for one goal: planned over the precomputed maps (slope, static) fused
and the newest fused window pasted on them, planned again every ``replan_period`` and when a new window
blocks it, with its cost-to-go (what the terminal critics read) and the route critic's distance field."""

from __future__ import annotations

import math

import numpy as np

from lrm_nav.core.bounds import check_allocation
from lrm_nav.core.fusion import fuse
from lrm_nav.core.grid import GridGeometry, lattice_floor, resample
from lrm_nav.core.mppi.route import RouteField, RouteSettings, lookahead_point, plan, route_blocked


class GlobalRoute:
    """``route`` ((n, 2) or None: every way blocked), ``cost_to_go`` and ``field`` of the current goal."""

    # Where a new route leads off (m along it): its bearing there tells a change of the way round.
    FLIP_LOOKAHEAD = 2.0  # m

    def __init__(self, settings: RouteSettings, replan_period: float, half_width: float, lethal: float):
        self.settings = settings
        self.replan_period = replan_period
        self.half_width = half_width
        self.lethal = lethal
        self.precomputed: dict = {}  # name -> (risk 0..100 NaN unknown, geometry)
        self._base = None  # (mu, geometry) of the precomputed layers, fused
        self.route = None
        self.field = None  # the route critic's distance to the route, once per route
        self.cost_to_go = None
        self.planned_at = -math.inf
        self._checked = False  # whether the route has been checked against the newest window

    def forget(self) -> None:
        """Plan a new route at the next cycle."""
        self.route = None
        self.planned_at = -math.inf

    def set_precomputed(self, name: str, risk: np.ndarray, geometry: GridGeometry, resolution: float) -> None:
        """A latched whole map (see NavigationController.set_precomputed); ``resolution`` the lattice the
        route grid takes (the fused window's, or this map's before any window)."""
        if geometry.width * geometry.height == 0:
            raise ValueError(f"an empty {name} map ({geometry.width} x {geometry.height} cells)")
        layers = {**self.precomputed, name: (np.asarray(risk, dtype=np.float32), geometry)}
        union = union_geometry([g for _, g in layers.values()], resolution or geometry.resolution)
        check_allocation(union.width * union.height, "the route grid of the precomputed maps")
        self.precomputed = layers
        self._base = None
        self.planned_at = -math.inf

    def window_changed(self) -> None:
        self._checked = False

    def due(self, now: float, window) -> bool:
        """Whether to plan now: no route, ``replan_period`` passed, or the newest window blocks the route
        (checked once per new window or route)."""
        if self.route is None or now - self.planned_at >= self.replan_period:
            return True
        if self._checked:
            return False
        self._checked = True
        return route_blocked(self.route, *window, self.half_width, self.lethal)

    def plan(self, window, position, goal, now: float, settle_radius: float):
        """Plan from ``position`` to ``goal`` over the route grid; returns the bearing the new route leads
        off in (None without a route)."""
        mu, geometry = self._grid(window)
        self.route, self.cost_to_go = plan(mu, geometry, position, goal, self.half_width, self.settings,
                                           self.lethal, settle_radius)
        self.planned_at = now
        self._checked = True  # planned over the newest window
        bearing = None
        if self.route is not None and len(self.route) > 1:
            point, _ = lookahead_point(self.route, position, self.FLIP_LOOKAHEAD)
            bearing = math.atan2(point[1] - position[1], point[0] - position[0])
        # The route critic's distance field, once per route on the route's grid.
        self.field = None if self.route is None else RouteField(self.route, geometry)
        return bearing

    def _fused_base(self, resolution: float):
        if self._base is None and self.precomputed:
            # On the fused window's lattice, so that pasting the window is cell for cell.
            geometry = union_geometry([g for _, g in self.precomputed.values()], resolution)
            names = sorted(self.precomputed)
            stack = np.stack([resample(*self.precomputed[n], geometry) for n in names])
            mu = fuse(stack, self.settings.rule, lethal_layers=[n == "static" for n in names])
            mu[np.isnan(stack).all(axis=0)] = np.nan  # ground no layer has seen stays unknown
            self._base = (mu, geometry)
        return self._base

    def _grid(self, window):
        base = self._fused_base(window[1].resolution)
        if base is None:
            return window
        mu, geometry = base[0].copy(), base[1]
        window_mu, window_geometry = window
        pasted = resample(window_mu * np.float32(100.0), window_geometry, geometry) / np.float32(100.0)
        known = np.isfinite(pasted)
        mu[known] = pasted[known]
        return mu, geometry

    def heading(self, pose):
        """The heading (rad) the route leaves the chair's position in, or None without a route."""
        if self.cost_to_go is not None:
            return float(self.cost_to_go.heading_at(np.array([pose[0]], np.float32),
                                                    np.array([pose[1]], np.float32))[0])
        if self.route is None or len(self.route) < 2:
            return None
        point, _ = lookahead_point(self.route, pose[:2], 1.0)
        return math.atan2(point[1] - pose[1], point[0] - pose[0])

    def remaining(self, pose) -> float | None:
        """The cost-to-go (m) from the chair's position, None without one."""
        if self.cost_to_go is None:
            return None
        return float(self.cost_to_go.lookup(np.array([pose[0]], np.float32), np.array([pose[1]], np.float32))[0])

    def peak_ahead(self, pose, window, distance: float) -> float:
        """The highest fused mu on the route within ``distance`` m ahead of the chair (0 without one)."""
        if self.route is None or window is None:
            return 0.0
        mu, geometry = window
        route = np.asarray(self.route, dtype=np.float64)
        nearest = int(np.argmin(np.hypot(route[:, 0] - pose[0], route[:, 1] - pose[1])))
        ahead = route[nearest:]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ahead, axis=0).T))])
        points = ahead[along <= distance]
        # Sampled every half cell between the route's points.
        fine = []
        for a, b in zip(points[:-1], points[1:]):
            n = max(2, int(math.ceil(math.hypot(*(b - a)) / (geometry.resolution / 2.0))))
            fine.append(a + (b - a) * np.linspace(0.0, 1.0, n)[:, None])
        fine = np.vstack(fine) if fine else points
        col, row = geometry.world_to_cell(fine[:, 0], fine[:, 1])
        inside = geometry.contains_cell(col, row)
        values = mu[row[inside].astype(int), col[inside].astype(int)]
        values = values[np.isfinite(values)]
        return float(values.max()) if values.size else 0.0


def union_geometry(geometries, resolution: float) -> GridGeometry:
    """The axis-aligned grid at ``resolution``, its origin on that lattice, that covers every geometry."""
    xs, ys = [], []
    for g in geometries:
        corners = np.array([[0, 0], [g.width, 0], [0, g.height], [g.width, g.height]]) * g.resolution
        c, s = math.cos(g.origin_yaw), math.sin(g.origin_yaw)
        xs += list(g.origin_x + c * corners[:, 0] - s * corners[:, 1])
        ys += list(g.origin_y + s * corners[:, 0] + c * corners[:, 1])
    x0, y0 = lattice_floor(min(xs), resolution), lattice_floor(min(ys), resolution)
    return GridGeometry.covering(x0, y0, max(xs), max(ys), resolution)
