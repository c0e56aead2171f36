"""MPPI within the safety monitor's zones (Issue 38): what the planner commands, the monitor passes.

The monitor (core.safety) holds the speed to ``slowdown_speed`` near obstacles, brakes hard when the chair
comes into that band faster, and scales a command whose outline, moved along it for ``time_to_collision``,
would touch an obstacle. A planner that does not know these rules leans on the monitor: it plans full speed
at a door and is braked, over and over. Here the same rules (``ZoneLimits``, the monitor's own settings)
are read on the fused map:

- ``ZoneField``: per fine cell, how far a footprint circle centred there is from the nearest lethal cell (a
  Euclidean distance transform of the cost map's lethal squares), so the chair's clearance at a pose is
  one lookup per circle;
- the ``zones`` critic: each rollout pays for speed above what the zones allow at each of its poses (the
  slowdown speed in the band, and a braking curve at the planner's deceleration before it: arriving at the
  band at the slowdown speed needs slowing down before it), and for speed at which its outline, carried on
  at that speed for ``time_to_collision``, would touch a lethal cell;
- ``govern``: the command sent is held to the same limits at the chair's pose now (the critic makes MPPI
  plan within them; this makes sure of the first step).
The monitor stays the last line on the raw depth; this keeps it from having to act.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import distance_transform_edt

from lrm_nav.core.compiled import jit
from lrm_nav.core.q500m import ZoneLimits


class ZoneField:
    """The chair's clearance from lethal cells over a ``FootprintCostMap``'s fine grid."""

    def __init__(self, costmap):
        lethal = costmap.lethal_fine.reshape(-1, costmap._stride).copy()
        lethal[0, :] = lethal[-1, :] = False  # the border is off the map, not an obstacle
        lethal[:, 0] = lethal[:, -1] = False
        if lethal.any():
            # Distance from each fine cell's centre to the nearest lethal cell's centre, less half a cell: to
            # its square's edge, near enough.
            field = distance_transform_edt(~lethal) * costmap.fine_resolution - 0.5 * costmap.fine_resolution
        else:
            field = np.full(lethal.shape, np.inf)
        self.table = np.maximum(field, 0.0).astype(np.float32).reshape(-1)
        self.costmap = costmap
        self.frame = costmap._frame()
        self.offsets = np.ascontiguousarray(costmap.offsets, dtype=np.float32)  # (n,) m along the chair's axis
        self.radius = np.float32(costmap.radius)

    def clearance(self, x: float, y: float, yaw: float) -> float:
        """The chair's clearance (m) at one pose: the least of its circles' distance to a lethal cell."""
        return float(_pose_clearance(np.float32(x), np.float32(y), np.float32(math.cos(yaw)),
                                     np.float32(math.sin(yaw)), self.offsets, self.radius, self.table, *self.frame))


def allowed_speed(clearance: float, limits: ZoneLimits, decel: float, v_max: float) -> float:
    """The speed the zones allow at ``clearance`` (m): ``slowdown_speed`` within ``slowdown_distance``, and
    before it the speed from which braking at ``decel`` arrives at the band at ``slowdown_speed``, at most
    ``v_max``; 0 within ``stop_distance``. The critic's kernel reads the same rule (``_speed_cap``)."""
    return min(float(_speed_cap(float(clearance), float(limits.slowdown_distance), float(limits.slowdown_speed),
                                float(limits.stop_distance), float(decel))), v_max)


def zone_excess(r, start, field: ZoneField, limits: ZoneLimits, decel: float, dt: float, running) -> np.ndarray:
    """(k,) per rollout ``r``, the speed above the zones' allowance summed over its steps (the ``zones``
    critic's term)."""
    out = np.zeros(r.x.shape[1], np.float32)
    _zone_excess(r.x, r.y, r.cos, r.sin, np.float32(start[0]), np.float32(start[1]), field.offsets, field.radius,
                 field.table, *field.frame, np.float32(dt), np.float32(limits.slowdown_distance),
                 np.float32(limits.slowdown_speed), np.float32(limits.stop_distance),
                 np.float32(limits.time_to_collision), np.float32(decel), running, out)
    return out


def govern(command, pose, field: ZoneField | None, limits: ZoneLimits, decel: float,
           v_max: float) -> tuple[float, float, str]:
    """The command (v, w) held to the zones at ``pose`` (x, y, yaw) on ``field``: its speed to what the
    clearance allows (never below ``slowdown_speed``: the stop zone, and the way out of it, are the
    monitor's), and (as the monitor's approach rule scales a command) both v and w by the share of the
    command at which the outline carried along it for ``time_to_collision`` first touches a lethal cell.
    Returns (v, w, why: "" when unchanged)."""
    v, w = float(command[0]), float(command[1])
    if field is None or v <= 0.0:
        return v, w, ""
    x, y, yaw = pose
    here = field.clearance(x, y, yaw)
    if here <= limits.stop_distance:
        return v, w, ""  # in the stop zone: the monitor decides, and lets the way out through
    cap = max(allowed_speed(here, limits, decel, v_max), limits.slowdown_speed)
    why = ""
    if v > cap:
        w, v = w * cap / v, cap
        why = f"held to {cap:.2f} m/s at {here:.2f} m from an obstacle"
    share = float(_approach_share(np.float32(x), np.float32(y), np.float32(yaw), np.float32(v), np.float32(w),
                                  np.float32(limits.time_to_collision), field.offsets, field.radius,
                                  field.table, *field.frame))
    if share < 1.0:
        v, w = v * share, w * share
        why = f"slowed to {v:.2f} m/s: would reach an obstacle within {limits.time_to_collision:.1f} s"
    return v, w, why


