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
    """Speed, yaw rate and their rates of change the chair is allowed ([M] the manufacturer's figure,
    [C] a conservative choice for an unescorted patient; config/q500m.yaml gives the sources)."""

    max_speed: float = setting(0.8, "top speed [C]; the Q500 M is sold for up to 2.8 m/s [M]", "m/s")
    max_reverse_speed: float = setting(0.3, "top reverse speed [C]", "m/s")
    max_yaw_rate: float = setting(0.8, "top yaw rate [C]", "rad/s")
    max_accel: float = setting(0.5, "acceleration, comfortable for a seated patient [C]", "m/s^2")
    max_yaw_accel: float = setting(1.0, "yaw acceleration [C]", "rad/s^2")
    # Braking when commands stop or are zero: firmer than the comfort acceleration, still patient-safe.
    max_decel: float = setting(1.0, "braking, as on a watchdog stop [C]", "m/s^2")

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
    """Between ``/cmd_vel`` and the wheels: the envelope, the acceleration limits and the watchdog.

    ``accept`` takes a command (rejecting NaN or infinite ones), ``wheels`` gives each cycle's wheel
    command: the newest accepted one, clamped and rate-limited, or braking to a stop once no command has
    come for ``cmd_timeout`` seconds.
    """

    # Fixed texts: a stream of bad commands is one log line, not one per message.
    MESSAGES = {Verdict.ACCEPTED: "commands within the envelope",
                Verdict.CLAMPED: "commands beyond the envelope are clamped to it",
                Verdict.REFUSED: "ignored a command with NaN or infinite values"}

    def __init__(self, drive: DriveSettings):
        drive.envelope.validate()
        drive.validate()
        self.envelope = drive.envelope
        self.timeout = drive.cmd_timeout
        self.wanted = (0.0, 0.0)
        self.current = (0.0, 0.0)
        self.last = None

    def accept(self, v: float, w: float, now: float) -> Verdict:
        """Take a command at time ``now``; says whether it was taken as it is, clamped or refused."""
        if not (math.isfinite(v) and math.isfinite(w)):
            return Verdict.REFUSED
        self.wanted = self.envelope.clamp(v, w)
        self.last = now
        return Verdict.CLAMPED if self.wanted != (v, w) else Verdict.ACCEPTED

    def timed_out(self, now: float) -> bool:
        return self.last is None or now - self.last > self.timeout

    def wheels(self, now: float, dt: float) -> tuple[float, float]:
        target = (0.0, 0.0) if self.timed_out(now) else self.wanted
        self.current = self.envelope.step_towards(self.current, target, dt)
        return self.current
