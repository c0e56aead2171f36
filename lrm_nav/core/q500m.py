"""The Quickie Q500M: its motion envelope, its outline, and the LUCI joystick conversion.

Figures are parameters (``config/q500m.yaml`` says where each comes from);
the defaults here match that file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Envelope:
    """Speed (m/s), yaw rate (rad/s) and their rates of change the chair is allowed."""

    max_speed: float = 0.8
    max_reverse_speed: float = 0.3
    max_yaw_rate: float = 0.8
    max_accel: float = 0.5
    max_yaw_accel: float = 1.0
    # Braking when commands stop or are zero: firmer than the comfort acceleration, still patient-safe.
    max_decel: float = 1.0

    def validate(self) -> None:
        for name, value in self.__dict__.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be a non-negative number, got {value}")
        if self.max_speed <= 0 or self.max_yaw_rate <= 0 or self.max_accel <= 0 or self.max_decel <= 0:
            raise ValueError("max_speed, max_yaw_rate, max_accel and max_decel must be positive")

    def clamp(self, v: float, w: float) -> tuple[float, float]:
        """A command within the speed and yaw-rate limits."""
        return (min(max(v, -self.max_reverse_speed), self.max_speed),
                min(max(w, -self.max_yaw_rate), self.max_yaw_rate))

    def step_towards(self, current: tuple[float, float], target: tuple[float, float], dt: float):
        """The (v, w) reached from ``current`` towards ``target`` in ``dt`` s under the acceleration limits.

        Slowing down (towards zero) may use ``max_decel``; speeding up uses ``max_accel``.
        """
        v0, w0 = current
        v1, w1 = self.clamp(*target)
        braking = abs(v1) < abs(v0) and v1 * v0 >= 0.0
        dv = (self.max_decel if braking else self.max_accel) * dt
        dw = self.max_yaw_accel * dt
        return v0 + min(max(v1 - v0, -dv), dv), w0 + min(max(w1 - w0, -dw), dw)


@dataclass(frozen=True)
class Footprint:
    """The chair's outline on ``base_link``: a rectangle, ``x_offset`` from the drive axle to its centre."""

    length: float = 1.10
    width: float = 0.62
    x_offset: float = 0.0
    padding: float = 0.05  # safety margin added all round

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


class CommandGate:
    """Between ``/cmd_vel`` and the wheels: the envelope, the acceleration limits and the watchdog.

    ``accept`` takes a command (rejecting NaN or infinite ones), ``wheels`` gives each cycle's wheel
    command: the newest accepted one, clamped and rate-limited, or braking to a stop once no command has
    come for ``timeout`` seconds.
    """

    def __init__(self, envelope: Envelope, timeout: float):
        self.envelope = envelope
        self.timeout = timeout
        self.wanted = (0.0, 0.0)
        self.current = (0.0, 0.0)
        self.last = None

    def accept(self, v: float, w: float, now: float) -> str | None:
        """Take a command at time ``now``; returns why it was refused or clamped, else None."""
        # Fixed texts: a stream of bad commands is one log line, not one per message.
        if not (math.isfinite(v) and math.isfinite(w)):
            return "ignored a command with NaN or infinite values"
        self.wanted = self.envelope.clamp(v, w)
        self.last = now
        if self.wanted != (v, w):
            return "commands beyond the envelope are clamped to it"
        return None

    def timed_out(self, now: float) -> bool:
        return self.last is None or now - self.last > self.timeout

    def wheels(self, now: float, dt: float) -> tuple[float, float]:
        target = (0.0, 0.0) if self.timed_out(now) else self.wanted
        self.current = self.envelope.step_towards(self.current, target, dt)
        return self.current