@jit
def _speed_cap(c, slowdown_distance, slowdown_speed, stop_distance, decel):
    """allowed_speed's rule without the top speed, for one clearance ``c``."""
    if c <= stop_distance:
        return 0.0
    beyond = max(c - slowdown_distance, 0.0)
    return math.sqrt(slowdown_speed * slowdown_speed + 2.0 * decel * beyond)


@jit
def _lookup(table, x0, y0, inv, stride, max_u, max_v, px, py):
    u = min(max((px - x0) * inv, 0.0), max_u)
    v = min(max((py - y0) * inv, 0.0), max_v)
    return table[int(v) * stride + int(u)]


@jit
def _pose_clearance(x, y, c, s, offsets, radius, table, x0, y0, inv, stride, max_u, max_v):
    least = np.float32(np.inf)
    for i in range(offsets.shape[0]):
        px = x + c * offsets[i]  # the circles lie along the chair's axis
        py = y + s * offsets[i]
        d = _lookup(table, x0, y0, inv, stride, max_u, max_v, px, py) - radius
        if d < least:
            least = d
    return max(least, np.float32(0.0))


# The outline carried along a command is looked at every this many metres (finer than the thinnest wall
# the prior map holds, 0.05 m, would cost more than it finds: the fine grid is 0.05 m).
SWEEP_STEP = np.float32(0.1)


@jit
def _approach_share(x, y, yaw, v, w, ttc, offsets, radius, table, x0, y0, inv, stride, max_u, max_v):
    """The share of (v, w) at which the outline, carried along it, first touches a lethal cell no sooner than
    ``ttc`` s (1: it touches none within ttc)."""
    reach = v * ttc
    steps = int(math.ceil(reach / SWEEP_STEP))
    for i in range(1, steps + 1):
        t = min(i * SWEEP_STEP, reach) / v
        a = yaw + w * t
        if abs(w) < 1e-6:
            px, py = x + v * t * math.cos(yaw), y + v * t * math.sin(yaw)
        else:
            px = x + v / w * (math.sin(a) - math.sin(yaw))
            py = y - v / w * (math.cos(a) - math.cos(yaw))
        if _pose_clearance(np.float32(px), np.float32(py), np.float32(math.cos(a)), np.float32(math.sin(a)),
                           offsets, radius, table, x0, y0, inv, stride, max_u, max_v) <= 0.0:
            return max(0.0, (t - SWEEP_STEP / v) / ttc)
    return 1.0


@jit
def _zone_excess(x, y, cos, sin, x_start, y_start, offsets, radius, table, x0, y0, inv, stride, max_u, max_v, dt,
                 slowdown_distance, slowdown_speed, stop_distance, ttc, decel, running, out):
    """Per rollout, the sum over its steps of the speed above the zones' allowance (see allowed_speed) and
    above the speed at which carrying on straight for ttc would touch a lethal cell."""
    h, k = x.shape
    inv_dt = np.float32(1.0) / dt
    for j in range(k):
        total = np.float32(0.0)
        px, py = x_start, y_start
        for t in range(h):
            speed = math.hypot(x[t, j] - px, y[t, j] - py) * inv_dt
            px, py = x[t, j], y[t, j]
            if speed <= slowdown_speed or running[t, j] == 0.0:
                continue
            c = _pose_clearance(x[t, j], y[t, j], cos[t, j], sin[t, j], offsets, radius, table, x0, y0, inv,
                                stride, max_u, max_v)
            excess = max(speed - _speed_cap(c, slowdown_distance, slowdown_speed, stop_distance, decel), 0.0)
            # Carried on straight at this speed for ttc: the outline must touch nothing (three looks on the way).
            for m in range(1, 4):
                ahead = speed * ttc * m / 3.0
                qx, qy = x[t, j] + ahead * cos[t, j], y[t, j] + ahead * sin[t, j]
                if _pose_clearance(qx, qy, cos[t, j], sin[t, j], offsets, radius, table, x0, y0, inv, stride,
                                   max_u, max_v) <= 0.0:
                    excess = max(excess, speed * (1.0 - (m - 1) / 3.0))  # what carried on clear
                    break
            total += excess
        out[j] = total
