"""The risk-aware navigation controller: goal bookkeeping and the control cycle, without ROS; the global
route (``global_route``), the stall monitor (``stall``), the optimizer and the recoveries in their own places.

``mppi_controller`` (the node) and the Monte-Carlo runner both drive this class: feed it the latched
precomputed layers, each new fused window and the pose; ``step`` says what to command and why.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.bounds import check_coordinates
from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.mppi.costmap import FootprintCostMap
from lrm_nav.core.mppi.critics import CriticsSettings
from lrm_nav.core.mppi.global_route import GlobalRoute
from lrm_nav.core.mppi.optimizer import MPPIOptimizer, MPPISettings
from lrm_nav.core.mppi.recovery import DrivenPath, Recovery, RecoverySettings
from lrm_nav.core.mppi.route import RouteSettings, lookahead_point
from lrm_nav.core.mppi.stall import StallMonitor
from lrm_nav.core.mppi.zones import ZoneField, govern
from lrm_nav.core.q500m import Q500M_OUTLINE, Footprint, ZoneLimits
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
    # The pose comes from a localiser with an uncertainty: a chair that stops where it believes it is
    # 0.29 m from the goal, 0.1 m off, has not reached it. Down to half the tolerance, it drives on until
    # its belief is this many sigmas inside the tolerance.
    goal_confidence: float = setting(2.0, "the goal counts as reached only this many position sigmas (of the "
                                          "pose's covariance) inside goal_tolerance, down to half of it", "sigma")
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
    # The safety monitor's zones (config/q500m_envelope.yaml, the values the monitor reads too): the zones
    # critic plans within them and the governor holds the command sent to them (core.mppi.zones).
    zones: ZoneLimits = nested(ZoneLimits)
    zone_governor: bool = setting(True, "hold the command sent to the safety monitor's zones on the fused map "
                                        "(its slowdown band and speed, a braking curve before it, its "
                                        "time-to-collision rule), so the monitor need not act")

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
        if not self.goal_confidence >= 0.0:
            raise ValueError(f"goal_confidence must not be negative, got {self.goal_confidence}")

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
    recovery: int = 0  # while stalled: which recovery of this goal is under way (1, 2, ...; never reset)


class NavigationController:
    """Goal bookkeeping and one control cycle: the global route (``GlobalRoute``) leads, MPPI tracks it,
    the stall monitor (``StallMonitor``) watches progress, and a recovery runs when it stalls."""

    def __init__(self, settings: ControllerSettings):
        check(settings)
        self.settings = settings
        self.footprint = settings.footprint_model()
        self.optimizer = MPPIOptimizer(settings.mppi, settings.critics)
        for critic in self.optimizer.critics:
            if hasattr(critic, "configure"):  # the zones critic reads the monitor's zones
                critic.configure(settings.zones, settings.mppi.accel, settings.mppi.dt)
        self.zone_field: ZoneField | None = None
        self.goal = None
        self.costmap: FootprintCostMap | None = None
        self.window = None  # (mu, geometry) of the newest fused map
        self._lethal = settings.lethal_cost / 100.0
        self.routes = GlobalRoute(settings.route, settings.replan_period,
                                  self.footprint.width / 2.0 + self.footprint.padding, self._lethal)
        self.stall = StallMonitor(settings.recovery)
        self.driven = DrivenPath()
        self.recovery: Recovery | None = None
        self.recoveries = 0  # recovery sequences begun for the current goal
        self.pose_sigma = 0.0  # 1 sigma of the pose's position (m), from its covariance

    @property
    def route(self):
        return self.routes.route

    @property
    def precomputed(self) -> dict:
        return self.routes.precomputed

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
        self.routes.forget()
        self.optimizer.reset()

    def _forget_stalls(self) -> None:
        self.stall.forget()
        self.recovery = None

    def note_safety(self, state: str, reason: str) -> None:
        """The safety monitor's newest state and reason (``/lrm/safety/state``): a chair it holds is not a
        planner that gave up, and a stall says so."""
        self.stall.safety = (state, reason)

    def set_precomputed(self, name: str, risk: np.ndarray, geometry: GridGeometry) -> None:
        """A latched whole map (slope, static) for the route; risk 0..100, NaN unknown. ValueError (and
        nothing replaced) for an empty map, or when the maps held together would span more cells than a route
        search may take."""
        self.routes.set_precomputed(name, risk, geometry, self.window[1].resolution if self.window else None)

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
        self.zone_field = ZoneField(self.costmap)
        self.routes.window_changed()

    def _settle_radius(self) -> float:
        """How far (m) from the chair the cost-to-go must be exact: as far as a rollout can end before the
        next plan (the horizon's reach plus a replan period at top speed), a metre to spare. Beyond it the
        search from the goal stops: near the goal it settles a small part of the site."""
        m = self.settings.mppi
        return m.v_max * (m.horizon * m.dt + self.settings.replan_period) + 1.0

    def set_pose_sigma(self, sigma: float) -> None:
        """The position uncertainty (1 sigma, m) of the pose ``step`` is given: the goal must be reached with
        that much to spare (``goal_confidence``)."""
        self.pose_sigma = float(sigma) if math.isfinite(sigma) and sigma >= 0.0 else math.inf

    def reach_tolerance(self) -> float:
        """How near the goal the pose must be to count as reached: goal_tolerance less goal_confidence
        sigmas of the pose, and never less than half of goal_tolerance."""
        s = self.settings
        return max(0.5 * s.goal_tolerance, s.goal_tolerance - s.goal_confidence * self.pose_sigma)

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
        self.stall.progress.reset()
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
        if distance <= self.reach_tolerance():
            self.clear_goal()
            return Decision((0.0, 0.0), State.REACHED, f"goal reached ({distance:.2f} m)")
        if self.recovery is None:
            self.driven.add(pose[0], pose[1])
            decision = self._track(pose, velocity, now)
            if not self.stall.stalled(pose[:2], now):
                return decision
            cause = self._stall_cause(pose)
            stalls = self.stall.begin_stall()
            if stalls > self.settings.recovery.max_recoveries:
                n = self.settings.recovery.max_recoveries
                reason = (f"stalled ({cause}): {n} recover{'y' if n == 1 else 'ies'} did not get the chair nearer "
                          "the goal")
                self.clear_goal()
                return Decision((0.0, 0.0), State.ABORTED, reason)
            self.recoveries += 1
            self.recovery = Recovery(self.settings.recovery, cause, stalls, now)
        return self._recover(pose, now)

    def _stall_cause(self, pose) -> str:
        return self.stall.cause(lambda: self.routes.peak_ahead(pose, self.window, self.stall.RISK_AHEAD))

    def _recover(self, pose, now: float) -> Decision:
        recovery = self.recovery
        _, depth, hits = self.costmap.pose_state(*pose)
        command = recovery.command(pose, now, self.costmap, self.driven, self.routes.heading(pose),
                                   self.settings.mppi.dt, depth, hits)
        reason = recovery.reason() + (f" ({'; '.join(recovery.skipped)})" if recovery.skipped else "")
        if recovery.done():
            # Replan from where the recovery left the chair, and track afresh.
            self.recovery = None
            self._track_afresh()
            self.stall.recovered()
            self.driven.truncate_at(pose[0], pose[1])  # the way it came stays there for the next back-up
        return Decision(command, State.STALLED, reason, route=self.route, recovery=self.recoveries)

    def _note(self, decision: Decision, in_clearance: bool, pose, velocity=(0.0, 0.0)) -> Decision:
        """Keep what this cycle saw (for a stall's reason) and how near the goal the chair has got."""
        cause = self.stall.cycle_cause(decision.state is State.BLOCKED, decision.route is None, in_clearance,
                                       decision.command, velocity)
        self.stall.note(cause, self.routes.remaining(pose))
        return decision

    def _track(self, pose, velocity, now: float) -> Decision:
        """One cycle of route tracking: replan when due or blocked, then MPPI."""
        gx, gy, _ = self.goal
        if self.routes.due(now, self.window):
            bearing = self.routes.plan(self.window, pose[:2], self.goal[:2], now, self._settle_radius())
            if bearing is not None:
                self.stall.route_planned(bearing)
        route = self.routes.route
        if route is None:
            # Every way to the goal is blocked by known lethal cells (a person in a doorway, a gap narrower
            # than the chair): wait, and look again at the next replan.
            self.optimizer.reset()
            return self._note(Decision((0.0, 0.0), State.BLOCKED, "no route to the goal past lethal cells: stopped, "
                                       "replanning"), False, pose)
        cost_to_go = None
        if self.settings.terminal_cost_to_go:
            # The terminal terms follow the route's cost-to-go to the goal itself.
            target = (gx, gy)
            cost_to_go = self.routes.cost_to_go
        else:
            s = self.settings.mppi
            lookahead = self.settings.lookahead or s.v_max * s.horizon * s.dt
            point, nearest = lookahead_point(route, pose[:2], lookahead)
            remaining = float(np.hypot(*np.diff(route[nearest:], axis=0).T).sum())
            target = (gx, gy) if remaining <= lookahead else (float(point[0]), float(point[1]))
        # Rollouts count as arrived where the chair would count as there (reach_tolerance, the pose's sigma
        # taken off): arrived at goal_tolerance, their terms went nil 0.3 m out, so nothing drew the chair
        # nearer, and it stood 0.24-0.30 m off a goal it needed 0.15-0.2 m of, until the mission's time ran out.
        result = self.optimizer.optimize(pose, velocity, self.costmap, target, self.routes.field, cost_to_go,
                                         (gx, gy, self.reach_tolerance()), self.zone_field)
        if result.blocked:
            return self._note(Decision((0.0, 0.0), State.BLOCKED, "every rollout collides or leaves the map: "
                                       "stopping", route=route, target=target), result.in_clearance, pose)
        command, reason = result.command, "tracking the route"
        if self.settings.zone_governor:
            s = self.settings
            v, w, why = govern(command, pose, self.zone_field, s.zones, s.mppi.accel, s.mppi.v_max)
            if why:
                command, reason = (v, w), f"tracking the route ({why})"
        return self._note(Decision(command, State.ACTIVE, reason, result.plan, route, target), result.in_clearance,
                          pose, velocity)
