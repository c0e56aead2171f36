"""The MPPI optimizer (Williams et al. 2017): sample, roll out, score, softmax-weight, update, shift.

K control sequences of H steps are the nominal sequence plus Gaussian noise (sigma_v, sigma_w), made
feasible (speed, yaw rate and their rates of change), rolled out through the unicycle model and scored by
the critics. Rollouts that collide get no weight while any rollout is free; the nominal sequence becomes
the softmax-weighted (temperature lambda) mean of the free ones, and is shifted by one step next cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lrm_nav.core.mppi.critics import (BLOCKED, OFF_MAP, CriticData, FootprintCostMap, HeadingCritic,
                                       RiskCritic, RouteCritic, TerminalDistanceCritic)
from lrm_nav.core.mppi.models import Rollout, perturbed, rate_limit, rollout


@dataclass
class MPPISettings:
    """The paper's field setup by default (INTERFACES.md); limits from the Q500M envelope."""

    samples: int = 1000
    horizon: int = 40
    dt: float = 0.1
    sigma_v: float = 0.2
    sigma_w: float = 0.1
    temperature: float = 0.4
    w_risk: float = 1.0
    w_terminal: float = 12.0
    w_heading: float = 0.5
    w_route: float = 2.0  # beyond the paper: distance from the global route (0 turns it off)
    v_max: float = 0.8
    v_min: float = 0.0
    w_max: float = 0.8
    accel: float = 0.5
    yaw_accel: float = 1.0
    seed: int = 0
    # Gaussian noise is drawn from a bank of this many pre-generated sequences (K random ones per cycle,
    # a slice of the bank redrawn each cycle, so the bank turns over every noise_bank / noise_refresh
    # cycles, 51 s at 10 Hz): fresh normals for K x H x 2 cost more than the whole rest of a cycle on this
    # CPU, and even 128 fresh sequences a cycle were a tenth of it. 0 draws fresh noise every cycle.
    noise_bank: int = 16384
    noise_refresh: int = 32

    def validate(self) -> None:
        if self.samples < 2 or self.horizon < 1:
            raise ValueError(f"samples must be >= 2 and horizon >= 1, got {self.samples}, {self.horizon}")
        for name in ("dt", "temperature", "v_max", "w_max", "accel", "yaw_accel"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not self.v_min <= self.v_max:
            raise ValueError(f"v_min ({self.v_min}) must not exceed v_max ({self.v_max})")
        for name in ("sigma_v", "sigma_w", "w_risk", "w_terminal", "w_heading", "w_route"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must not be negative, got {getattr(self, name)}")


@dataclass
class MPPIResult:
    command: tuple  # (v, w) to send now
    blocked: bool  # every rollout collided: the chair must stop
    plan: np.ndarray  # (h, 3) poses of the sequence that will be followed
    cost: float  # the lowest rollout cost (inf when blocked)
    free_fraction: float
    extras: dict = field(default_factory=dict)


class MPPIOptimizer:
    def __init__(self, settings: MPPISettings):
        settings.validate()
        self.settings = settings
        self.rng = np.random.default_rng(settings.seed)
        self.nominal = np.zeros((settings.horizon, 2), dtype=np.float32)
        self.critics = [RiskCritic(settings.w_risk), TerminalDistanceCritic(settings.w_terminal),
                        HeadingCritic(settings.w_heading), RouteCritic(settings.w_route)]
        self.route_field = None  # set by the controller with each new route
        self.cost_to_go = None  # the route's cost-to-go, set by the controller each cycle
        if settings.noise_bank:
            # K extra columns repeat the first K, so any window of K consecutive columns is one slice.
            self._bank = self.rng.standard_normal((2, settings.horizon, settings.noise_bank + settings.samples),
                                                  dtype=np.float32)
            self._bank[:, :, settings.noise_bank:] = self._bank[:, :, : settings.samples]
            self._refresh_at = 0

    def reset(self) -> None:
        """Forget the warm start (a new goal, or after stopping)."""
        self.nominal[:] = 0.0

    def _noise(self):
        """(2, h, k) standard normal noise: K consecutive columns of the bank from a random start."""
        s = self.settings
        if not s.noise_bank:
            return self.rng.standard_normal((2, s.horizon, s.samples), dtype=np.float32)
        # Redraw a block of the bank (and its repeat), so the bank turns over every noise_bank / refresh cycles.
        n = min(s.noise_refresh, s.noise_bank)
        lo = self._refresh_at
        hi = min(lo + n, s.noise_bank)
        self._bank[:, :, lo:hi] = self.rng.standard_normal((2, s.horizon, hi - lo), dtype=np.float32)
        if lo < s.samples:  # the first K columns are repeated after the bank
            top = min(hi, s.samples)
            self._bank[:, :, s.noise_bank + lo : s.noise_bank + top] = self._bank[:, :, lo:top]
        self._refresh_at = hi % s.noise_bank
        start = int(self.rng.integers(0, s.noise_bank))
        return self._bank[:, :, start : start + s.samples]

    def _sample(self, current):
        """Feasible control samples v, w, each (h, k): column 0 the warm start, column 1 braking to a stop."""
        s = self.settings
        noise = self._noise()
        v = perturbed(noise[0], s.sigma_v, self.nominal[:, 0])
        w = perturbed(noise[1], s.sigma_w, self.nominal[:, 1])
        v = rate_limit(v, current[0], s.v_min, s.v_max, s.accel * s.dt)
        w = rate_limit(w, current[1], -s.w_max, s.w_max, s.yaw_accel * s.dt)
        return v, w

    def score(self, v: np.ndarray, w: np.ndarray, state, costmap: FootprintCostMap, target, start_depth=-1.0,
              start_hits=0):
        """(costs (k,), collision (k,), data) of control sequences v, w (h, k) from ``state``."""
        r = rollout(state, v, w, self.settings.dt)
        data = CriticData(r, costmap, target, start_depth=start_depth, start_hits=start_hits,
                          route=self.route_field, cost_to_go=self.cost_to_go)
        costs = np.zeros(v.shape[1], dtype=np.float32)
        for critic in self.critics:
            costs += critic.score(data)
        return costs, data.collision, data

    def optimize(self, state, current, costmap: FootprintCostMap, target) -> MPPIResult:
        """One MPPI cycle from ``state`` (x, y, yaw) moving at ``current`` (v, w), towards ``target`` (x, y)."""
        s = self.settings
        v, w = self._sample(current)
        pose = Rollout(*(np.full((1, 1), c, np.float32) for c in (*state, np.cos(state[2]), np.sin(state[2]))))
        here = float(costmap.footprint_values(pose.x, pose.y, pose.yaw, pose.cos, pose.sin)[0, 0])
        if here >= OFF_MAP:
            self.reset()
            return MPPIResult((0.0, 0.0), True, np.zeros((s.horizon, 3), np.float32), float("inf"), 0.0)
        start_depth = here - float(BLOCKED) if here >= BLOCKED else -1.0
        start_hits = 0
        if start_depth >= 0.0:
            start_hits = int(costmap.outline_hits(pose.x, pose.y, pose.yaw, pose.cos, pose.sin)[0, 0])
        costs, collision, data = self.score(v, w, state, costmap, target, start_depth, start_hits)
        free = ~collision
        if not free.any():
            self.reset()
            return MPPIResult((0.0, 0.0), True, np.zeros((s.horizon, 3), np.float32), float("inf"), 0.0)
        shifted = np.where(free, costs, np.inf)
        best = int(np.argmin(shifted))
        weights = np.exp(-(shifted - shifted[best]) / np.float32(s.temperature)).astype(np.float32)
        weights /= weights.sum()
        # A convex combination of feasible sequences is feasible: the limits are convex.
        nv, nw = v @ weights, w @ weights
        # The mean of free rollouts that pass an obstacle on both sides can hit it: then follow the best one.
        mean = rollout(state, nv[:, None], nw[:, None], s.dt)
        if costmap.collisions(mean, start_depth, start_hits)[0]:
            nv, nw = v[:, best], w[:, best]
            mean = data.rollout.column(best)
        plan = np.stack([mean.x[:, 0], mean.y[:, 0], mean.yaw[:, 0]], axis=1)
        cost = float(costs[best])
        command = (float(nv[0]), float(nw[0]))
        # Warm start: the rest of the sequence, its last step repeated.
        self.nominal[:-1, 0], self.nominal[:-1, 1] = nv[1:], nw[1:]
        self.nominal[-1] = (nv[-1], nw[-1])
        return MPPIResult(command, False, plan, cost, float(free.mean()))
