"""The controller's stall bookkeeping for one goal: whether the chair has stopped making progress, how
near the goal it has got, how many stalls in a row came without getting nearer, and why it stalled, from
what the last tracking cycles saw (Nav2's progress checker plus a diagnosis)."""

from __future__ import annotations

import math
from collections import deque

from lrm_nav.core.geometry import wrap_angle
from lrm_nav.core.mppi.recovery import ProgressChecker, RecoverySettings


class StallMonitor:
    """Fed one note per tracking cycle (``note``) and the lead-off bearing of each new route
    (``route_planned``); ``stalled`` says when no progress was made for ``stall_timeout``, ``cause`` why."""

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
    # The turn between two routes' lead-offs that counts as a flip (a change of the way round).
    FLIP_ANGLE = math.radians(60.0)

    def __init__(self, settings: RecoverySettings):
        self.settings = settings
        self.progress = ProgressChecker(settings)
        self.stalls = 0  # stalls in a row, without getting nearer the goal in between
        self.best_remaining = math.inf  # the least cost-to-go (m) the chair has reached for this goal
        self.remaining_at_stall = math.inf
        self.causes: deque[str] = deque(maxlen=20)  # what the last cycles' tracking saw, for a stall's reason
        self.route_bearings: deque[float] = deque(maxlen=8)  # where each new route leads off, for route flips
        self.safety: tuple[str, str] = ("clear", "")  # the safety monitor's newest state and reason

    def forget(self) -> None:
        """A new goal (or none): nothing of the last one counts."""
        self.progress.reset()
        self.stalls = 0
        self.best_remaining = self.remaining_at_stall = math.inf
        self.causes.clear()
        self.route_bearings.clear()

    def stalled(self, position, now: float) -> bool:
        return self.progress.stalled(position, now)

    def begin_stall(self) -> int:
        """A stall begins a recovery: returns how many stalls in a row this makes."""
        self.stalls += 1
        self.remaining_at_stall = self.best_remaining
        return self.stalls

    def recovered(self) -> None:
        """A recovery ended: the progress clock and the cycles' evidence start again."""
        self.progress.reset()
        self.causes.clear()

    def route_planned(self, bearing: float) -> None:
        self.route_bearings.append(bearing)

    def note(self, cause: str, remaining: float | None) -> None:
        """What this cycle saw, and the route's cost-to-go (m) from where the chair is (None: no route)."""
        self.causes.append(cause)
        if remaining is not None:
            self.best_remaining = min(self.best_remaining, remaining)
            if self.stalls and remaining < self.remaining_at_stall - 1.0:
                self.stalls = 0  # a metre nearer the goal than before the last stall: it helped

    def cycle_cause(self, blocked: bool, no_route: bool, in_clearance: bool, command, velocity) -> str:
        """The evidence of one cycle: blocked (no route, or every rollout colliding), held by the safety
        monitor while standing, driving commanded but not moving, crowded, or plain tracking."""
        state, why = self.safety
        if blocked:
            return self.CAUSES[0] if no_route else self.CAUSES[1]
        if state != "clear" and abs(velocity[0]) < self.STANDING_SPEED and why:
            return f"{self.HELD} ({state}: {why})"
        if abs(command[0]) >= self.COMMANDED_SPEED and abs(velocity[0]) < self.STANDING_SPEED:
            return self.NOT_MOVING
        return self.CAUSES[2] if in_clearance else self.TRACKING

    def cause(self, peak_ahead) -> str:
        """Why tracking has made no progress, from the evidence of the last cycles, else from the route:
        ``peak_ahead()`` the highest fused mu on it within RISK_AHEAD m, then route flips, then no headway."""
        recent = list(self.causes)
        held = [c for c in recent if c.startswith(self.HELD)]
        if held and len(held) * 2 >= len(recent):
            return max(set(held), key=held.count)
        if recent and recent.count(self.NOT_MOVING) * 2 >= len(recent):
            return self.NOT_MOVING
        seen = set(recent)
        found = next((c for c in self.CAUSES if c in seen), None)
        if found is not None:
            return found
        peak = peak_ahead()
        if peak >= self.HIGH_RISK:
            return (f"the route ahead is high risk (mu {peak:.2f} within {self.RISK_AHEAD:g} m): no rollout through "
                    "it scores better than standing")
        flips = self.flips()
        if flips >= 2:
            return f"the route switched between ways round {flips} times: no way kept long enough to follow"
        return (f"no headway along the route's cost-to-go in {self.settings.stall_timeout:g} s on low-risk "
                "ground: MPPI's rollouts found no descent (a local minimum)")

    def flips(self) -> int:
        """How often a new route led off more than FLIP_ANGLE from the one before (homotopy changes)."""
        bearings = list(self.route_bearings)
        turns = [abs(wrap_angle(b - a)) for a, b in zip(bearings, bearings[1:])]
        return sum(1 for t in turns if t > self.FLIP_ANGLE)
