"""The people of the field hospital: each walks a closed route of waypoints between the tents, and the
crowd gives way to the chair as people in a field hospital do."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

PERSON_RADIUS = 0.25
PERSON_HEIGHT = 1.75


@dataclass
class Person:
    """Walks a closed route of waypoints at a constant speed; position(t) is exact and repeatable."""

    waypoints: np.ndarray  # (n, 2), closed (last joins first)
    speed: float
    phase: float  # m along the route at t = 0

    def __post_init__(self):
        pts = np.vstack([self.waypoints, self.waypoints[:1]]).astype(float)
        seg = np.hypot(*np.diff(pts, axis=0).T)
        # Plain floats: position() runs for every person at every physics step.
        self._pts = pts.tolist()
        self._seg = seg.tolist()
        self._ends = np.cumsum(seg).tolist()

    def position(self, t: float) -> tuple:
        total = self._ends[-1] if self._ends else 0.0
        if total <= 0.0:  # a person standing still
            return self._pts[0][0], self._pts[0][1]
        s = (self.phase + self.speed * t) % total
        i = min(bisect.bisect_right(self._ends, s), len(self._seg) - 1)
        a = (s - (self._ends[i] - self._seg[i])) / self._seg[i] if self._seg[i] > 0 else 0.0
        (x0, y0), (x1, y1) = self._pts[i], self._pts[i + 1]
        return x0 + a * (x1 - x0), y0 + a * (y1 - y0)


class Crowd:
    """The world's people on their routes, giving way to the chair as people in a field hospital do.

    A person whose way the chair is in (its centre within ``yield_distance`` m ahead) waits, for at most
    ``max_wait`` s; then they step ``sidestep`` m aside (away from the chair, at walking pace) and walk
    on past it, and step back once the chair is well behind. Each person keeps their own clock, which
    stops while they wait. Nobody walks on within ``keep_clear`` m of the chair's drive axle (the chair
    reaches 0.8 m ahead of it; ``touch``: a person there would touch it): they step aside or stand
    instead. A chair that drives into a person is still a contact."""

    def __init__(self, people: list, yield_distance: float = 1.5, max_wait: float = 4.0, sidestep: float = 1.2,
                 step_speed: float = 0.8, clear_distance: float = 3.0, keep_clear: float = 1.1,
                 touch: float = 0.9):
        self.people = list(people)
        self.keep_clear, self.touch = keep_clear, touch
        self.yield_distance, self.max_wait, self.sidestep = yield_distance, max_wait, sidestep
        self.step_speed, self.clear_distance = step_speed, clear_distance
        n = len(self.people)
        self.clock = [0.0] * n  # s along each person's own route
        self.waited = [0.0] * n
        self.side = [0.0] * n  # -1, 0 or +1: which way the person has stepped
        self.offset = [0.0] * n  # m to the left of their route
        self._positions = None

    def _frame(self, i: int, clock: float):
        """(x, y on the route, unit heading (hx, hy)) of person ``i`` at ``clock``; left is (-hy, hx)."""
        x, y = self.people[i].position(clock)
        ax, ay = self.people[i].position(clock + 0.5)
        norm = math.hypot(ax - x, ay - y)
        return (x, y, (ax - x) / norm, (ay - y) / norm) if norm > 1e-9 else (x, y, 1.0, 0.0)

    def _at(self, i: int, clock: float, offset: float) -> tuple:
        x, y, hx, hy = self._frame(i, clock)
        return x - offset * hy, y + offset * hx

    def positions(self) -> np.ndarray:
        if self._positions is None:
            self._positions = [self._at(i, self.clock[i], self.offset[i]) for i in range(len(self.people))]
        return np.array(self._positions, dtype=float).reshape(-1, 2)

    def advance(self, dt: float, chair_xy) -> np.ndarray:
        """Step every person by ``dt`` s with the chair at ``chair_xy``; returns the new positions."""
        cx, cy = float(chair_xy[0]), float(chair_xy[1])
        self.positions()
        for i in range(len(self.people)):
            _, _, hx, hy = self._frame(i, self.clock[i])
            px, py = self._positions[i]
            dx, dy = cx - px, cy - py
            distance = math.hypot(dx, dy)
            in_way = distance < self.yield_distance and hx * dx + hy * dy > 0.0
            if distance > self.clear_distance:
                self.waited[i], self.side[i] = 0.0, 0.0
            if in_way and self.side[i] == 0.0 and self.waited[i] < self.max_wait:
                self.waited[i] += dt  # wait for the chair to pass
                continue
            if in_way and self.side[i] == 0.0:  # waited long enough: step aside, away from the chair
                self.side[i] = -1.0 if -hy * dx + hx * dy > 0.0 else 1.0
            target = self.side[i] * self.sidestep
            step = self.step_speed * dt
            offset = self.offset[i] + min(max(target - self.offset[i], -step), step)
            # Walk on (and step aside) unless that closes in on the chair within keep_clear; else only step
            # aside, unless that touches it; else stand.
            for clock, clear in ((self.clock[i] + dt, self.keep_clear), (self.clock[i], self.touch)):
                there = self._at(i, clock, offset)
                gap = math.hypot(cx - there[0], cy - there[1])
                if gap >= clear or gap >= distance:
                    self.clock[i], self.offset[i], self._positions[i] = clock, offset, there
                    break
        return self.positions()


