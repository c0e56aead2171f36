"""The people of the field hospital: the social force model of pedestrian motion (Helbing and Molnar,
"Social force model for pedestrian dynamics", Phys. Rev. E 51, 4282, 1995; the circular specification of
Helbing, Farkas and Vicsek, Nature 407, 487, 2000), with a per-person attentiveness to the chair.

Each person walks a closed route of waypoints between the tents at their own preferred speed: a driving
force relaxes their velocity towards the preferred speed along the way to the next waypoint (relaxation
time ``TAU``), other people and the tents' walls push them off (exponential repulsion, weaker from behind:
the anisotropy ``LAMBDA``). The chair is an obstacle to them according to who they are: an attentive
person (``attentive_fraction`` of them) notices it early, waits while it is in their way (up to
``max_wait`` s, as stretcher bearers let a patient pass) and then walks round it with room to spare; an
inattentive one steers round it late, at arm's length, or not at all (a person carrying a load who does not
look round). Deterministic: who is attentive is drawn from the world's seed, the same for every method.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.q500m import Q500M_OUTLINE
from lrm_nav.core.settings import setting

PERSON_RADIUS = 0.25
PERSON_HEIGHT = 1.75

# The model's constants (accelerations in m/s^2, ranges in m), from Helbing and Molnar (1995) and
# Helbing, Farkas and Vicsek (2000) scaled per kilogram, for people who walk at about 1.3 m/s.
TAU = 0.5  # s: how quickly a person gets back to their preferred velocity
PEOPLE_A, PEOPLE_B = 25.0, 0.08  # repulsion between people (2000 N and 0.08 m for 80 kg)
EVADE_A, EVADE_B = 1.5, 1.0  # keeping to the right of someone met head on, from a few metres
WALL_A, WALL_B = 5.0, 0.1  # repulsion from walls
LAMBDA = 0.35  # weight of what is behind a person, against 1 ahead
MAX_ACCEL = 25.0  # a person does not push off harder than this
MAX_SPEED_FACTOR = 1.3  # nor walk faster than this times their preferred speed
WAYPOINT_REACHED = 0.6  # m: a waypoint this close is passed, the next one taken
CONTACT_DEPTH = 0.01  # m: how far into the chair a person who walks into it gets (a touch)
# How each kind of person treats the chair: (A, B) of its repulsion; None: they do not see it.
CHAIR_FORCE = {"attentive": (4.0, 0.6), "late": (6.0, 0.25), "never": None}


@dataclass(frozen=True)
class CrowdSettings:
    """How the simulated people treat the chair."""

    attentive_fraction: float = setting(0.5, "share of the people who notice the chair, wait for it and give "
                                             "way; the rest steer round it late or not at all", "0..1")
    yield_distance: float = setting(2.0, "an attentive person waits while the chair is this close ahead", "m")
    max_wait: float = setting(4.0, "... for at most this long, then walks round it", "s")

    def validate(self) -> None:
        if not 0.0 <= self.attentive_fraction <= 1.0:
            raise ValueError(f"crowd.attentive_fraction must be in [0, 1], got {self.attentive_fraction}")
        if self.yield_distance < 0.0 or self.max_wait < 0.0:
            raise ValueError("crowd.yield_distance and crowd.max_wait must not be negative")


@dataclass
class Person:
    """Walks a closed route of waypoints at ``speed`` (m/s), starting ``phase`` m along it."""

    waypoints: np.ndarray  # (n, 2), closed (last joins first)
    speed: float
    phase: float  # m along the route at t = 0
    kind: str | None = None  # attentive, late or never; None: drawn from the world's seed

    def __post_init__(self):
        pts = np.vstack([self.waypoints, self.waypoints[:1]]).astype(float)
        seg = np.hypot(*np.diff(pts, axis=0).T)
        self._pts = pts.tolist()
        self._seg = seg.tolist()
        self._ends = np.cumsum(seg).tolist()

    def position(self, t: float) -> tuple:
        """Where the route alone puts the person at ``t`` (walking it undisturbed)."""
        total = self._ends[-1] if self._ends else 0.0
        if total <= 0.0:  # a person standing still
            return self._pts[0][0], self._pts[0][1]
        s = (self.phase + self.speed * t) % total
        i = min(bisect.bisect_right(self._ends, s), len(self._seg) - 1)
        a = (s - (self._ends[i] - self._seg[i])) / self._seg[i] if self._seg[i] > 0 else 0.0
        (x0, y0), (x1, y1) = self._pts[i], self._pts[i + 1]
        return x0 + a * (x1 - x0), y0 + a * (y1 - y0)

    def next_waypoint(self) -> int:
        """The index of the waypoint the person is walking towards at t = 0."""
        if not self._ends or self._ends[-1] <= 0.0:
            return 0
        s = self.phase % self._ends[-1]
        return (min(bisect.bisect_right(self._ends, s), len(self._seg) - 1) + 1) % len(self.waypoints)


def kinds(n: int, seed: int, attentive_fraction: float) -> list[str]:
    """Who each of ``n`` people is (attentive, late, never), drawn from the world's ``seed``: the same
    people for every method of a trial, and the first choice kept when the fraction changes."""
    draws = np.random.default_rng([int(seed), 0x5EED]).random((n, 2))
    return ["attentive" if a < attentive_fraction else ("late" if b < 0.5 else "never") for a, b in draws]


def _box_nearest(points: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, m) distance from each point to each box (xmin, xmax, ymin, ymax), and (n, m, 2) unit vectors
    from the box's nearest point to the point (0 inside)."""
    px, py = points[:, None, 0], points[:, None, 1]
    qx = np.clip(px, boxes[None, :, 0], boxes[None, :, 1])
    qy = np.clip(py, boxes[None, :, 2], boxes[None, :, 3])
    dx, dy = px - qx, py - qy
    d = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.where(d[..., None] > 1e-9, np.stack([dx, dy], axis=-1) / d[..., None], 0.0)
    return d, n


