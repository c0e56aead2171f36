"""MPPI critics: each scores every rollout at once (``score(data) -> (k,)``), as Nav2's critics do, and
plugs in by name: the controller's ``critics`` parameter lists which run, each reads its own settings
(``<name>.weight``, ``<name>.power``, ``<name>.enabled``).

The paper's rollout cost is J_k = sum_t mu(x_t, y_t) + w_terminal * |p_H - p_goal| + w_heading *
wrap(bearing - theta_H)^2: the ``risk`` (read over the chair's footprint), ``terminal`` and ``heading``
critics; ``route`` is ours. A critic's term is (weight * term) ** power. Which rollouts collide is decided
before the critics (``CriticData.collision``); critics only add costs.

Beyond the paper, a rollout ends where it reaches the goal (within the goal tolerance): the mission is
done there, so no risk is summed after that step and its terminal terms are nil. Without this, a goal
beside a risky patch is a trap: a rollout that arrives and stands there for the rest of the horizon pays
the patch at every step, one that stops short pays nothing, and MPPI settles short of the goal for good.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lrm_nav.core.geometry import wrap_angle
from lrm_nav.core.mppi.costmap import IN_CLEARANCE, FootprintCostMap
from lrm_nav.core.mppi.zones import zone_excess
from lrm_nav.core.q500m import ZoneLimits
from lrm_nav.core.settings import nested, setting


@dataclass
class CriticData:
    """What the critics share in one cycle (Nav2's CriticData): the batch, its footprint lookups and which
    rollouts collide (both filled before any critic runs), the goal, and what the route planner gave."""

    rollout: object  # models.Rollout: x, y, yaw, cos, sin, each (h, k), time-major
    costmap: FootprintCostMap
    target: tuple  # (x, y): what the terminal terms aim at (a point on the route, or the goal)
    footprint: np.ndarray  # (h, k) the cost map's lookup over each pose's footprint circles
    collision: np.ndarray  # (k,) whether each rollout collides
    start_depth: float = -1.0  # how deep the chair's pose now reaches into a clearance (m); < 0: clear
    route: object | None = None  # route.RouteField: distance to the global route
    # The route planner's cost-to-go (then ``target`` is the goal): the terminal terms read it.
    cost_to_go: object | None = None
    # (h, k): whether each rollout has reached the goal at or before each step (None: no goal given).
    arrived: np.ndarray | None = None
    zones: object | None = None  # zones.ZoneField: the chair's clearance on this map (None: not known)
    start: tuple = (0.0, 0.0)  # (x, y) the rollouts start from
    yaw_rate: np.ndarray | None = None  # (h, k) the sampled yaw rates (rad/s), for the twirling critic
    start_yaw: float = 0.0  # the chair's heading the rollouts start from (rad)
    _near_goal: tuple | None = None

    def running(self) -> np.ndarray | float:
        """(h, k) 1 where a step counts (up to and including the one that reaches the goal), else 0."""
        if self.arrived is None:
            return np.float32(1.0)
        before = np.zeros_like(self.arrived)
        before[1:] = self.arrived[:-1]
        return (~before).astype(np.float32)

    def running_mask(self) -> np.ndarray:
        """``running()`` as a full (h, k) float32 array."""
        return np.ascontiguousarray(np.broadcast_to(self.running(), self.x.shape), dtype=np.float32)

    def ended(self) -> np.ndarray | float:
        """(k,) 0 for rollouts that reached the goal, else 1: their terminal terms are nil."""
        if self.arrived is None:
            return np.float32(1.0)
        return (~self.arrived[-1]).astype(np.float32)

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
        """(cost-to-go at p_H, weight of the straight-to-goal terms: 1 at the goal, 0 beyond the near-goal
        distance); read once per cycle for the terminal critics that share it."""
        if self._near_goal is None:
            value = self.cost_to_go.lookup(self.x[-1], self.y[-1])
            near = np.float32(near_goal_distance(self.cost_to_go.geometry.resolution))
            weight = np.clip(np.float32(2.0) - value * (np.float32(2.0) / near), 0.0, 1.0).astype(np.float32)
            self._near_goal = (value, weight)
        return self._near_goal


# Within this cost-to-go (m) of the goal, the terminal terms blend into the paper's straight distance and
# bearing to the goal point itself; never less than three of the field's cells, which are coarse there.
NEAR_GOAL = 1.0


def near_goal_distance(resolution: float) -> float:
    return max(NEAR_GOAL, 3.0 * resolution)


@dataclass(frozen=True)
class _Critic:
    """What every critic reads: whether it runs and the power of its term, as Nav2's critics."""

    enabled: bool = setting(True, "whether the critic adds its term")
    power: int = setting(1, "its cost is (weight * term) ** power")

    def validate(self) -> None:
        if getattr(self, "weight", 0.0) < 0.0 or self.power < 1:
            raise ValueError(f"a critic's weight must not be negative and its power at least 1, got "
                             f"{getattr(self, 'weight', None)}, {self.power}")


@dataclass(frozen=True)
class RiskCriticSettings(_Critic):
    weight: float = setting(1.0, "w_risk: weight of sum_t mu over the footprint (1 in the paper)")


@dataclass(frozen=True)
class TerminalCriticSettings(_Critic):
    weight: float = setting(12.0, "w_terminal (lambda_term): weight of the distance to the goal at the horizon's end")


@dataclass(frozen=True)
class HeadingCriticSettings(_Critic):
    weight: float = setting(0.5, "w_heading (lambda_hdg): weight of the squared heading error at the horizon's end")
    near: float = setting(0.3, "no heading term once the horizon ends this close to the target", "m")


@dataclass(frozen=True)
class RouteCriticSettings(_Critic):
    weight: float = setting(2.0, "beyond the paper: weight of the mean distance from the global route", "1/m")


@dataclass(frozen=True)
class ZoneCriticSettings(_Critic):
    weight: float = setting(10.0, "beyond the paper: weight of the speed above what the safety monitor's zones "
                                  "allow, summed over a rollout's steps", "s/m")


@dataclass(frozen=True)
class TwirlingCriticSettings(_Critic):
    weight: float = setting(8.0, "beyond the paper: weight of the mean |yaw rate| over a rollout (Nav2's "
                                 "TwirlingCritic): where nothing else tells rollouts apart, the chair does not "
                                 "spin in place", "s/rad")


class Critic:
    """A critic scores every rollout of ``data`` at once; ``score`` applies its weight and power."""

    def __init__(self, settings):
        self.settings = settings

    def term(self, data: CriticData) -> np.ndarray:
        raise NotImplementedError

    def score(self, data: CriticData) -> np.ndarray:
        s = self.settings
        if not s.enabled:
            return np.zeros(data.x.shape[1], dtype=np.float32)
        cost = np.float32(s.weight) * self.term(data)
        return cost if s.power == 1 else cost ** s.power


class RiskCritic(Critic):
    """sum_t mu over the footprint (up to the step that reaches the goal)."""

    def term(self, data: CriticData) -> np.ndarray:
        return (np.minimum(data.footprint, np.float32(1.0)) * data.running()).sum(axis=0)


# Cost per metre of clearance intrusion per step, for a chair already inside a clearance (the map changed
# under it), so that it pays to get out.
INTRUSION_COST = np.float32(200.0)


def clearance_escape(data: CriticData) -> np.ndarray:
    """The way out of a clearance: a safety step the optimizer adds after the critics, whatever the
    ``critics`` list and their weights say (dropping ``risk`` must not drop it). Zero when the chair's
    pose is clear."""
    if data.start_depth < 0.0:
        return np.zeros(data.x.shape[1], dtype=np.float32)
    return INTRUSION_COST * np.maximum(data.footprint - IN_CLEARANCE, 0.0).sum(axis=0)


class TerminalDistanceCritic(Critic):
    """|p_H - target|: progress towards the target at the end of the horizon. With the route's cost-to-go
    (beyond the paper; the target is then the goal), the distance is the cost-to-go from p_H: on open
    ground the same distance to the goal, but measured round walls and through doors, so no rollout gains
    by heading for the goal through a tent wall; the last metre is the straight distance."""

    def term(self, data: CriticData) -> np.ndarray:
        direct = np.hypot(data.x[-1] - np.float32(data.target[0]), data.y[-1] - np.float32(data.target[1]))
        if data.cost_to_go is None:
            return direct * data.ended()
        value, near = data.near_goal()
        return (near * direct + (np.float32(1.0) - near) * value) * data.ended()


class HeadingCritic(Critic):
    """wrap(bearing from p_H to the target - theta_H)^2; nothing once p_H is at the target. With the
    cost-to-go, the bearing is the direction of travel along the cheapest way at p_H (the bearing to the
    goal in the last metre)."""

    def term(self, data: CriticData) -> np.ndarray:
        dx = np.float32(data.target[0]) - data.x[-1]
        dy = np.float32(data.target[1]) - data.y[-1]
        error = wrap_angle(np.arctan2(dy, dx) - data.yaw[-1])
        to_target = np.where(np.hypot(dx, dy) > self.settings.near, error * error, np.float32(0.0))
        if data.cost_to_go is None:
            return to_target * data.ended()
        _, near = data.near_goal()
        along = wrap_angle(data.cost_to_go.heading_at(data.x[-1], data.y[-1]) - data.yaw[-1])
        return (near * to_target + (np.float32(1.0) - near) * along * along) * data.ended()


class RouteCritic(Critic):
    """mean_t distance from the route (beyond the paper): keeps rollouts on the global route, so the chair
    goes straight out of a door before it turns, rather than cutting the corner into the jamb."""

    def term(self, data: CriticData) -> np.ndarray:
        if data.route is None:
            return np.zeros(data.x.shape[1], dtype=np.float32)
        return data.route.lookup(data.x, data.y).mean(axis=0)


class ZoneCritic(Critic):
    """sum_t of the speed above what the safety monitor's zones allow at each pose (beyond the paper: the
    planner keeps out of the monitor's way; core.mppi.zones). Nothing where the map's clearance is not
    known. ``configure`` gives it the monitor's ZoneLimits and the rollouts' deceleration and step."""

    def __init__(self, settings: ZoneCriticSettings):
        super().__init__(settings)
        self.limits, self.decel, self.dt = ZoneLimits(), 0.5, 0.1

    def configure(self, limits: ZoneLimits, decel: float, dt: float) -> None:
        self.limits, self.decel, self.dt = limits, float(decel), float(dt)

    def term(self, data: CriticData) -> np.ndarray:
        if data.zones is None:
            return np.zeros(data.x.shape[1], dtype=np.float32)
        return zone_excess(data.rollout, data.start, data.zones, self.limits, self.decel, self.dt,
                           data.running_mask())


class TwirlingCritic(Critic):
    """The mean |yaw rate| over the horizon (Nav2's TwirlingCritic, beyond the paper), counted up to the step
    a rollout arrives and not at all for one that arrives (a turn that gets the chair to its goal is what the
    goal asks for), in full while the chair faces within a quarter turn of the way it is to go, less beyond,
    and nothing facing straight away from it (a goal behind the chair is reached by turning round, as soon
    as without the critic) nor in the last metre. Beside a person who kept crossing its way, every rollout
    that went on cost about the same, and the softmax mean drifted into turning after the gap the person
    left: the chair spun on the spot, once 454 degrees one way, where standing still facing the route was as
    safe. Not in the default ``critics`` (CriticsSettings says why)."""

    def term(self, data: CriticData) -> np.ndarray:
        if data.yaw_rate is None:
            return np.zeros(data.x.shape[1], dtype=np.float32)
        turning = (np.abs(data.yaw_rate) * data.running()).sum(axis=0) / np.float32(data.yaw_rate.shape[0])
        x0, y0 = (np.float32(c) for c in data.start)
        yaw0 = np.float32(data.start_yaw)
        if data.cost_to_go is None:
            wanted, near = np.arctan2(np.float32(data.target[1]) - y0, np.float32(data.target[0]) - x0), 0.0
        else:
            wanted = data.cost_to_go.heading_at(np.array([x0]), np.array([y0]))[0]
            near = data.near_goal()[1]
        facing = min(1.0 + float(np.cos(wrap_angle(wanted - yaw0))), 1.0)
        return turning * np.float32(facing) * (np.float32(1.0) - near) * data.ended()


# The critics by name: the ``critics`` parameter picks from these, in order.
CRITICS = {"risk": RiskCritic, "terminal": TerminalDistanceCritic, "heading": HeadingCritic, "route": RouteCritic,
           "zones": ZoneCritic, "twirling": TwirlingCritic}


@dataclass(frozen=True)
class CriticsSettings:
    """Which critics score the rollouts, and each one's own settings (``<name>.weight`` ...)."""

    # Twirling is there to be asked for, not on: in the paired study (Noisy-OR, 75 trials, weight 8) it
    # reached 71 where the same trials without it reached 74 (a chair slower to turn stalls by edges and
    # people), though it stopped the spinning beside a person who kept crossing the chair's way.
    critics: tuple[str, ...] = setting(tuple(n for n in CRITICS if n != "twirling"),
                                       "the critics that score rollouts, by name: " + ", ".join(CRITICS))
    risk: RiskCriticSettings = nested(RiskCriticSettings, "risk.")
    terminal: TerminalCriticSettings = nested(TerminalCriticSettings, "terminal.")
    heading: HeadingCriticSettings = nested(HeadingCriticSettings, "heading.")
    route: RouteCriticSettings = nested(RouteCriticSettings, "route.")
    zones: ZoneCriticSettings = nested(ZoneCriticSettings, "zones.")
    twirling: TwirlingCriticSettings = nested(TwirlingCriticSettings, "twirling.")

    def validate(self) -> None:
        unknown = [n for n in self.critics if n not in CRITICS]
        if unknown:
            raise ValueError(f"critics names unknown critics {unknown}; known: {', '.join(CRITICS)}")

    def build(self) -> list[Critic]:
        """The listed critics, each with its settings, in order."""
        return [CRITICS[name](getattr(self, name)) for name in self.critics]
