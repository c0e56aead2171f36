"""The risk-aware navigation controller: goal bookkeeping, the global route, and MPPI, without ROS.

``mppi_controller`` (the node) and the Monte-Carlo runner both drive this class: feed it the latched
precomputed layers, each new fused window and the pose; ``step`` says what to command and why.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.bounds import check_allocation, check_coordinates
from lrm_nav.core.fusion import fuse
from lrm_nav.core.geometry import wrap_angle
from lrm_nav.core.grid import GridGeometry, resample
from lrm_nav.core.mppi.costmap import FootprintCostMap
from lrm_nav.core.mppi.critics import CriticsSettings
from lrm_nav.core.mppi.optimizer import MPPIOptimizer, MPPISettings
from lrm_nav.core.mppi.recovery import DrivenPath, ProgressChecker, Recovery, RecoverySettings
from lrm_nav.core.mppi.route import RouteField, RouteSettings, lookahead_point, plan, route_blocked
from lrm_nav.core.q500m import Q500M_OUTLINE, Footprint
from lrm_nav.core.settings import check, nested, setting


class State(enum.Enum):
    """What the controller is doing."""

    IDLE = "idle"  # no goal
    ACTIVE = "active"  # tracking the route
    PAUSED = "paused"  # an input is missing or stale: stopped until it is back
    BLOCKED = "blocked"  # every way is blocked now: stopped, looking again
    STALLED = "stalled"  # no progress for stall_timeout: a recovery (wait, back up, turn, replan) runs
    ABORTED = "aborted"  # the recoveries did not help: the goal is given up, with the reason
    REACHED = "reached"


@dataclass(frozen=True)
class ControllerSettings:
    """The navigation controller: MPPI and its critics, the chair's footprint, the global route, and the
    watchdog on its inputs."""

    mppi: MPPISettings = nested(MPPISettings)
    critics: CriticsSettings = nested(CriticsSettings)
    footprint: tuple[float, ...] = setting(Q500M_OUTLINE, "the chair's outline [length, width] or [length, "
                                                          "width, x_offset ahead of base_link]", "m")
    footprint_padding: float = setting(0.05, "safety margin added all round the outline", "m")
    goal_tolerance: float = setting(0.3, "the goal is reached within this distance", "m")
    lethal_cost: float = setting(100.0, "fused cost at and above which a cell is an obstacle", "0..100")
    route: RouteSettings = nested(RouteSettings, "route_")
    replan_period: float = setting(1.0, "the route is planned again this often (and when blocked)", "s")
    # Beyond the paper: the terminal terms read the route's cost-to-go to the goal (distance round walls and
    # through doors) instead of aiming straight at a lookahead point on the route, which cuts corners into
    # door jambs.
    terminal_cost_to_go: bool = setting(True, "MPPI's terminal terms follow the route's cost-to-go; false: a "
                                              "lookahead point on the route")
    # A shorter lookahead makes stopping short of a risky band look as good as crossing it.
    lookahead: float = setting(0.0, "with terminal_cost_to_go false: how far along the route MPPI aims; 0: "
                                    "the horizon's reach, v_max * horizon * dt", "m")
    map_timeout: float = setting(0.5, "stop when the newest fused map is older than this", "s")
    odom_timeout: float = setting(0.5, "stop when the newest pose is older than this", "s")
    recovery: RecoverySettings = nested(RecoverySettings)

    def validate(self) -> None:
        if len(self.footprint) not in (2, 3) or min(self.footprint[:2]) <= 0:
            raise ValueError(f"footprint must be [length, width] or [length, width, x_offset], got "
                             f"{list(self.footprint)}")
        if self.footprint_padding < 0.0 or self.lookahead < 0.0:
            raise ValueError(f"footprint_padding and lookahead must not be negative, got "
                             f"{self.footprint_padding}, {self.lookahead}")
        if not 0.0 < self.lethal_cost <= 100.0:
            raise ValueError(f"lethal_cost must be in (0, 100], got {self.lethal_cost}")
        for name in ("goal_tolerance", "replan_period", "map_timeout", "odom_timeout"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")

    def footprint_model(self) -> Footprint:
        """The padded outline MPPI and the route keep clear of lethal cells."""
        length, width, *offset = self.footprint
        return Footprint(length, width, offset[0] if offset else 0.0, self.footprint_padding)


@dataclass
class Decision:
    command: tuple  # (v, w)
    state: State
    reason: str
    plan: np.ndarray | None = None  # (h, 3) the optimal rollout
    route: np.ndarray | None = None  # (n, 2)
    target: tuple | None = None
    recovery: int = 0  # while stalled: the number of the recovery under way for this goal


class NavigationController:
    def __init__(self, settings: ControllerSettings):
        check(settings)
        self.settings = settings
        self.footprint = settings.footprint_model()
        self.optimizer = MPPIOptimizer(settings.mppi, settings.critics)
        self.goal = None
        self.precomputed: dict = {}  # name -> (risk 0..100 NaN unknown, geometry)
        self._route_base = None  # (mu, geometry) of the precomputed layers, fused
        self.costmap: FootprintCostMap | None = None
        self.window = None  # (mu, geometry) of the newest fused map
        self.route = None
        self.route_field = None  # the route critic's distance to the route, once per route
        self.cost_to_go = None
        self._planned_at = -math.inf
        self._route_checked = False  # whether the route has been checked against the newest window
        self._lethal = settings.lethal_cost / 100.0
        self._half_width = self.footprint.width / 2.0 + self.footprint.padding
        self.progress = ProgressChecker(settings.recovery)
        self.driven = DrivenPath()
        self.recovery: Recovery | None = None
        self.recoveries = 0  # recovery sequences begun for the current goal
        self._stalls = 0  # stalls in a row, without getting nearer the goal in between
        self._best_remaining = math.inf  # the least cost-to-go (m) the chair has reached for this goal
        self._remaining_at_stall = math.inf
        self._causes: deque[str] = deque(maxlen=20)  # what the last cycles' tracking saw, for a stall's reason
        self._route_bearings: deque[float] = deque(maxlen=8)  # where each new route leads off, for route flips
        self.safety: tuple[str, str] = ("clear", "")  # the safety monitor's newest state and reason

    # Inputs -------------------------------------------------------------------------------------------
    def set_goal(self, x: float, y: float, yaw: float = 0.0) -> None:
        """A new goal; ValueError (and the old goal kept) for one that is not finite or too far to compute
        with (a goal 1e300 m away made every rollout's terminal cost NaN)."""
        check_coordinates((x, y, yaw), "goal")
        self.goal = (float(x), float(y), float(yaw))
        self._track_afresh()
        self._forget_stalls()
        self.recoveries = 0

    def clear_goal(self) -> None:
        self.goal = None
        self._track_afresh()
        self._forget_stalls()

    def _track_afresh(self) -> None:
        """Plan a new route at the next cycle and start MPPI from rest."""
        self.route = None
        self._planned_at = -math.inf
        self.optimizer.reset()

    def _forget_stalls(self) -> None:
        self.progress.reset()
        self.recovery = None
        self._stalls = 0
        self._best_remaining = self._remaining_at_stall = math.inf
        self._causes.clear()
        self._route_bearings.clear()

    def note_safety(self, state: str, reason: str) -> None:
        """The safety monitor's newest state and reason (``/lrm/safety/state``): a chair it holds is not a
        planner that gave up, and a stall says so."""
        self.safety = (state, reason)

    def set_precomputed(self, name: str, risk: np.ndarray, geometry: GridGeometry) -> None:
        """A latched whole map (slope, static) for the route; risk 0..100, NaN unknown. ValueError (and
        nothing replaced) for an empty map, or when the maps held together would span more cells than a route
        search may take."""
        if geometry.width * geometry.height == 0:
            raise ValueError(f"an empty {name} map ({geometry.width} x {geometry.height} cells)")
        layers = {**self.precomputed, name: (np.asarray(risk, dtype=np.float32), geometry)}
        resolution = self.window[1].resolution if self.window is not None else geometry.resolution
        union = _union_geometry([g for _, g in layers.values()], resolution)
        check_allocation(union.width * union.height, "the route grid of the precomputed maps")
        self.precomputed = layers
        self._route_base = None
        self._planned_at = -math.inf

    def set_fused(self, mu: np.ndarray, geometry: GridGeometry) -> None:
        """The newest fused window (mu 0..1; NaN unknown). ValueError (and the held window kept) for an empty
        one or one whose shape is not its geometry's."""
        mu = np.asarray(mu, dtype=np.float32)
        if mu.shape != geometry.shape:
            raise ValueError(f"fused map of {mu.shape} cells on a grid of {geometry.shape}")
        if mu.size == 0:
            raise ValueError(f"an empty fused map ({geometry.width} x {geometry.height} cells)")
        if self.window is not None and self.window[1] == geometry and np.array_equal(self.window[0], mu,
                                                                                       equal_nan=True):
            return  # the same map again: keep the prepared cost map
        self.window = (mu, geometry)
        self.costmap = FootprintCostMap(mu, geometry, self.footprint, self._lethal)
        self._route_checked = False

    # Route --------------------------------------------------------------------------------------------
    def _base(self):
        if self._route_base is None and self.precomputed:
            # On the fused window's lattice, so that pasting the window is cell for cell.
            geometry = _union_geometry([g for _, g in self.precomputed.values()], self.window[1].resolution)
            names = sorted(self.precomputed)
            stack = np.stack([resample(*self.precomputed[n], geometry) for n in names])
            mu = fuse(stack, self.settings.route.rule, lethal_layers=[n == "static" for n in names])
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
        self.route, self.cost_to_go = plan(mu, geometry, position, self.goal[:2], self._half_width, s.route,
                                           self._lethal, self._settle_radius())
        self._planned_at = now
        self._route_checked = True  # planned over the newest window
        if self.route is not None and len(self.route) > 1:
            point, _ = lookahead_point(self.route, position, self.FLIP_LOOKAHEAD)
            self._route_bearings.append(math.atan2(point[1] - position[1], point[0] - position[0]))
        # The route critic's distance field, once per route on the route's grid.
        self.route_field = None if self.route is None else RouteField(self.route, geometry)

    def _blocked_by_window(self) -> bool:
        """Whether the newest window blocks the route (checked once per new window or route)."""
        if self._route_checked:
            return False
        self._route_checked = True
        return route_blocked(self.route, *self.window, self._half_width, self._lethal)

    # Control ------------------------------------------------------------------------------------------
    def watchdog(self, now: float, odom_at: float | None, map_at: float | None) -> Decision | None:
        """A stop while the pose or the fused map is missing or older than its timeout (node clock, s), else
        None; with no goal the chair holds still anyway."""
        s = self.settings
        if self.goal is None:
            return Decision((0.0, 0.0), State.IDLE, "no goal")
        reason = None
        if odom_at is None or now - odom_at > s.odom_timeout:
            reason = f"no pose for over odom_timeout {s.odom_timeout} s"
        elif map_at is None or now - map_at > s.map_timeout:
            reason = f"no fused map for over map_timeout {s.map_timeout} s"
        if reason is None:
            return None
        # Held by a missing input, not stalled: the progress clock and any recovery start again after it.
        self.progress.reset()
        self.recovery = None
        return Decision((0.0, 0.0), State.PAUSED, reason)

    def step(self, pose, velocity, now: float) -> Decision:
        """What to command at ``pose`` (x, y, yaw) moving at ``velocity`` (v, w), time ``now`` (s): track the
        route with MPPI; after ``stall_timeout`` s without progress, a recovery; after ``max_recoveries``
        stalls in a row without getting nearer the goal, abort."""
        if self.goal is None:
            return Decision((0.0, 0.0), State.IDLE, "no goal")
        if self.costmap is None:
            return Decision((0.0, 0.0), State.PAUSED, "no fused map yet")
        gx, gy, _ = self.goal
        distance = math.hypot(gx - pose[0], gy - pose[1])
        if distance <= self.settings.goal_tolerance:
            self.clear_goal()
            return Decision((0.0, 0.0), State.REACHED, f"goal reached ({distance:.2f} m)")
        if self.recovery is None:
            self.driven.add(pose[0], pose[1])
            decision = self._track(pose, velocity, now)
            if not self.progress.stalled(pose[:2], now):
                return decision
            cause = self._stall_cause(pose)
            self._stalls += 1
            if self._stalls > self.settings.recovery.max_recoveries:
                n = self.settings.recovery.max_recoveries
                reason = (f"stalled ({cause}): {n} recover{'y' if n == 1 else 'ies'} did not get the chair nearer "
                          "the goal")
                self.clear_goal()
                return Decision((0.0, 0.0), State.ABORTED, reason)
            self.recoveries += 1
            self._remaining_at_stall = self._best_remaining
            self.recovery = Recovery(self.settings.recovery, cause, self._stalls, now)
        return self._recover(pose, now)

    def _recover(self, pose, now: float) -> Decision:
        recovery = self.recovery
        _, depth, hits = self.costmap.pose_state(*pose)
        command = recovery.command(pose, now, self.costmap, self.driven, self._route_heading(pose),
                                   self.settings.mppi.dt, depth, hits)
        reason = recovery.reason() + (f" ({'; '.join(recovery.skipped)})" if recovery.skipped else "")
        if recovery.done():
            # Replan from where the recovery left the chair, and track afresh.
            self.recovery = None
            self._track_afresh()
            self.progress.reset()
            self._causes.clear()
            self.driven.truncate_at(pose[0], pose[1])  # the way it came stays there for the next back-up
        return Decision(command, State.STALLED, reason, route=self.route, recovery=recovery.attempt)

    def _route_heading(self, pose):
        """The heading (rad) the route leaves the chair's position in, or None without a route."""
        if self.cost_to_go is not None:
            return float(self.cost_to_go.heading_at(np.array([pose[0]], np.float32),
                                                    np.array([pose[1]], np.float32))[0])
        if self.route is None or len(self.route) < 2:
            return None
        point, _ = lookahead_point(self.route, pose[:2], 1.0)
        return math.atan2(point[1] - pose[1], point[0] - pose[0])

    # What a stall is put down to, by what tracking saw in its last cycles (the most telling first).
    CAUSES = ("no route past lethal cells", "every rollout collides", "an obstacle in the footprint's clearance")
    TRACKING = "tracking"  # a cycle that saw none of the above: the stall is diagnosed from the route itself
    # Driving commanded but the chair not moving: ground it cannot climb (a slope, mud) or something holding
    # it. Said only when most of the last cycles saw it: a chair setting off lags its command for a cycle.
    NOT_MOVING = "the chair does not move as commanded: a slope or ground it cannot climb"
    HELD = "held by the safety monitor"
    COMMANDED_SPEED = 0.04  # m/s asked for ...
    STANDING_SPEED = 0.01  # m/s ... while the chair moves slower than this
    # The route ahead is "high risk" when the fused map reaches this within RISK_AHEAD m along it.
    RISK_AHEAD = 3.0  # m
    HIGH_RISK = 0.5  # mu
    # Where a new route leads off (m along it), and the turn between two routes' that counts as a flip.
    FLIP_LOOKAHEAD = 2.0  # m
    FLIP_ANGLE = math.radians(60.0)

    def _stall_cause(self, pose) -> str:
        """Why tracking has made no progress, from the evidence of the last cycles and the route: blocked,
        colliding or crowded cycles; the chair held by the safety monitor or not moving as commanded; else
        the route itself: high risk ahead, routes switching between ways round, or no headway."""
        recent = list(self._causes)
        held = [c for c in recent if c.startswith(self.HELD)]
        if held and len(held) * 2 >= len(recent):
            return max(set(held), key=held.count)
        if recent and recent.count(self.NOT_MOVING) * 2 >= len(recent):
            return self.NOT_MOVING
        seen = set(recent)
        found = next((c for c in self.CAUSES if c in seen), None)
        if found is not None:
            return found
        peak = self._route_peak_ahead(pose)
        if peak >= self.HIGH_RISK:
            return (f"the route ahead is high risk (mu {peak:.2f} within {self.RISK_AHEAD:g} m): no rollout through "
                    "it scores better than standing")
        flips = self._route_flips()
        if flips >= 2:
            return f"the route switched between ways round {flips} times: no way kept long enough to follow"
        return (f"no headway along the route's cost-to-go in {self.settings.recovery.stall_timeout:g} s on low-risk "
                "ground: MPPI's rollouts found no descent (a local minimum)")

    def _route_peak_ahead(self, pose) -> float:
        """The highest fused mu on the route within RISK_AHEAD m ahead of the chair (0 without one)."""
        if self.route is None or self.window is None:
            return 0.0
        mu, geometry = self.window
        route = np.asarray(self.route, dtype=np.float64)
        nearest = int(np.argmin(np.hypot(route[:, 0] - pose[0], route[:, 1] - pose[1])))
        ahead = route[nearest:]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ahead, axis=0).T))])
        points = ahead[along <= self.RISK_AHEAD]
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

    def _route_flips(self) -> int:
        """How often a new route led off more than FLIP_ANGLE from the one before (homotopy changes)."""
        bearings = list(self._route_bearings)
        turns = [abs(wrap_angle(b - a)) for a, b in zip(bearings, bearings[1:])]
        return sum(1 for t in turns if t > self.FLIP_ANGLE)

    def _note(self, decision: Decision, in_clearance: bool, pose, velocity=(0.0, 0.0)) -> Decision:
        """Keep what this cycle saw (for a stall's reason) and how near the goal the chair has got."""
        state, why = self.safety
        if decision.state is State.BLOCKED:
            cause = self.CAUSES[0] if decision.route is None else self.CAUSES[1]
        elif state != "clear" and abs(velocity[0]) < self.STANDING_SPEED and why:
            cause = f"{self.HELD} ({state}: {why})"
        elif abs(decision.command[0]) >= self.COMMANDED_SPEED and abs(velocity[0]) < self.STANDING_SPEED:
            cause = self.NOT_MOVING
        else:
            cause = self.CAUSES[2] if in_clearance else self.TRACKING
        self._causes.append(cause)
        if self.cost_to_go is not None:
            remaining = float(self.cost_to_go.lookup(np.array([pose[0]], np.float32), np.array([pose[1]], np.float32))[0])
            self._best_remaining = min(self._best_remaining, remaining)
            if self._stalls and remaining < self._remaining_at_stall - 1.0:
                self._stalls = 0  # a metre nearer the goal than before the last stall: it helped
        return decision

    def _track(self, pose, velocity, now: float) -> Decision:
        """One cycle of route tracking: replan when due or blocked, then MPPI."""
        gx, gy, _ = self.goal
        due = now - self._planned_at >= self.settings.replan_period
        if self.route is None or due or self._blocked_by_window():
            self._replan(pose[:2], now)
        if self.route is None:
            # Every way to the goal is blocked by known lethal cells (a person in a doorway, a gap narrower
            # than the chair): wait, and look again at the next replan.
            self.optimizer.reset()
            return self._note(Decision((0.0, 0.0), State.BLOCKED, "no route to the goal past lethal cells: stopped, "
                                       "replanning"), False, pose)
        cost_to_go = None
        if self.settings.terminal_cost_to_go:
            # The terminal terms follow the route's cost-to-go to the goal itself.
            target = (gx, gy)
            cost_to_go = self.cost_to_go
        else:
            s = self.settings.mppi
            lookahead = self.settings.lookahead or s.v_max * s.horizon * s.dt
            point, nearest = lookahead_point(self.route, pose[:2], lookahead)
            remaining = float(np.hypot(*np.diff(self.route[nearest:], axis=0).T).sum())
            target = (gx, gy) if remaining <= lookahead else (float(point[0]), float(point[1]))
        result = self.optimizer.optimize(pose, velocity, self.costmap, target, self.route_field, cost_to_go,
                                         (gx, gy, self.settings.goal_tolerance))
        if result.blocked:
            return self._note(Decision((0.0, 0.0), State.BLOCKED, "every rollout collides or leaves the map: "
                                       "stopping", route=self.route, target=target), result.in_clearance, pose)
        return self._note(Decision(result.command, State.ACTIVE, "tracking the route", result.plan, self.route,
                                   target), result.in_clearance, pose, velocity)


def _union_geometry(geometries, resolution: float) -> GridGeometry:
    """The axis-aligned grid at ``resolution``, its origin on that lattice, that covers every geometry."""
    xs, ys = [], []
    for g in geometries:
        corners = np.array([[0, 0], [g.width, 0], [0, g.height], [g.width, g.height]]) * g.resolution
        c, s = math.cos(g.origin_yaw), math.sin(g.origin_yaw)
        xs += list(g.origin_x + c * corners[:, 0] - s * corners[:, 1])
        ys += list(g.origin_y + s * corners[:, 0] + c * corners[:, 1])
    x0, y0 = math.floor(min(xs) / resolution) * resolution, math.floor(min(ys) / resolution) * resolution
    return GridGeometry.covering(x0, y0, max(xs), max(ys), resolution)
