"""The MPPI optimizer (Williams et al. 2017): sample, roll out, score, softmax-weight, update, shift.

K control sequences of H steps are the nominal sequence plus Gaussian noise (sigma_v, sigma_w), made
feasible (speed, yaw rate and their rates of change), rolled out through the unicycle model and scored by
the critics. Rollouts that collide get no weight while any rollout is free; the nominal sequence becomes
the softmax-weighted (temperature lambda) mean of the free ones, and is shifted by one step next cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lrm_nav.core.mppi.costmap import OFF_MAP, FootprintCostMap
from lrm_nav.core.mppi.critics import CriticData, CriticsSettings, clearance_escape
from lrm_nav.core.mppi.models import perturbed, rate_limit, rollout
from lrm_nav.core.q500m import Envelope
from lrm_nav.core.settings import check, setting

# The MPPI's control limits default to the chair's envelope.
_ENVELOPE = Envelope()


@dataclass(frozen=True)
class MPPISettings:
    """The paper's field setup by default (INTERFACES.md); limits from the Q500M envelope."""

    samples: int = setting(1000, "K: rollouts per cycle")
    horizon: int = setting(40, "H: steps per rollout")
    dt: float = setting(0.1, "step of a rollout", "s")
    sigma_v: float = setting(0.2, "speed noise", "m/s")
    sigma_w: float = setting(0.1, "yaw-rate noise", "rad/s")
    temperature: float = setting(0.4, "lambda: softmax temperature of the rollout weights")
    v_max: float = setting(_ENVELOPE.max_speed, "highest speed a rollout may command", "m/s")
    v_min: float = setting(0.0, "lowest speed (0: no reversing, the cameras face forward)", "m/s")
    w_max: float = setting(_ENVELOPE.max_yaw_rate, "highest yaw rate a rollout may command", "rad/s")
    accel: float = setting(_ENVELOPE.max_accel, "speed change per second a rollout may make", "m/s^2")
    yaw_accel: float = setting(_ENVELOPE.max_yaw_accel, "yaw-rate change per second a rollout may make",
                               "rad/s^2")
    seed: int = setting(0, "seed of the noise")
    # Fresh normals for K x H x 2 cost more than the whole rest of a cycle on this CPU, and even 128 fresh
    # sequences a cycle were a tenth of it: noise is drawn from a bank, a slice of it redrawn each cycle.
    noise_bank: int = setting(16384, "pre-drawn noise sequences (K random ones per cycle); 0 draws fresh "
                                     "noise every cycle")
    noise_refresh: int = setting(32, "bank sequences redrawn per cycle (the bank turns over every "
                                     "noise_bank / noise_refresh cycles, 51 s at 10 Hz)")
    # Beyond the paper, as Nav2's MPPI does: the weighted mean of noisy rollouts changes its first speed by
    # a few cm/s from one cycle to the next, and each change the base's jerk limit must follow. Off: it
    # lowers the ride's jerk p95 from 2.3-2.4 to 1.6 m/s^3, but the chair then misses the gaps a person
    # pacing across its way leaves (README, docs/RESULTS.md).
    smooth_controls: bool = setting(False, "smooth the control sequence with Nav2's Savitzky-Golay filter (9 "
                                           "steps, quadratic), the last commands sent leading it in")

    def validate(self) -> None:
        if self.samples < 2 or self.horizon < 1:
            raise ValueError(f"samples must be >= 2 and horizon >= 1, got {self.samples}, {self.horizon}")
        for name in ("dt", "temperature", "v_max", "w_max", "accel", "yaw_accel"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not self.v_min <= self.v_max:
            raise ValueError(f"v_min ({self.v_min}) must not exceed v_max ({self.v_max})")
        for name in ("sigma_v", "sigma_w"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must not be negative, got {getattr(self, name)}")
        if self.noise_bank < 0 or self.noise_refresh < 1:
            raise ValueError(f"noise_bank must not be negative and noise_refresh at least 1, got "
                             f"{self.noise_bank}, {self.noise_refresh}")


@dataclass
class MPPIResult:
    command: tuple  # (v, w) to send now
    blocked: bool  # every rollout collided: the chair must stop
    plan: np.ndarray  # (h, 3) poses of the sequence that will be followed
    cost: float  # the lowest rollout cost (inf when blocked)
    free_fraction: float
    in_clearance: bool = False  # the chair's pose now reaches into a lethal cell's clearance
    extras: dict = field(default_factory=dict)


# Nav2's MPPI smoothing (nav2_mppi_controller's savitskyGolayFilter): quadratic over 9 steps, led in by the
# last 4 commands sent and the sequence's last step repeated past its end.
SAVGOL = np.array([-21.0, 14.0, 39.0, 54.0, 59.0, 54.0, 39.0, 14.0, -21.0], dtype=np.float32) / np.float32(231.0)
SAVGOL_LEAD = 4


def savgol_smooth(sequence: np.ndarray, lead: np.ndarray) -> np.ndarray:
    """``sequence`` (h,) smoothed by SAVGOL, ``lead`` (SAVGOL_LEAD,) the values before its first step."""
    padded = np.concatenate([lead, sequence, np.full(SAVGOL_LEAD, sequence[-1], dtype=sequence.dtype)])
    return np.convolve(padded, SAVGOL[::-1], mode="valid").astype(sequence.dtype)


class MPPIOptimizer:
    def __init__(self, settings: MPPISettings, critics: CriticsSettings):
        check(settings)
        check(critics)
        self.settings = settings
        self.rng = np.random.default_rng(settings.seed)
        self.nominal = np.zeros((settings.horizon, 2), dtype=np.float32)
        self._sent: list = []  # the last SAVGOL_LEAD commands sent, oldest first, for the filter's lead-in
        self.critics = critics.build()
        if settings.noise_bank:
            # K extra columns repeat the first K, so any window of K consecutive columns is one slice.
            self._bank = self.rng.standard_normal((2, settings.horizon, settings.noise_bank + settings.samples),
                                                  dtype=np.float32)
            self._bank[:, :, settings.noise_bank:] = self._bank[:, :, : settings.samples]
            self._refresh_at = 0

    def reset(self) -> None:
        """Forget the warm start (a new goal, or after stopping)."""
        self.nominal[:] = 0.0
        self._sent = []

    def _smoothed(self, nv: np.ndarray, nw: np.ndarray, current) -> tuple[np.ndarray, np.ndarray]:
        """The control sequence through savgol_smooth, within the speed and yaw-rate limits; before any
        command was sent the lead-in is the chair's measured velocity. Slowing down is not smoothed into
        later: the first speed is never above MPPI's own, so the lead-in of past commands does not carry
        the chair on towards what made it brake (a drop edge, a person stepping out)."""
        s = self.settings
        sent = self._sent or [(float(current[0]), float(current[1]))]
        lead = np.array([sent[0]] * (SAVGOL_LEAD - len(sent)) + sent, dtype=np.float32)
        v = np.clip(savgol_smooth(nv, lead[:, 0]), s.v_min, s.v_max)
        w = np.clip(savgol_smooth(nw, lead[:, 1]), -s.w_max, s.w_max)
        v[0] = min(v[0], nv[0])
        return v, w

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
              start_hits=0, route=None, cost_to_go=None, goal=None, zones=None):
        """(costs (k,), collision (k,), data) of control sequences v, w (h, k) from ``state``: roll out,
        look the footprints up, decide which rollouts collide, then let every critic add its term.
        ``goal`` (x, y, tolerance): a rollout's running costs end at the step it comes within tolerance."""
        r = rollout(state, v, w, self.settings.dt)
        footprint = costmap.footprint_values(r.x, r.y, r.yaw, r.cos, r.sin)
        # Already inside a clearance (the map changed under the chair), the outline is tested exactly: no
        # rollout may put more of the chair in lethal cells than is there now.
        collision = costmap.collisions(r, start_depth, start_hits, footprint)
        arrived = None
        if goal is not None:
            gx, gy, tolerance = (np.float32(g) for g in goal)
            within = (r.x - gx) ** 2 + (r.y - gy) ** 2 <= tolerance * tolerance
            arrived = np.logical_or.accumulate(within, axis=0)
        data = CriticData(r, costmap, target, footprint, collision, start_depth, route, cost_to_go, arrived, zones,
                          (float(state[0]), float(state[1])), w, float(state[2]))
        costs = np.zeros(v.shape[1], dtype=np.float32)
        for critic in self.critics:
            costs += critic.score(data)
        costs += clearance_escape(data)  # a safety step, not a critic: always on
        return costs, collision, data

    def optimize(self, state, current, costmap: FootprintCostMap, target, route=None,
                 cost_to_go=None, goal=None, zones=None) -> MPPIResult:
        """One MPPI cycle from ``state`` (x, y, yaw) moving at ``current`` (v, w), towards ``target`` (x, y).
        ``route`` (a RouteField) and ``cost_to_go`` (a CostToGo) are what the route planner gave, for the
        critics that read them; ``goal`` (x, y, tolerance), where a rollout's running costs end; ``zones`` (a
        zones.ZoneField) the chair's clearance on this map, for the zones critic."""
        s = self.settings
        v, w = self._sample(current)
        here, start_depth, start_hits = costmap.pose_state(*state)
        if here >= OFF_MAP:
            self.reset()
            return MPPIResult((0.0, 0.0), True, np.zeros((s.horizon, 3), np.float32), float("inf"), 0.0)
        costs, collision, data = self.score(v, w, state, costmap, target, start_depth, start_hits, route,
                                            cost_to_go, goal, zones)
        # A rollout whose cost is not a number (inputs beyond what float32 holds) is no better than a collision.
        free = ~collision & np.isfinite(costs)
        if not free.any():
            self.reset()
            return MPPIResult((0.0, 0.0), True, np.zeros((s.horizon, 3), np.float32), float("inf"), 0.0,
                              in_clearance=start_depth >= 0.0)
        shifted = np.where(free, costs, np.inf)
        best = int(np.argmin(shifted))
        weights = np.exp(-(shifted - shifted[best]) / np.float32(s.temperature)).astype(np.float32)
        weights /= weights.sum()
        # A convex combination of feasible sequences is feasible: the limits are convex.
        nv, nw = v @ weights, w @ weights
        if s.smooth_controls:
            nv, nw = self._smoothed(nv, nw, current)
        # The mean of free rollouts that pass an obstacle on both sides can hit it: then follow the best one.
        mean = rollout(state, nv[:, None], nw[:, None], s.dt)
        if costmap.collisions(mean, start_depth, start_hits)[0]:
            nv, nw = v[:, best], w[:, best]
            mean = data.rollout.column(best)
        plan = np.stack([mean.x[:, 0], mean.y[:, 0], mean.yaw[:, 0]], axis=1)
        cost = float(costs[best])
        command = (float(nv[0]), float(nw[0]))
        self._sent = (self._sent + [command])[-SAVGOL_LEAD:]
        # Warm start: the rest of the sequence, its last step repeated.
        self.nominal[:-1, 0], self.nominal[:-1, 1] = nv[1:], nw[1:]
        self.nominal[-1] = (nv[-1], nw[-1])
        return MPPIResult(command, False, plan, cost, float(free.mean()), in_clearance=start_depth >= 0.0)
