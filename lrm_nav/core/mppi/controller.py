"""The risk-aware navigation controller: goal bookkeeping, the global route, and MPPI, without ROS.

``mppi_controller`` (the node) and the Monte-Carlo runner both drive this class: feed it the latched
precomputed layers, each new fused window and the pose; ``step`` says what to command and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lrm_nav.core.fusion import fuse
from lrm_nav.core.grid import GridGeometry, resample
from lrm_nav.core.mppi.critics import FootprintCostMap, RouteField
from lrm_nav.core.mppi.optimizer import MPPIOptimizer, MPPISettings
from lrm_nav.core.mppi.route import lookahead_point, plan, route_blocked
from lrm_nav.core.q500m import Footprint

IDLE, ACTIVE, REACHED, BLOCKED = "idle", "active", "reached", "blocked"


@dataclass
class ControllerSettings:
    mppi: MPPISettings = field(default_factory=MPPISettings)
    footprint: Footprint = field(default_factory=Footprint)
    goal_tolerance: float = 0.3
    lethal_cost: float = 100.0
    route_risk_weight: float = 10.0  # each metre of the route costs 1 + this * mu
    # ... plus up to this much near lethal cells, fading out over route_clearance_distance m: routes keep to
    # the middle of passages and meet doors square on, so the 1.1 m chair has room to turn into them.
    route_clearance_weight: float = 3.0
    route_clearance_distance: float = 0.9
    route_method: str = "noisy_or"  # how the precomputed layers combine for the route
    replan_period: float = 1.0
    # m along the route that MPPI aims at; None: the horizon's reach (v_max * horizon * dt), so that the
    # terminal term rewards all the progress a rollout can make (a shorter one makes stopping short of a
    # risky band look as good as crossing it).
    lookahead: float | None = None
    unknown_risk: float = 0.0
    # Beyond the paper: MPPI's terminal terms read the route's cost-to-go to the goal (distance round walls
    # and through doors) instead of aiming straight at a lookahead point on the route (or at the goal once
    # it is within reach), which cuts corners into door jambs. False: the lookahead point.
    terminal_cost_to_go: bool = True


@dataclass
class Decision:
    command: tuple  # (v, w)
    state: str  # idle, active, reached, blocked
    reason: str
    plan: np.ndarray | None = None  # (h, 3) the optimal rollout
    route: np.ndarray | None = None  # (n, 2)
    target: tuple | None = None


class NavigationController:
    def __init__(self, settings: ControllerSettings):
        self.settings = settings
        self.optimizer = MPPIOptimizer(settings.mppi)
        self.goal = None
        self.precomputed: dict = {}  # name -> (risk 0..100 NaN unknown, geometry)
        self._route_base = None  # (mu, geometry) of the precomputed layers, fused
        self.costmap: FootprintCostMap | None = None
        self.window = None  # (mu, geometry) of the newest fused map
        self.route = None
        self.cost_to_go = None
        self._planned_at = -math.inf
        self._route_checked = False  # whether the route has been checked against the newest window
        self._lethal = settings.lethal_cost / 100.0
        self._half_width = settings.footprint.width / 2.0 + settings.footprint.padding

    # Inputs -------------------------------------------------------------------------------------------
    def set_goal(self, x: float, y: float, yaw: float = 0.0) -> None:
        self.goal = (float(x), float(y), float(yaw))
        self.route = None
        self._planned_at = -math.inf
        self.optimizer.reset()

    def clear_goal(self) -> None:
        self.goal = None
        self.route = None
        self.optimizer.reset()

    def set_precomputed(self, name: str, risk: np.ndarray, geometry: GridGeometry) -> None:
        """A latched whole map (slope, static) for the route; risk 0..100, NaN unknown."""
        self.precomputed[name] = (np.asarray(risk, dtype=np.float32), geometry)
        self._route_base = None
        self._planned_at = -math.inf

    def set_fused(self, mu: np.ndarray, geometry: GridGeometry) -> None:
        """The newest fused window (mu 0..1; NaN unknown)."""
        mu = np.asarray(mu, dtype=np.float32)
        if mu.shape != geometry.shape:
            raise ValueError(f"fused map of {mu.shape} cells on a grid of {geometry.shape}")
        if self.window is not None and self.window[1] == geometry and np.array_equal(self.window[0], mu,
                                                                                       equal_nan=True):
            return  # the same map again: keep the prepared cost map
        self.window = (mu, geometry)
        self.costmap = FootprintCostMap(mu, geometry, self.settings.footprint, self._lethal)
        self._route_checked = False

    # Route --------------------------------------------------------------------------------------------
    def _base(self):
        if self._route_base is None and self.precomputed:
            res = self.window[1].resolution if self.window else 0.3
            xs, ys = [], []
            for risk, g in self.precomputed.values():
                corners = np.array([[0, 0], [g.width, 0], [0, g.height], [g.width, g.height]]) * g.resolution
                c, s = math.cos(g.origin_yaw), math.sin(g.origin_yaw)
                xs += list(g.origin_x + c * corners[:, 0] - s * corners[:, 1])
                ys += list(g.origin_y + s * corners[:, 0] + c * corners[:, 1])
            # On the fused window's lattice, so that pasting the window is cell for cell.
            x0, y0 = math.floor(min(xs) / res) * res, math.floor(min(ys) / res) * res
            geometry = GridGeometry.covering(x0, y0, max(xs), max(ys), res)
            names = sorted(self.precomputed)
            stack = np.stack([resample(*self.precomputed[n], geometry) for n in names])
            mu = fuse(stack, self.settings.route_method, lethal_layers=[n == "static" for n in names],
                      unknown_risk=self.settings.unknown_risk)
            mu[np.isnan(stack).all(axis=0)] = np.nan  # ground no layer has seen stays unknown
            self._route_base = (mu, geometry)
        return self._route_base

    def _route_grid(self):
        base = self._base()
        if base is None:
            return self.window
        mu, geometry = base[0].copy(), base[1]
        window_mu, window_geometry = self.window
        pasted = resample(window_mu * np.float32(100.0), window_geometry, geometry) / np.float32(100.0)
        known = np.isfinite(pasted)
        mu[known] = pasted[known]
        return mu, geometry

    def _settle_radius(self) -> float:
        """How far (m) from the chair the cost-to-go must be exact: as far as a rollout can end before the
        next plan (the horizon's reach plus a replan period at top speed), a metre to spare. Beyond it the
        search from the goal stops: near the goal it settles a small part of the site."""
        m = self.settings.mppi
        return m.v_max * (m.horizon * m.dt + self.settings.replan_period) + 1.0

    def _replan(self, position, now: float) -> None:
        mu, geometry = self._route_grid()
        s = self.settings
        self.route, self.cost_to_go = plan(mu, geometry, position, self.goal[:2], self._half_width,
                                           s.route_risk_weight, s.unknown_risk, self._lethal,
                                           s.route_clearance_weight, s.route_clearance_distance,
                                           self._settle_radius())
        self._planned_at = now
        self._route_checked = True  # planned over the newest window
        # The route critic's distance field, once per route on the route's grid.
        self.optimizer.route_field = None if self.route is None else RouteField(self.route, geometry)

    def _blocked_by_window(self) -> bool:
        """Whether the newest window blocks the route (checked once per new window or route)."""
        if self._route_checked:
            return False
        self._route_checked = True
        return route_blocked(self.route, *self.window, self._half_width, self._lethal)

    # Control ------------------------------------------------------------------------------------------
    def step(self, pose, velocity, now: float) -> Decision:
        """What to command at ``pose`` (x, y, yaw) moving at ``velocity`` (v, w), time ``now`` (s)."""
        if self.goal is None:
            return Decision((0.0, 0.0), IDLE, "no goal")
        if self.costmap is None:
            return Decision((0.0, 0.0), ACTIVE, "no fused map yet")
        gx, gy, _ = self.goal
        distance = math.hypot(gx - pose[0], gy - pose[1])
        if distance <= self.settings.goal_tolerance:
            self.clear_goal()
            return Decision((0.0, 0.0), REACHED, f"goal reached ({distance:.2f} m)")
        due = now - self._planned_at >= self.settings.replan_period
        if self.route is None or due or self._blocked_by_window():
            self._replan(pose[:2], now)
        if self.route is None:
            # Every way to the goal is blocked by known lethal cells (a person in a doorway, a gap narrower
            # than the chair): wait, and look again at the next replan.
            self.optimizer.reset()
            return Decision((0.0, 0.0), BLOCKED, "no route to the goal past lethal cells: stopped, replanning")
        if self.settings.terminal_cost_to_go:
            # The terminal terms follow the route's cost-to-go to the goal itself.
            target = (gx, gy)
            self.optimizer.cost_to_go = self.cost_to_go
        else:
            s = self.settings.mppi
            lookahead = self.settings.lookahead or s.v_max * s.horizon * s.dt
            point, nearest = lookahead_point(self.route, pose[:2], lookahead)
            remaining = float(np.hypot(*np.diff(self.route[nearest:], axis=0).T).sum())
            target = (gx, gy) if remaining <= lookahead else (float(point[0]), float(point[1]))
            self.optimizer.cost_to_go = None
        result = self.optimizer.optimize(pose, velocity, self.costmap, target)
        if result.blocked:
            return Decision((0.0, 0.0), BLOCKED, "every rollout collides or leaves the map: stopping",
                            route=self.route, target=target)
        return Decision(result.command, ACTIVE, "tracking the route", result.plan, self.route, target)
