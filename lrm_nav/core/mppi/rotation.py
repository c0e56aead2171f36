"""Turning on the spot to the route before MPPI drives (beyond the paper; Nav2's RotationShimController).

MPPI samples yaw rates with sigma_w 0.1 rad/s around its warm start, so a chair that stands facing far off
its route (a patient picked up facing a tent wall, a stop next to a risk patch) finds no rollout within
the 4 s horizon that both turns round and gains ground, and stays where it is. A mid-wheel-drive chair
can turn on the spot: while it is (nearly) standing and the route leaves more than ``start_angle`` off its
heading, it turns towards the route until it is within ``stop_angle``, then MPPI takes over. The turn is
only made when the chair's footprint stays clear of every lethal cell over the whole sweep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.mppi.critics import BLOCKED, FootprintCostMap, wrap_angle
from lrm_nav.core.mppi.route import lookahead_point

# The sweep is checked every this many radians (the footprint's far corner moves under 5 cm per step).
SWEEP_STEP = 0.07


@dataclass
class RotationSettings:
    enabled: bool = True
    start_angle: float = 1.0  # rad: turn on the spot when the route leaves further off the heading than this
    stop_angle: float = 0.3  # rad: and hand over to MPPI once within this
    yaw_rate: float = 0.5  # rad/s
    max_speed: float = 0.1  # m/s: only from (nearly) standing: a moving chair is MPPI's to steer
    lookahead: float = 1.0  # m along the route: the point to face
    goal_distance: float = 1.0  # m: not this close to the goal (the last metre is MPPI's approach)

    def validate(self) -> None:
        if not 0.0 < self.stop_angle < self.start_angle <= math.pi:
            raise ValueError("rotation angles need 0 < stop_angle < start_angle <= pi, got "
                             f"{self.stop_angle}, {self.start_angle}")
        for name in ("yaw_rate", "lookahead"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"rotation {name} must be positive, got {getattr(self, name)}")


class RotationShim:
    def __init__(self, settings: RotationSettings):
        settings.validate()
        self.settings = settings
        self.turning = False

    def reset(self) -> None:
        self.turning = False

    def yaw_rate(self, pose, velocity, route: np.ndarray, costmap: FootprintCostMap, goal) -> float | None:
        """The yaw rate to turn on the spot with now, or None to let MPPI drive."""
        s = self.settings
        if (not s.enabled or route is None or len(route) < 2 or abs(velocity[0]) > s.max_speed
                or math.hypot(goal[0] - pose[0], goal[1] - pose[1]) <= s.goal_distance):
            self.turning = False
            return None
        point, _ = lookahead_point(route, pose[:2], s.lookahead)
        if math.hypot(point[0] - pose[0], point[1] - pose[1]) < 0.3:  # at the route's end: nothing to face
            self.turning = False
            return None
        error = float(wrap_angle(math.atan2(point[1] - pose[1], point[0] - pose[0]) - pose[2]))
        if abs(error) <= (s.stop_angle if self.turning else s.start_angle):
            self.turning = False
            return None
        # The short way round if its sweep is clear, else the long way; neither: MPPI decides.
        for turn in (error, error - math.copysign(2.0 * math.pi, error)):
            if self._sweep_clear(pose, turn, costmap):
                self.turning = True
                return math.copysign(s.yaw_rate, turn)
        self.turning = False
        return None

    def _sweep_clear(self, pose, turn: float, costmap: FootprintCostMap) -> bool:
        """Whether the footprint stays clear of lethal cells (and on the known map) from the heading now
        through ``turn`` rad, the pose now included."""
        steps = max(1, math.ceil(abs(turn) / SWEEP_STEP))
        yaw = (pose[2] + np.linspace(0.0, turn, steps + 1)).astype(np.float32)[None, :]
        x = np.full(yaw.shape, pose[0], np.float32)
        y = np.full(yaw.shape, pose[1], np.float32)
        return bool((costmap.footprint_values(x, y, yaw) < BLOCKED).all())