class Crowd:
    """The world's people, stepped by the social force model with the chair among them."""

    def __init__(self, people: list, settings: CrowdSettings | None = None, walls=None, seed: int | None = None,
                 kinds_of_people: list[str] | None = None, chair_shape=(Q500M_OUTLINE[0], Q500M_OUTLINE[1], 0.0)):
        self.people = list(people)
        self.settings = settings or CrowdSettings()
        n = len(self.people)
        if kinds_of_people is None and seed is None:
            raise ValueError("a crowd needs the world's seed to draw who is attentive, or the kinds of its people")
        drawn = kinds_of_people or kinds(n, seed, self.settings.attentive_fraction)
        self.kind = [p.kind or k for p, k in zip(self.people, drawn)]
        unknown = sorted({k for k in self.kind if k not in CHAIR_FORCE})
        if unknown:
            raise ValueError(f"unknown kinds of people {unknown}; known: {', '.join(CHAIR_FORCE)}")
        self.walls = np.asarray(walls if walls is not None else np.zeros((0, 4)), dtype=np.float64).reshape(-1, 4)
        self.chair_shape = chair_shape  # length, width, x offset of the outline's centre ahead of the axle
        self.position = np.array([p.position(0.0) for p in self.people], dtype=np.float64).reshape(-1, 2)
        self.velocity = np.zeros((n, 2))
        self.target = [p.next_waypoint() for p in self.people]
        self.preferred = np.array([p.speed for p in self.people], dtype=np.float64)
        self.waited = np.zeros(n)

    def positions(self) -> np.ndarray:
        return self.position.copy()

    def _chair_distance(self, chair, positions=None):
        """(n,) distance from each person's centre (or ``positions``) to the chair's outline, and (n, 2) unit
        vectors from it."""
        x, y, yaw = chair
        length, width, offset = self.chair_shape
        c, s = math.cos(yaw), math.sin(yaw)
        rel = (self.position if positions is None else positions) - (x, y)
        local = np.stack([c * rel[:, 0] + s * rel[:, 1] - offset, -s * rel[:, 0] + c * rel[:, 1]], axis=1)
        box = np.array([[-length / 2, length / 2, -width / 2, width / 2]])
        d, n_local = _box_nearest(local, box)
        n_world = np.stack([c * n_local[:, 0, 0] - s * n_local[:, 0, 1], s * n_local[:, 0, 0] + c * n_local[:, 0, 1]],
                           axis=1)
        return d[:, 0], n_world

    def advance(self, dt: float, chair) -> np.ndarray:
        """Step every person by ``dt`` s with the chair at ``chair`` (x, y[, yaw]); returns their positions."""
        chair = (float(chair[0]), float(chair[1]), float(chair[2]) if len(chair) > 2 else 0.0)
        steps = max(1, int(math.ceil(dt / 0.05)))
        for _ in range(steps):
            self._step(dt / steps, chair)
        return self.positions()

    def _step(self, dt: float, chair) -> None:
        n = len(self.people)
        if n == 0:
            return
        p, v = self.position, self.velocity
        # Driving force: towards the next waypoint at the preferred speed.
        goals = np.array([self.people[i].waypoints[self.target[i]] for i in range(n)], dtype=np.float64)
        to_goal = goals - p
        dist_goal = np.hypot(to_goal[:, 0], to_goal[:, 1])
        for i in np.nonzero(dist_goal < WAYPOINT_REACHED)[0]:
            self.target[i] = (self.target[i] + 1) % len(self.people[i].waypoints)
        goals = np.array([self.people[i].waypoints[self.target[i]] for i in range(n)], dtype=np.float64)
        to_goal = goals - p
        heading = to_goal / np.maximum(np.hypot(to_goal[:, 0], to_goal[:, 1]), 1e-9)[:, None]
        # Attentive people wait while the chair is close ahead of them (up to max_wait), then walk round it.
        chair_d, chair_n = self._chair_distance(chair)
        facing_chair = np.clip(-(chair_n * heading).sum(axis=1), 0.0, 1.0)  # 1: the chair dead ahead
        ahead = facing_chair > 0.3  # the chair lies in the direction they walk
        attentive = np.array([k == "attentive" for k in self.kind])
        waiting = attentive & ahead & (chair_d < self.settings.yield_distance) & (self.waited < self.settings.max_wait)
        self.waited = np.where(waiting, self.waited + dt, np.where(chair_d > 2.0 * self.settings.yield_distance, 0.0,
                                                                   self.waited))
        desired = np.where(waiting[:, None], 0.0, self.preferred[:, None] * heading)
        force = (desired - v) / TAU
        # People push each other off, less from behind (the anisotropy of the circular specification).
        if n > 1:
            diff = p[:, None, :] - p[None, :, :]
            d = np.hypot(diff[..., 0], diff[..., 1]) + np.eye(n)
            unit = diff / d[..., None]
            facing = np.where(np.hypot(v[:, 0], v[:, 1])[:, None] > 1e-6,
                              -(unit * (v / np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-9)[:, None])[:, None, :]).sum(-1),
                              1.0)
            weight = LAMBDA + (1.0 - LAMBDA) * (1.0 + facing) / 2.0
            magnitude = PEOPLE_A * np.exp((2.0 * PERSON_RADIUS - d) / PEOPLE_B) * weight
            np.fill_diagonal(magnitude, 0.0)
            force += (magnitude[..., None] * unit).sum(axis=1)
            # Two people meeting head on each keep to their right, rather than stand nose to nose.
            right = np.stack([heading[:, 1], -heading[:, 0]], axis=1)
            meeting = (facing > 0.5) & ~np.eye(n, dtype=bool)
            evade = EVADE_A * np.exp((2.0 * PERSON_RADIUS - d) / EVADE_B) * meeting
            force += evade.sum(axis=1)[:, None] * right
        if len(self.walls):
            wd, wn = _box_nearest(p, self.walls)
            near = wd < 2.0
            force += ((WALL_A * np.exp((PERSON_RADIUS - wd) / WALL_B) * near)[..., None] * wn).sum(axis=1)
        # The chair, as each person sees it: pushed off it and, as people do, round it rather than to a
        # standstill in front of it (a repulsion straight back against the driving force would balance it):
        # the side of it away from its centre, the right when it is dead ahead.
        side = np.stack([heading[:, 1], -heading[:, 0]], axis=1)  # each person's right
        rel = p - chair[:2]
        toward_right = np.where((rel * side).sum(axis=1) >= 0.0, 1.0, -1.0)[:, None] * side
        for kind, params in CHAIR_FORCE.items():
            if params is None:
                continue
            who = np.array([k == kind for k in self.kind])
            a, b = params
            push = a * np.exp((PERSON_RADIUS - chair_d[who]) / b)
            force[who] += push[:, None] * (chair_n[who] + facing_chair[who, None] * toward_right[who])
        accel = np.hypot(force[:, 0], force[:, 1])
        force *= np.minimum(1.0, MAX_ACCEL / np.maximum(accel, 1e-9))[:, None]
        v = v + force * dt
        speed = np.hypot(v[:, 0], v[:, 1])
        v *= np.minimum(1.0, MAX_SPEED_FACTOR * self.preferred / np.maximum(speed, 1e-9))[:, None]
        # Nobody walks through a wall or the chair: at touching distance the way into it is blocked, and a
        # person who walked into the chair without seeing it slides round it.
        touching = chair_d <= PERSON_RADIUS  # against the chair
        inward = np.minimum((v * chair_n).sum(axis=1), 0.0)
        v = v - np.where(touching, inward, 0.0)[:, None] * chair_n
        v = v + np.where(touching & ahead, 0.5 * self.preferred, 0.0)[:, None] * toward_right
        if len(self.walls):
            wd, wn = _box_nearest(p, self.walls)
            inward = np.minimum((v[:, None, :] * wn).sum(axis=-1), 0.0) * (wd < PERSON_RADIUS)
            v = v - (inward[..., None] * wn).sum(axis=1)
        position = p + v * dt
        # A person is a body, not a force field: nobody ends a step more than a touch into the chair (the
        # chair's contacts count the touch; without this a walker would shove a 250 kg chair aside).
        d, n = self._chair_distance(chair, position)
        deep = (d < PERSON_RADIUS - CONTACT_DEPTH) & (np.hypot(n[:, 0], n[:, 1]) > 0.5)
        if deep.any():
            position[deep] += ((PERSON_RADIUS - CONTACT_DEPTH) - d[deep])[:, None] * n[deep]
            inward = np.minimum((v[deep] * n[deep]).sum(axis=1), 0.0)
            v[deep] -= inward[:, None] * n[deep]
        self.velocity = v
        self.position = position
