"""The Quickie Q500M: its motion envelope, its outline, and the LUCI joystick conversion.

Figures are parameters (``config/q500m.yaml`` says where each comes from);
the defaults here match that file.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.settings import nested, setting


@dataclass(frozen=True)
class Envelope:
    """Speed, yaw rate and their rates of change the chair is allowed: [M] the manufacturer's published
    figures (Sunrise Medical, QUICKIE Q500 M owner's manual / brochure, as cited by the paper), [C] a
    conservative choice for an unescorted patient. config/q500m_envelope.yaml lists them for a deployment
    to change."""

    max_speed: float = setting(0.8, "top speed [C]; the Q500 M is sold for up to 2.8 m/s [M]", "m/s")
    max_reverse_speed: float = setting(0.3, "top reverse speed [C]", "m/s")
    max_yaw_rate: float = setting(0.8, "top yaw rate [C]", "rad/s")
    max_accel: float = setting(0.5, "acceleration, comfortable for a seated patient [C]", "m/s^2")
    max_yaw_accel: float = setting(1.0, "yaw acceleration [C]", "rad/s^2")
    # Braking when commands stop or are zero: firmer than the comfort acceleration, still patient-safe.
    max_decel: float = setting(1.0, "braking, as on a watchdog stop [C]", "m/s^2")
    # Ride comfort: how fast the acceleration itself may change (a seated passenger feels jerk first). 2 m/s^3
    # is the jerk public-transport design keeps seated passengers under (the usual 1.5-2.5 m/s^3 band for rail
    # and people movers); acceleration then ramps in 0.25 s.
    max_jerk: float = setting(2.0, "rate of change of acceleration in normal driving [C]", "m/s^3")
    # An emergency stop brakes as hard as the chair can without tipping the patient forward, jerk unlimited:
    # 2 m/s^2, half the 0.4 g a belted seated occupant tolerates.
    emergency_decel: float = setting(2.0, "braking on an emergency stop [C]", "m/s^2")

    def validate(self) -> None:
        for name, value in self.__dict__.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be a non-negative number, got {value}")
        if min(self.max_speed, self.max_yaw_rate, self.max_accel, self.max_decel, self.max_jerk,
               self.emergency_decel) <= 0:
            raise ValueError("max_speed, max_yaw_rate, max_accel, max_decel, max_jerk and emergency_decel must "
                             "be positive")
        if self.emergency_decel < self.max_decel:
            raise ValueError(f"emergency_decel ({self.emergency_decel}) must not be below max_decel "
                             f"({self.max_decel}): an emergency stop brakes hardest")

    def jump_rates(self) -> tuple[float, float]:
        """(m/s, rad/s) past which odometry has jumped rather than moved: twice what the chair can do."""
        return 2.0 * max(self.max_speed, self.max_reverse_speed), 2.0 * self.max_yaw_rate

    def clamp(self, v: float, w: float) -> tuple[float, float]:
        """A command within the speed and yaw-rate limits."""
        return (min(max(v, -self.max_reverse_speed), self.max_speed),
                min(max(w, -self.max_yaw_rate), self.max_yaw_rate))

    def step_towards(self, current: tuple[float, float], target: tuple[float, float],
                     dt: float) -> tuple[float, float]:
        """The (v, w) reached from ``current`` towards ``target`` in ``dt`` s under the acceleration limits,
        without a jerk limit (``CommandGate`` adds one).

        Slowing down (towards zero) may use ``max_decel``; speeding up uses ``max_accel``.
        """
        v0, w0 = current
        v1, w1 = self.clamp(*target)
        dv = self.speed_change_limit(v0, v1) * dt
        dw = self.max_yaw_accel * dt
        return v0 + min(max(v1 - v0, -dv), dv), w0 + min(max(w1 - w0, -dw), dw)

    def speed_change_limit(self, v0: float, v1: float) -> float:
        """The acceleration (m/s^2) allowed going from speed ``v0`` to ``v1``: braking or speeding up."""
        braking = abs(v1) < abs(v0) and v1 * v0 >= 0.0
        return self.max_decel if braking else self.max_accel


@dataclass(frozen=True)
class TiltLimits:
    """How far the chair may lean on the ground it stands on (roll or pitch from the IMU)."""

    # [M] Sunrise Medical gives 8 degrees as the Q500 M's maximum safe operational slope (the paper's tier).
    max_tilt_deg: float = setting(8.0, "above this roll or pitch the chair may not drive forward [M]", "deg")
    # [C] the ADA ramp limit (5 degrees, the paper's first slope tier): slow down before the limit.
    slow_tilt_deg: float = setting(5.0, "above this roll or pitch the speed is held to slowdown_speed [C]", "deg")

    def validate(self) -> None:
        if not 0.0 < self.slow_tilt_deg <= self.max_tilt_deg < 90.0:
            raise ValueError(f"need 0 < slow_tilt_deg <= max_tilt_deg < 90, got {self.slow_tilt_deg}, "
                             f"{self.max_tilt_deg}")


@dataclass(frozen=True)
class ZoneLimits:
    """The numbers of the monitor's stop, slowdown and approach rules: what ``safety_monitor`` enforces on
    raw depth and what ``mppi_controller`` plans within on the fused map (Issue 38: a planner that keeps
    out of the monitor's way), both from config/q500m_envelope.yaml (its ``/**`` section, which every node reads)."""

    # At 0.8 m/s and 2 m/s^2 of emergency braking the chair needs 0.16 m; the approach rule keeps it slower
    # than that near anything, so the stop zone is the last line, not the brake.
    stop_distance: float = setting(0.15, "obstacle points this close to the outline stop the chair", "m")
    slowdown_distance: float = setting(0.8, "obstacle points this close to the outline hold the speed down", "m")
    slowdown_speed: float = setting(0.3, "the speed held near obstacles, when leaning, and reversing", "m/s")
    time_to_collision: float = setting(1.5, "the outline moved along the command this long must reach no "
                                            "obstacle point", "s")

    def validate(self) -> None:
        if not 0.0 <= self.stop_distance < self.slowdown_distance:
            raise ValueError(f"need 0 <= stop_distance < slowdown_distance, got {self.stop_distance}, "
                             f"{self.slowdown_distance}")
        if not self.slowdown_speed > 0.0 or not self.time_to_collision > 0.0:
            raise ValueError("slowdown_speed and time_to_collision must be positive")


# The Q500M's outline (m): length and width of the rectangle that holds chair and patient.
Q500M_OUTLINE = (1.10, 0.62)


@dataclass(frozen=True)
class Footprint:
    """The chair's outline on ``base_link``: a rectangle, ``x_offset`` from the drive axle to its centre,
    and a safety margin ``padding`` all round (m)."""

    length: float
    width: float
    x_offset: float
    padding: float

    @classmethod
    def q500m(cls) -> Footprint:
        """The real Q500M's outline, unpadded: what the simulated chair is and what clearance is measured from."""
        return cls(Q500M_OUTLINE[0], Q500M_OUTLINE[1], 0.0, 0.0)

    def circles(self) -> tuple[np.ndarray, float]:
        """Offsets along the heading (m) of circles that cover the padded rectangle, and their radius.

        ceil(1.5 * length / width) circles: for the Q500M three of radius 0.41 m (with padding), which
        overstate its half-width by 0.05 m rather than the 0.10 m that two circles would.
        """
        length, width = self.length + 2 * self.padding, self.width + 2 * self.padding
        n = max(1, math.ceil(1.5 * length / width))
        segment = length / n
        offsets = self.x_offset + (np.arange(n) - (n - 1) / 2.0) * segment
        return offsets.astype(np.float32), math.hypot(segment / 2.0, width / 2.0)

    def corners(self, x: float, y: float, yaw: float) -> np.ndarray:
        """World corners (4, 2) of the unpadded outline at pose (x, y, yaw)."""
        hl, hw = self.length / 2.0, self.width / 2.0
        local = np.array([[hl, hw], [hl, -hw], [-hl, -hw], [-hl, hw]]) + [self.x_offset, 0.0]
        c, s = math.cos(yaw), math.sin(yaw)
        return local @ np.array([[c, s], [-s, c]]) + [x, y]


# The LUCI payload's joystick: forward_back and left_right in -100..100. Pushing the stick right turns
# the chair right (clockwise), i.e. a negative yaw rate in REP 103.
JOYSTICK_FULL_SCALE = 100


def cmd_vel_to_joystick(v: float, w: float, envelope: Envelope) -> tuple[int, int]:
    """(forward_back, left_right) in -100..100 for a command (v m/s, w rad/s), scaled to the envelope."""
    v, w = envelope.clamp(v, w)
    forward = v / envelope.max_speed if v >= 0 else v / max(envelope.max_reverse_speed, 1e-9)
    turn = -w / envelope.max_yaw_rate
    return (int(round(JOYSTICK_FULL_SCALE * max(-1.0, min(1.0, forward)))),
            int(round(JOYSTICK_FULL_SCALE * max(-1.0, min(1.0, turn)))))


@dataclass(frozen=True)
class DriveSettings:
    """What stands between ``/cmd_vel`` and the wheels: the envelope and the watchdog."""

    envelope: Envelope = nested(Envelope)
    cmd_timeout: float = setting(0.5, "without a command for this long the chair brakes to a stop", "s")

    def validate(self) -> None:
        if not self.cmd_timeout > 0.0:
            raise ValueError(f"cmd_timeout must be positive, got {self.cmd_timeout}")


class Verdict(enum.Enum):
    """What the gate made of a command."""

    ACCEPTED = "accepted"
    CLAMPED = "clamped"  # beyond the envelope: taken, clamped to it
    REFUSED = "refused"  # NaN or infinite: ignored


class CommandGate:
    """Between ``/cmd_vel`` and the wheels: the envelope, the acceleration and jerk limits and the watchdog.

    ``accept`` takes a command (a NaN or infinite one brakes), ``wheels`` gives each cycle's wheel
    command: the newest accepted one, clamped and rate-limited (acceleration within ``max_accel`` /
    ``max_decel``, changing by at most ``max_jerk``), or braking to a stop once no command has come for
    ``cmd_timeout`` seconds. ``emergency_stop`` brakes at ``emergency_decel`` without the jerk limit until
    it is released.
    """

    # Fixed texts: a stream of bad commands is one log line, not one per message.
    MESSAGES = {Verdict.ACCEPTED: "commands within the envelope",
                Verdict.CLAMPED: "commands beyond the envelope are clamped to it",
                Verdict.REFUSED: "refused a command with NaN or infinite values: braking"}

    def __init__(self, drive: DriveSettings):
        drive.envelope.validate()
        drive.validate()
        self.envelope = drive.envelope
        self.timeout = drive.cmd_timeout
        self.wanted = (0.0, 0.0)
        self.current = (0.0, 0.0)
        self.accel = 0.0  # the forward acceleration of the last step (m/s^2)
        self.last = None
        self.emergency = False

    def accept(self, v: float, w: float, now: float) -> Verdict:
        """Take a command at time ``now``; says whether it was taken as it is, clamped or refused. A refused
        command brakes the chair as no command would: the one before it is not driven on meanwhile."""
        if not (math.isfinite(v) and math.isfinite(w)):
            self.hold()
            return Verdict.REFUSED
        self.wanted = self.envelope.clamp(v, w)
        self.last = now
        return Verdict.CLAMPED if self.wanted != (v, w) else Verdict.ACCEPTED

    def hold(self) -> None:
        """Forget the newest command: the chair brakes as if none had come (until the next ``accept``)."""
        self.last = None
        self.wanted = (0.0, 0.0)

    def emergency_stop(self, engaged: bool) -> None:
        """Brake now at the chair's strongest deceleration (True), or drive on commands again (False)."""
        self.emergency = engaged

    def timed_out(self, now: float) -> bool:
        return self.last is None or now - self.last > self.timeout

    def wheels(self, now: float, dt: float) -> tuple[float, float]:
        env = self.envelope
        v0, w0 = self.current
        if self.emergency:
            dv = env.emergency_decel * dt
            v1 = v0 - min(max(v0, -dv), dv)
            self.accel = 0.0  # driving on after the stop eases in from rest, not from the braking
            self.current = (v1, env.step_towards((0.0, w0), (0.0, 0.0), dt)[1])
            return self.current
        target = (0.0, 0.0) if self.timed_out(now) else self.wanted
        v_target, _ = env.clamp(*target)
        _, w1 = env.step_towards(self.current, target, dt)
        v1, self.accel = jerk_limited_step(v0, v_target, self.accel, env.speed_change_limit(v0, v_target),
                                           env.max_jerk, dt)
        self.current = (v1, w1)
        return self.current


def jerk_limited_step(v: float, target: float, accel: float, accel_limit: float, jerk: float,
                      dt: float) -> tuple[float, float]:
    """(speed, acceleration) after ``dt`` s driving speed ``v`` towards ``target`` (m/s) from acceleration
    ``accel``: within ``accel_limit``, the acceleration changing by at most ``jerk`` * ``dt`` a step, and
    starting to ease off early enough that it is back at zero when the speed arrives (no overshoot)."""
    error = target - v
    step = jerk * dt
    if abs(error) <= step * dt:  # less than one step of the gentlest change is left: arrive
        return target, 0.0
    sign = 1.0 if error > 0.0 else -1.0
    error, accel = abs(error), accel * sign  # in the direction of the error
    if accel < 0.0:
        # Still accelerating the other way (as when a stop is released): the speed would move away from
        # the target, or past zero into reverse. Start again from no acceleration instead.
        accel = 0.0
    for candidate in (min(accel + step, accel_limit), min(accel, accel_limit), accel - step):
        if (candidate + _easing_gain(candidate, step)) * dt <= error:
            break
    candidate = max(candidate, 0.0)  # never away from the target
    return v + sign * candidate * dt, sign * candidate


def _easing_gain(accel: float, step: float) -> float:
    """Speed still gained (in units of one step's dt) while an acceleration ``accel`` > 0 eases to zero by
    ``step`` a step: sum over k >= 1 of max(accel - k step, 0)."""
    if accel <= 0.0:
        return 0.0
    m = math.floor(accel / step)
    return m * accel - step * m * (m + 1) / 2.0


# How long before a protective stop begins and after it ends the ride counts as the stop's (s): the speed's
# second difference spans two samples either side, and the odometry lags the monitor's state by a cycle.
STOP_MARGIN_S = 0.5


def ride_comfort(speeds: np.ndarray, dt: float, stops=None, t0: float = 0.0) -> dict:
    """Peak and 95th-percentile forward acceleration (m/s^2) and jerk (m/s^3), as magnitudes, of the chair's
    forward ``speeds`` sampled every ``dt`` s from ``t0`` (the body's own speed, so a bump or a wall shows
    as well as the command gate's profile). With ``stops``, the (begin, end) times of the monitor's
    protective stops, also ``jerk_p95_away``: the jerk p95 of the ride away from them (no sample within
    STOP_MARGIN_S of one; None when no part of the ride is), the ride issue's gate on what the planner
    alone gives the patient."""
    speeds = np.asarray(speeds, dtype=np.float64)
    accel = np.abs(np.diff(speeds)) / dt
    jerk = np.abs(np.diff(np.diff(speeds))) / (dt * dt)
    out = {}
    for name, values in (("accel", accel), ("jerk", jerk)):
        out[f"{name}_peak"] = round(float(values.max()), 3) if values.size else 0.0
        out[f"{name}_p95"] = round(float(np.percentile(values, 95)), 3) if values.size else 0.0
    if stops is not None:
        near = near_stops(t0 + dt * np.arange(speeds.size), stops)
        # A jerk sample is the second difference of three speeds: away when none of them is near a stop.
        away = jerk[~(near[:-2] | near[1:-1] | near[2:])] if jerk.size else jerk
        out["jerk_p95_away"] = round(float(np.percentile(away, 95)), 3) if away.size else None
    return out


def near_stops(times: np.ndarray, stops, margin: float = STOP_MARGIN_S) -> np.ndarray:
    """Which of ``times`` lie within ``margin`` s of a (begin, end) span of ``stops`` (the spans widened
    and merged, then each time looked up: an hour's samples against thousands of stops stays small)."""
    t = np.asarray(times, dtype=np.float64)
    spans = np.asarray(list(stops), dtype=np.float64).reshape(-1, 2)
    if not spans.size:
        return np.zeros(t.shape, dtype=bool)
    spans = spans[np.argsort(spans[:, 0])]
    begins, ends = spans[:, 0] - margin, np.maximum.accumulate(spans[:, 1] + margin)
    # The last span begun by each time: the time is near a stop when it is within that span's reach (the
    # running maximum of ends covers every earlier span too).
    last = np.searchsorted(begins, t, side="right") - 1
    return (last >= 0) & (t <= ends[np.maximum(last, 0)])
