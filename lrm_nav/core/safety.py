"""The chair's own guard between the planner and the wheels (INTERFACES.md, "Safety").

It reads no grid and no fused map. Each camera's raw depth is back-projected onto ``base_link`` with the
core's back-projection and counted as obstacle points where it lies in the clearance band on a surface that
is not ground (as the dynamic layer counts one); every command is then checked against those points, the
emergency stop, the freshness of depth and odometry, and the IMU's tilt, and the most restrictive rule
wins. Nav2's ``collision_monitor`` is the model: stop, slowdown and approach zones after the controller.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.geometry import between2, compose2, wrap_angle
from lrm_nav.core.camera import ClearanceBand, DropBand, Intrinsics, Pose3, drop_edges, rig_cameras
from lrm_nav.core.q500m import Q500M_OUTLINE, Envelope, TiltLimits, ZoneLimits
from lrm_nav.core.settings import CameraRig, nested, setting


class SafetyState(enum.Enum):
    """What the monitor did to the command, as ``/lrm/safety/state`` names it; later members restrict more."""

    CLEAR = "clear"  # passed as it came
    SLOWDOWN = "slowdown"  # obstacle points near (or reversing unseen, or leaning): speed held down
    APPROACH = "approach"  # the footprint would reach a point within time_to_collision: scaled down
    TILT = "tilt"  # leaning beyond max_tilt_deg: no forward speed
    STOP = "stop"  # obstacle points within stop_distance: zero (a turn that brings nothing nearer passes)
    DROP = "drop"  # a drop-off's edge within stop_distance, or not to be stopped short of: zero (as stop)
    LOST = "lost"  # no /odom, or the pose too uncertain: zero
    STALE = "stale"  # a camera (or the IMU) silent: zero
    ESTOP = "estop"  # the emergency stop is latched: zero until reset


# The states whose zero command is a protective stop (``SafetyVerdict.protective``), by their names on
# /lrm/safety/state, which the bases read.
PROTECTIVE = ("stop", "drop", "estop", "stale", "lost")


@dataclass(frozen=True)
class ObstacleBand(ClearanceBand):
    """Which depth returns are obstacle points (the clearance band ``dynamic_layer`` counts by), pooled,
    how blind a camera may be, and how long points out of view are kept."""

    # Points are pooled on this grid (with their counts) so that a 640 x 480 frame costs the checks what
    # its footprint on the ground does, not what its pixel count does.
    point_spacing: float = setting(0.05, "obstacle points are pooled on a grid of this spacing", "m")
    # Something nearer than min_range, a covered lens or a blinding light gives no return at all: that is
    # no clear way. A forward camera over open ground has most of its lower half on the ground.
    min_valid_fraction: float = setting(0.1, "a frame whose back-projection gives fewer usable (finite, "
                                             "in range) points than this share of its pixels is a blind "
                                             "camera (stale)", "0..1")
    # The cameras face forward: a person who walks out of view beside the chair is still there. Points no
    # camera can see now are kept this long where they were last seen (odometry carries them).
    memory: float = setting(1.0, "obstacle points out of every camera's view are kept this long", "s")
    # Issue 36: the ground dropping away ahead (camera.drop_edges), from the same raw depth.
    drop: DropBand = nested(DropBand)

    def validate(self) -> None:
        super().validate()
        self.drop.validate()
        if not self.point_spacing > 0.0:
            raise ValueError(f"point_spacing must be positive, got {self.point_spacing}")
        if not 0.0 <= self.min_valid_fraction < 1.0:
            raise ValueError(f"min_valid_fraction must be in [0, 1), got {self.min_valid_fraction}")
        if self.memory < 0.0:
            raise ValueError(f"memory must not be negative, got {self.memory}")


@dataclass(frozen=True)
class SafetyZones:
    """The zones around the chair's outline and the approach rule (Nav2 collision_monitor's stop,
    slowdown and approach)."""

    footprint: tuple[float, ...] = setting(Q500M_OUTLINE, "the chair's outline [length, width] or [length, "
                                                          "width, x_offset] on base_link, as the controller has it",
                                           "m")
    limits: ZoneLimits = nested(ZoneLimits)
    # At the envelope's 0.8 m/s the approach rule looks 1.2 m ahead; points beyond this cannot matter.
    watch_distance: float = setting(3.0, "obstacle points farther than this from the outline are not kept", "m")
    min_points: int = setting(5, "obstacle points a zone needs before it acts (one noisy pixel is not a person)")

    def validate(self) -> None:
        if len(self.footprint) not in (2, 3) or min(self.footprint[:2]) <= 0.0:
            raise ValueError(f"footprint must be [length, width] or [length, width, x_offset], got "
                             f"{list(self.footprint)}")
        self.limits.validate()
        if self.min_points < 1:
            raise ValueError(f"min_points must be at least 1, got {self.min_points}")
        if self.watch_distance < self.slowdown_distance:
            raise ValueError(f"watch_distance ({self.watch_distance}) must not be below slowdown_distance "
                             f"({self.slowdown_distance})")

    # The limits read as the zones' own (zones.stop_distance): the monitor's rules name them so.
    stop_distance = property(lambda self: self.limits.stop_distance)
    slowdown_distance = property(lambda self: self.limits.slowdown_distance)
    slowdown_speed = property(lambda self: self.limits.slowdown_speed)
    time_to_collision = property(lambda self: self.limits.time_to_collision)

    @property
    def outline(self) -> tuple[float, float, float]:
        """(length, width, x_offset) of the outline on base_link."""
        length, width, *offset = self.footprint
        return length, width, offset[0] if offset else 0.0


@dataclass(frozen=True)
class SafetySettings:
    """The monitor's rules and what it reads (the cameras as the layers have them, odometry, the IMU)."""

    rig: CameraRig = nested(CameraRig)
    band: ObstacleBand = nested(ObstacleBand)
    zones: SafetyZones = nested(SafetyZones)
    tilt: TiltLimits = nested(TiltLimits)
    # The base's envelope, the same parameters as q500m_base's (config/q500m_envelope.yaml sets both): every
    # command is clamped to it before any rule, so the monitor judges the motion the chair will make; and
    # the chair cannot stop at once: it runs on for the reaction time, then brakes at emergency_decel (a
    # turn at max_yaw_accel).
    envelope: Envelope = nested(Envelope)
    reaction_time: float = setting(0.15, "from a stop decided here to the base braking (a cycle and DDS)", "s")
    source_timeout: float = setting(0.5, "a camera (or the IMU) silent this long stops the chair", "s")
    odom_timeout: float = setting(0.5, "no /odom this long stops the chair", "s")
    pose_timeout: float = setting(0.5, "no pose on pose_topic (the localiser's) this long stops the chair", "s")
    max_pose_variance: float = setting(1.0, "a pose variance (x + y, from pose_topic's covariance) above this "
                                            "is lost localisation", "m^2")

    def validate(self) -> None:
        if not (self.source_timeout > 0.0 and self.odom_timeout > 0.0 and self.pose_timeout > 0.0
                and self.max_pose_variance > 0.0):
            raise ValueError("source_timeout, odom_timeout, pose_timeout and max_pose_variance must be positive")
        self.envelope.validate()
        if not self.envelope.max_yaw_accel > 0.0 or self.reaction_time < 0.0:
            raise ValueError("max_yaw_accel must be positive and reaction_time not negative")


@dataclass(frozen=True)
class SafetyVerdict:
    """What may reach the wheels: the command (v m/s, w rad/s), the rule that shaped it and why, the nearest
    obstacle point's distance from the outline (m, inf when none) and output / input speed."""

    v: float
    w: float
    state: SafetyState
    reason: str
    nearest_m: float
    scale: float

    @property
    def protective(self) -> bool:
        """Whether this is a protective stop: the command zeroed by a stopping rule, which the base brakes
        for at emergency_decel (ISO 13482's protective stop) rather than with the ride's jerk limit."""
        # A stop that lets a motion away through (a back-off, a turn) is not braked: it must happen.
        return self.state.value in PROTECTIVE and self.v == 0.0 and self.w == 0.0

    def as_status(self) -> dict:
        """The ``/lrm/safety/state`` JSON object (``protective``: beyond INTERFACES.md, what the bases read)."""
        nearest = round(self.nearest_m, 3) if math.isfinite(self.nearest_m) else None
        return {"state": self.state.value, "nearest_m": nearest, "scale": round(self.scale, 3),
                "reason": self.reason, "protective": self.protective}


class ProtectiveStops:
    """The protective stops begun in a stream of the monitor's verdicts (``SafetyVerdict.protective``, or
    ``protective`` in ``/lrm/safety/state``), counted as the study, the demo, the soak and the console count
    them, with when each was under way (for the ride's jerk away from them)."""

    # A stop begun slower than this (m/s, rad/s) is braked from rest: nothing the patient feels.
    STILL = 0.05

    def __init__(self, keep_spans: bool = True):
        self.count = 0
        self.braked = 0  # of them, begun with the chair moving (a speed given, faster than STILL)
        self.keep_spans = keep_spans  # False where only the count is wanted (a console that runs for weeks)
        self._spans: list = []
        self._since = None  # when the stop under way began

    def update(self, t: float, protective: bool, speed: tuple = (0.0, 0.0)) -> bool:
        """The monitor's verdict at ``t`` with the chair's (forward, yaw) ``speed``; True when it begins a
        protective stop."""
        if protective and self._since is None:
            self._since = t
            self.count += 1
            # A speed not known (NaN) is taken as moving: the stop may have been felt.
            self.braked += int(not all(math.isfinite(x) and abs(x) <= self.STILL for x in speed))
            return True
        if not protective and self._since is not None:
            if self.keep_spans:
                self._spans.append((self._since, t))
            self._since = None
        return False

    def update_status(self, t: float, status: dict, speed: tuple = (0.0, 0.0)) -> bool:
        """As ``update``, from a ``/lrm/safety/state`` object (its ``protective``; by its state where a
        monitor does not say)."""
        flag = status.get("protective")
        return self.update(t, flag if isinstance(flag, bool) else status.get("state") in PROTECTIVE, speed)

    def spans(self, now: float) -> list:
        """(begin, end) of every stop so far, one still under way ending at ``now``."""
        return self._spans + ([(self._since, now)] if self._since is not None else [])


@dataclass
class _Scan:
    """One camera's newest obstacle points on base_link as it stood when the frame was taken."""

    stamp: float  # s, when it arrived (the monitor's clock)
    blind: bool  # too few valid returns to see anything
    xy: np.ndarray  # (n, 2) pooled points
    counts: np.ndarray  # (n,) depth returns behind each pooled point
    pose: tuple | None  # the chair's (x, y, yaw) then, to carry the points to where it is now
    drop_xy: np.ndarray = None  # (m, 2) pooled drop-off points (the edge and the unseen ground past it)
    drop_counts: np.ndarray = None


def _to_world(xy: np.ndarray, pose) -> np.ndarray:
    """Points on base_link with the chair at ``pose`` (x, y, yaw) in the world."""
    x0, y0, yaw0 = pose
    c, s = math.cos(yaw0), math.sin(yaw0)
    return np.stack([x0 + c * xy[:, 0] - s * xy[:, 1], y0 + s * xy[:, 0] + c * xy[:, 1]], axis=1)


def outline_distance(xy: np.ndarray, outline: tuple[float, float, float]) -> np.ndarray:
    """Distance (m) of points ``xy`` (..., 2) on base_link from the rectangle ``outline`` (0 inside)."""
    length, width, x_offset = outline
    dx = np.maximum(np.abs(xy[..., 0] - x_offset) - length / 2.0, 0.0)
    dy = np.maximum(np.abs(xy[..., 1]) - width / 2.0, 0.0)
    return np.hypot(dx, dy)


def poses_along(v: float, w: float, times: np.ndarray) -> np.ndarray:
    """(len(times), 3) unicycle poses (x, y, yaw) from the origin at constant (v, w) after ``times`` s."""
    yaw = w * times
    if abs(w) < 1e-6:
        return np.stack([v * times, np.zeros_like(times), yaw], axis=1)
    radius = v / w
    return np.stack([radius * np.sin(yaw), radius * (1.0 - np.cos(yaw)), yaw], axis=1)


def in_frame(xy: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Points ``xy`` (n, 2) expressed in each frame of ``poses`` (k, 3): (k, n, 2)."""
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    dx, dy = xy[None, :, 0] - poses[:, 0:1], xy[None, :, 1] - poses[:, 1:2]
    return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=2)


class SafetyMonitor:
    """Checks each command against the newest depth, odometry and IMU and the emergency stop.

    Feed it ``add_depth`` (per camera frame), ``set_odometry``, ``set_tilt`` (with an IMU), ``set_estop``;
    ``check(v, w, now)`` gives the ``SafetyVerdict``. Times are seconds of one clock.
    """

    # The approach rule moves the outline along the command in steps of this (s).
    APPROACH_STEP = 0.1
    # A motion away in the stop zone is judged by where the outline is after this much of it (s), at least
    # twice the reaction time (see _stop_zone_limits).
    TURN_LOOKAHEAD = 0.3
    # Faster than slowdown_speed by more than this within slowdown_distance: a protective stop (m/s).
    OVERSPEED = 0.1

    def __init__(self, settings: SafetySettings, use_imu: bool = False):
        settings.validate()
        self.settings = settings
        self.cameras = rig_cameras(settings.rig)
        self.use_imu = use_imu
        self.scans: dict[str, _Scan] = {}
        self.remembered: deque = deque()  # (stamp, world xy, counts) of past frames, for out-of-view points
        # Drop-off edges in the monitor's own frame, pooled, with how many pairs of returns found each: an
        # edge the chair stops at passes under the cameras' view and stays where it was (a person walks
        # away; an edge does not), so it is kept until a frame sees level ground at its place and no edge
        # there (no depth proves nothing), or the chair is watch_distance away from it.
        self.drop_map = (np.zeros((0, 2)), np.zeros(0, np.int64))
        self.views: dict[str, tuple] = {}  # per camera: (x, y, yaw on base_link, half hfov) of its last frame
        self.odometry: tuple | None = None  # (stamp, (x, y, yaw) in the monitor's own frame)
        self.localization: tuple | None = None  # (stamp, position variance) of the localiser's newest pose
        self._raw_pose: tuple | None = None  # (stamp, (x, y, yaw)) as the newest odometry gave it
        self._allowance = [0.0, 0.0]  # how far (m, rad) the odometry may still move the chair now
        self.lean: tuple | None = None  # (stamp, roll, pitch) in rad
        self.estop_latched = False
        self.estop_input = False
        self.velocity = (0.0, 0.0)  # the chair's measured (v, w)
        self._nearest: tuple | None = None  # (stamp, nearest obstacle distance) of the last check
        # (stamp, world point, distance) of the nearest obstacle point when it last moved, and the closing
        # speed measured then with its stamp (_note_closing).
        self._nearest_moved: tuple | None = None
        self._last_rate: tuple = (-math.inf, 0.0)
        self.closing = 0.0  # how fast the nearest obstacle comes nearer beyond the chair's own speed (m/s)
        self._outline = settings.zones.outline
        self._ground_angle = math.radians(settings.band.max_ground_angle_deg)

    # Inputs -------------------------------------------------------------------------------------------
    def add_depth(self, ns: str, depth_m: np.ndarray, intrinsics: Intrinsics, now: float,
                  pose: tuple | None = None) -> int:
        """Camera ``ns``'s depth frame (metres; 0, NaN, inf: no return) taken with the chair at ``pose``
        (x, y, yaw in the monitor's own frame, ``pose`` / ``in_own_frame``; None: where it is now); returns
        how many obstacle points it holds."""
        band = self.settings.band
        proj = self.cameras[ns].back_project(depth_m, intrinsics, Pose3.planar(0.0, 0.0, 0.0), band.depth,
                                             self._ground_angle)
        # A camera sees through usable points, not through depth readings: intrinsics that back-project
        # every reading to NaN (a focal length that is 0 in float32) are a blind camera, not open floor.
        usable = np.isfinite(proj.x) & np.isfinite(proj.y) & np.isfinite(proj.height)
        keep = usable & (proj.height >= band.z_min) & (proj.height <= band.z_max) & proj.steep
        xy, counts = self._pooled(proj.x[keep], proj.y[keep])
        # The edges alone (reach 0), one point per pair of returns: min_points counts pairs, so one flying
        # pixel cannot fill the stop zone.
        drop_x, drop_y = drop_edges(proj, band.drop, band.z_min, band.point_spacing,
                                     float(self.cameras[ns].mount.translation[2]), reach=0.0)
        fine = np.isfinite(drop_x) & np.isfinite(drop_y)
        drop_xy, drop_counts = self._pooled(drop_x[fine], drop_y[fine])
        level = usable & (np.abs(proj.height) <= band.drop.max_drop) & ~proj.steep
        blind = int(usable.sum()) < band.min_valid_fraction * depth_m.size
        previous = self.scans.get(ns)
        if previous is not None and previous.pose is not None and len(previous.xy):
            self.remembered.append((previous.stamp, _to_world(previous.xy, previous.pose), previous.counts))
        while self.remembered and now - self.remembered[0][0] > band.memory:
            self.remembered.popleft()
        mount = self.cameras[ns].mount
        yaw = math.atan2(mount.rotation[1, 0], mount.rotation[0, 0])
        self.views[ns] = (float(mount.translation[0]), float(mount.translation[1]), yaw,
                          math.atan2(intrinsics.width / 2.0, intrinsics.fx), self._nearest_seen(mount, intrinsics))
        if pose is not None:
            self._remember_drops(drop_xy, drop_counts, pose, self._cell_counts(proj.x[level], proj.y[level]),
                                 self._cell_counts(drop_x[fine], drop_y[fine]), mount.translation[:2])
        self.scans[ns] = _Scan(now, blind, xy, counts, pose, drop_xy, drop_counts)
        return int(keep.sum())

    # How far past a remembered edge (away from the camera) a frame must see level ground to forget it (m):
    # the edge point itself lies on the rim, which is level ground.
    PAST_EDGE = 0.1

    def _remember_drops(self, xy: np.ndarray, counts: np.ndarray, pose, level: np.ndarray,
                        edges: np.ndarray, camera_xy) -> None:
        """Fold one frame's drop-off points (base_link at ``pose``) into the drop map, pooled on
        point_spacing. A remembered edge is forgotten where this frame, from the camera at ``camera_xy``,
        saw at least min_points returns of level ground just past it (``level``, per cell of the pooling
        grid, as ``edges``) and no edge there: where it saw nothing past it (no depth, the lower ground, a
        person in the way, out of view) it is kept."""
        world, weights = self.drop_map
        if len(world):
            here = in_frame(world, np.array([pose]))[0]
            outward = here - np.asarray(camera_xy, np.float64)
            outward /= np.maximum(np.hypot(outward[:, 0], outward[:, 1]), 1e-6)[:, None]
            past = here + self.PAST_EDGE * outward
            seen_level = np.ones(len(here), bool)
            for points in (here, past):  # no edge at it now, and level ground beyond it
                flat, inside = self._cell_index(points[:, 0], points[:, 1])
                ok = np.zeros(len(here), bool)
                ok[inside] = edges[flat] == 0
                seen_level &= ok
            flat, inside = self._cell_index(past[:, 0], past[:, 1])
            beyond = np.zeros(len(here), bool)
            beyond[inside] = level[flat] >= self.settings.zones.min_points
            seen_level &= beyond
            keep = ~seen_level & (outline_distance(here, self._outline) <= self.settings.zones.watch_distance)
            world, weights = world[keep], weights[keep]
        if len(xy):
            world = np.concatenate([world, _to_world(xy, pose)])
            weights = np.concatenate([weights, counts])
        if len(world):
            keys = np.floor(world / self.settings.band.point_spacing).astype(np.int64)
            _, inverse = np.unique(keys[:, 0] * (1 << 32) + keys[:, 1], return_inverse=True)
            inverse = inverse.reshape(-1)
            n = int(inverse.max()) + 1
            members = np.bincount(inverse, minlength=n)
            pooled = np.zeros(n, np.int64)
            np.maximum.at(pooled, inverse, weights)  # the most one frame saw there, not a sum that grows
            world = np.stack([np.bincount(inverse, world[:, 0], n) / members,
                              np.bincount(inverse, world[:, 1], n) / members], axis=1)
            weights = pooled
        self.drop_map = (world, weights)

    def _cell_index(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(flat cell, inside) of base_link points in the pooling grid: point_spacing cells reaching
        watch_distance round the outline."""
        length, width, x_offset = self._outline
        reach = self.settings.zones.watch_distance
        spacing = self.settings.band.point_spacing
        x0, y0 = x_offset - length / 2.0 - reach, -width / 2.0 - reach
        cols, rows = self._grid_shape
        with np.errstate(invalid="ignore"):
            u = np.floor((np.asarray(x, np.float64) - x0) / spacing)
            v = np.floor((np.asarray(y, np.float64) - y0) / spacing)
        inside = (u >= 0) & (u < cols) & (v >= 0) & (v < rows)  # NaN is not inside
        return (v[inside] * cols + u[inside]).astype(np.int64), inside

    @property
    def _grid_shape(self) -> tuple[int, int]:
        length, width, _ = self._outline
        reach, spacing = self.settings.zones.watch_distance, self.settings.band.point_spacing
        return int(math.ceil((length + 2.0 * reach) / spacing)), int(math.ceil((width + 2.0 * reach) / spacing))

    def _cell_counts(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """How many of the base_link points fall in each cell of the pooling grid (flat)."""
        cols, rows = self._grid_shape
        return np.bincount(self._cell_index(x, y)[0], minlength=rows * cols)

    def _pooled(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Obstacle points within watch_distance of the outline, pooled on a grid of point_spacing: each
        occupied grid cell once, at the mean of its points, with how many fell in it (one bincount pass)."""
        cols, rows = self._grid_shape
        flat, inside = self._cell_index(x, y)
        counts = np.bincount(flat, minlength=rows * cols)
        occupied = np.flatnonzero(counts)
        sums_x = np.bincount(flat, np.asarray(x, np.float64)[inside], minlength=rows * cols)[occupied]
        sums_y = np.bincount(flat, np.asarray(y, np.float64)[inside], minlength=rows * cols)[occupied]
        counts = counts[occupied]
        return np.stack([sums_x / counts, sums_y / counts], axis=1), counts

    # Odometry that moves the chair faster than twice the envelope allows has jumped: a visual odometry that
    # lost track, a driver's bug, an attacker. The monitor only ever needs how far the chair moved since a
    # frame, so it keeps a frame of its own that takes each step of the odometry but not its jumps. The
    # steps are paid from an allowance that fills at twice the envelope's speed and yaw rate, up to half
    # odom_timeout of it (so the motion of a gap the monitor itself accepts, once messages come bunched at
    # twice the envelope, is carried), so that a flood of small steps is a jump too.

    def set_localization(self, now: float, variance: float) -> None:
        """The localiser's word at ``now``: the position variance (x + y, m^2; NaN or negative: unknown) of the
        chair's pose in the map, for the lost rule."""
        variance = float(variance)
        self.localization = (now, variance if math.isfinite(variance) and variance >= 0.0 else math.inf)

    def set_odometry(self, now: float, pose: tuple, variance: float | None = None, velocity=(0.0, 0.0)) -> bool:
        """The chair's odometry at ``now``: its pose (x, y, yaw in the odometry's frame) and its measured
        velocity (v, w); with ``variance``, also the localiser's word (``set_localization``), where the
        odometry is the pose (in one process). Returns False when the pose jumped farther than the chair can
        move since the last one: the jump is not carried into the points (they stay where the chair saw
        them), as if the chair had stood still; the next pose moves on from the new one."""
        raw = tuple(float(c) for c in pose)
        if variance is not None:
            self.set_localization(now, variance)
        rates = self.settings.envelope.jump_rates()
        moved, smooth = (0.0, 0.0, 0.0), True
        if self._raw_pose is not None:
            then, before = self._raw_pose
            step = between2(before, raw)
            need = (math.hypot(step[0], step[1]), abs(step[2]))
            dt = max(0.0, now - then)
            burst = self.settings.odom_timeout / 2.0
            room = [min(rate * burst, left + rate * dt) for rate, left in zip(rates, self._allowance)]
            smooth = need[0] <= room[0] and need[1] <= room[1]
            if smooth:
                moved = step
                room = [left - used for left, used in zip(room, need)]
            self._allowance = room
        self._raw_pose = (now, raw)
        local = raw if self.odometry is None else compose2(self.odometry[1], moved)
        self.odometry = (now, local)
        self.velocity = (float(velocity[0]), float(velocity[1]))
        return smooth

    @property
    def pose(self) -> tuple | None:
        """The chair's (x, y, yaw) in the monitor's own odometry frame: the odometry's, less its jumps."""
        return None if self.odometry is None else self.odometry[1]

    def in_own_frame(self, pose) -> tuple:
        """A pose (x, y, yaw) as the odometry gives it (since its newest jump) in the monitor's own frame, to
        place a frame taken there (``add_depth``'s ``pose``)."""
        if self._raw_pose is None:
            return tuple(float(c) for c in pose)
        return compose2(self.odometry[1], between2(self._raw_pose[1], tuple(float(c) for c in pose)))

    def set_tilt(self, now: float, roll: float, pitch: float) -> None:
        self.lean = (now, float(roll), float(pitch))

    def set_estop(self, engaged: bool) -> bool:
        """``/lrm/estop``: True latches the stop; False only records that the button is released. Returns
        whether the stop latched now."""
        self.estop_input = bool(engaged)
        latched_now = engaged and not self.estop_latched
        if engaged:
            self.estop_latched = True
        return latched_now

    def reset_estop(self) -> tuple[bool, str]:
        """``/lrm/estop/reset``: clears the latch, unless the stop is still held."""
        if self.estop_input:
            return False, "refused: /lrm/estop is still true"
        was = self.estop_latched
        self.estop_latched = False
        return True, "emergency stop cleared" if was else "no emergency stop was latched"

    # The points -----------------------------------------------------------------------------------------
    def points(self, drops: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Every camera's obstacle points (``drops``: drop-off points) on base_link where the chair is now
        (carried by odometry from where it was at each frame), with their counts."""
        now_pose = self.odometry[1] if self.odometry is not None else None
        parts, counts = [], []
        if drops:
            # The drop map holds every frame taken with a pose; a frame without one is where the chair is.
            parts += [scan.drop_xy for scan in self.scans.values() if scan.pose is None]
            counts += [scan.drop_counts for scan in self.scans.values() if scan.pose is None]
            if now_pose is not None and len(self.drop_map[0]):
                parts.append(in_frame(self.drop_map[0], np.array([now_pose]))[0])
                counts.append(self.drop_map[1])
        for scan in ([] if drops else self.scans.values()):
            xy = scan.xy
            if scan.pose is not None and now_pose is not None and len(xy):
                xy = in_frame(_to_world(xy, scan.pose), np.array([now_pose]))[0]
            parts.append(xy)
            counts.append(scan.counts)
        if now_pose is not None and not drops:
            for _, world, weights in self.remembered:
                xy = in_frame(world, np.array([now_pose]))[0]
                unseen = ~self._in_view(xy)  # what a camera sees now, its newest frame says
                parts.append(xy[unseen])
                counts.append(weights[unseen])
        if not parts:
            return np.zeros((0, 2)), np.zeros(0, np.int64)
        return np.concatenate(parts), np.concatenate(counts)

    def _in_view(self, xy: np.ndarray) -> np.ndarray:
        """Whether each point (base_link) is inside some camera's field of view, within range: inside its
        horizontal field and far enough out that the bottom of its vertical field reaches the band's foot."""
        depth = self.settings.band.depth
        seen = np.zeros(len(xy), bool)
        for cx, cy, yaw, half, nearest in self.views.values():
            dx, dy = xy[:, 0] - cx, xy[:, 1] - cy
            bearing = np.abs(wrap_angle(np.arctan2(dy, dx) - yaw))
            distance = np.hypot(dx, dy)
            seen |= (bearing <= half) & (distance >= max(depth.min_range, nearest)) & (distance <= depth.max_range)
        return seen

    def _nearest_seen(self, mount: Pose3, intrinsics: Intrinsics) -> float:
        """How far out (m, along the ground from the camera) the lowest row of its image reaches the foot of
        the clearance band: an obstacle nearer than that, under the view, is not seen, so not forgotten."""
        pitch_down = math.asin(max(-1.0, min(1.0, -float(mount.rotation[2, 0]))))  # of the optical axis
        lowest = pitch_down + math.atan2(intrinsics.height / 2.0, intrinsics.fy)  # below the horizontal
        drop = float(mount.translation[2]) - self.settings.band.z_min
        if drop <= 0.0 or lowest >= math.pi / 2:
            return 0.0
        return math.inf if lowest <= 0.0 else drop / math.tan(lowest)

    # The rules --------------------------------------------------------------------------------------------
    def _blocked(self, now: float) -> tuple[SafetyState, str] | None:
        """The rule, if any, that stops the chair whatever the command: estop, silent sources, localisation."""
        s = self.settings
        if self.estop_latched:
            held = "held" if self.estop_input else "released, waiting for /lrm/estop/reset"
            return SafetyState.ESTOP, f"emergency stop latched ({held})"
        for ns in self.cameras:
            scan = self.scans.get(ns)
            if scan is None:
                return SafetyState.STALE, f"no depth from {ns} yet"
            if now - scan.stamp > s.source_timeout:
                return SafetyState.STALE, f"no depth from {ns} for over source_timeout {s.source_timeout} s"
            if scan.blind:
                return SafetyState.STALE, (f"{ns} is blind: under min_valid_fraction "
                                           f"{s.band.min_valid_fraction} of its pixels return depth")
        if self.use_imu:
            if self.lean is None:
                return SafetyState.STALE, "no IMU message yet"
            if now - self.lean[0] > s.source_timeout:
                return SafetyState.STALE, f"no IMU message for over source_timeout {s.source_timeout} s"
        if self.odometry is None:
            return SafetyState.LOST, "no /odom yet"
        if now - self.odometry[0] > s.odom_timeout:
            return SafetyState.LOST, f"no /odom for over odom_timeout {s.odom_timeout} s"
        if self.localization is None:
            return SafetyState.LOST, "no pose from the localiser yet"
        if now - self.localization[0] > s.pose_timeout:
            return SafetyState.LOST, f"no pose from the localiser for over pose_timeout {s.pose_timeout} s"
        if self.localization[1] > s.max_pose_variance:
            return SafetyState.LOST, f"pose variance above max_pose_variance {s.max_pose_variance} m^2"
        return None

    def check(self, v: float, w: float, now: float) -> SafetyVerdict:
        """The command (v m/s, w rad/s) as it may reach the wheels now."""
        if not (math.isfinite(v) and math.isfinite(w)):
            return SafetyVerdict(0.0, 0.0, SafetyState.STOP, "command with NaN or infinite values", math.inf, 0.0)
        asked = (v, w)
        # The rules judge the motion the chair will make: the base clamps to its envelope, so clamp first
        # (20 m/s checked as 20 m/s would have its samples jump over a wall the 0.8 m/s it becomes meets).
        v, w = self.settings.envelope.clamp(v, w)
        verdict = self._judge(v, w, now)
        if (v, w) == asked:
            return verdict
        return dataclasses.replace(verdict, reason=f"{verdict.reason} (command ({asked[0]:.3g}, {asked[1]:.3g}) "
                                                   f"clamped to the envelope)",
                                   scale=_scale(*asked, verdict.v, verdict.w))

    def _judge(self, v: float, w: float, now: float) -> SafetyVerdict:
        """The rules on a command within the envelope."""
        xy, counts = self.points()
        distance = outline_distance(xy, self._outline)
        at = int(np.argmin(distance)) if len(distance) else None  # one pass gives the distance and the point
        nearest = float(distance[at]) if at is not None else math.inf
        self._note_closing(now, nearest, xy[at] if at is not None else None)
        blocked = self._blocked(now)
        if blocked is not None:
            return SafetyVerdict(0.0, 0.0, *blocked, nearest, 0.0)
        zones = self.settings.zones
        need = zones.min_points
        # Drop-offs (Issue 36) are judged as obstacles are, in a state of their own; an edge does not come
        # at the chair, so no closing speed is added to the room it keeps from one.
        drop_xy, drop_counts = self.points(drops=True)
        drop_distance = outline_distance(drop_xy, self._outline)
        drop_nearest = float(drop_distance.min()) if len(drop_distance) else math.inf
        if self._cannot_stop_short(xy, counts):
            return SafetyVerdict(0.0, 0.0, SafetyState.STOP, "cannot stop short of an obstacle at this speed: "
                                 "braking", nearest, 0.0)
        if self._cannot_stop_short(drop_xy, drop_counts, closing=0.0):
            return SafetyVerdict(0.0, 0.0, SafetyState.DROP, "cannot stop short of a drop-off at this speed: "
                                 "braking", drop_nearest, 0.0)
        for weights, far, state, what in ((counts, distance, SafetyState.STOP, "obstacle"),
                                          (drop_counts, drop_distance, SafetyState.DROP, "drop-off edge")):
            if weights[far <= zones.stop_distance].sum() >= need:
                # The way away must keep clear of both: backing off a person must not back over an edge.
                v_out, w_out, why = self._away(np.concatenate([xy, drop_xy]), np.concatenate([distance, drop_distance]),
                                               v, w)
                return SafetyVerdict(v_out, w_out, state, f"{what} within stop_distance {zones.stop_distance} m: "
                                     f"{why}", drop_nearest if state is SafetyState.DROP else nearest,
                                     _scale(v, w, v_out, w_out))
        limits: list[tuple[float, SafetyState, str]] = []  # (speed factor, state, reason)

        def held_to(speed: float) -> float:
            return 1.0 if abs(v) <= speed else speed / abs(v)

        slow = held_to(zones.slowdown_speed)
        if self.use_imu and self.lean is not None:
            lean = math.degrees(max(abs(self.lean[1]), abs(self.lean[2])))
            if lean > self.settings.tilt.max_tilt_deg:
                limits.append((0.0 if v > 0.0 else slow, SafetyState.TILT,
                               f"leaning over max_tilt_deg {self.settings.tilt.max_tilt_deg}: no forward speed"))
            elif lean > self.settings.tilt.slow_tilt_deg:
                limits.append((slow, SafetyState.SLOWDOWN,
                               f"leaning over slow_tilt_deg {self.settings.tilt.slow_tilt_deg}: slow"))
        factor = self._approach_factor(xy, counts, v, w)
        if factor < 1.0:
            limits.append((factor, SafetyState.APPROACH,
                           f"would reach an obstacle within {zones.time_to_collision:.1f} s: slowed"))
        factor = self._approach_factor(drop_xy, drop_counts, v, w)
        if factor < 1.0:
            limits.append((factor, SafetyState.APPROACH,
                           f"would reach a drop-off within {zones.time_to_collision:.1f} s: slowed"))
        if drop_counts[drop_distance <= zones.slowdown_distance].sum() >= need:
            limits.append((slow, SafetyState.SLOWDOWN,
                           f"drop-off within slowdown_distance {zones.slowdown_distance} m: slow"))
        in_slowdown = distance <= zones.slowdown_distance
        if counts[in_slowdown].sum() >= need:
            if abs(self.velocity[0]) > zones.slowdown_speed + self.OVERSPEED and \
                    counts[in_slowdown & self._ahead(xy, self.velocity[0])].sum() >= need:
                # Near an obstacle and faster than allowed there: the base's comfortable deceleration would
                # carry the chair on for a metre (a person walking at it closes the rest). Brake hard now.
                return SafetyVerdict(0.0, 0.0, SafetyState.STOP,
                                     f"faster than slowdown_speed {zones.slowdown_speed} m/s within slowdown_distance "
                                     f"{zones.slowdown_distance} m: braking", nearest, 0.0)
            limits.append((slow, SafetyState.SLOWDOWN,
                           f"obstacle within slowdown_distance {zones.slowdown_distance} m: slow"))
        if v < 0.0:  # the cameras face forward: the way back is not seen
            limits.append((slow, SafetyState.SLOWDOWN, "reversing where no camera sees: slow"))
        if not limits:
            return SafetyVerdict(v, w, SafetyState.CLEAR, "clear", nearest, 1.0)
        factor = min(f for f, _, _ in limits)
        state, reason = max(((s, r) for _, s, r in limits), key=lambda sr: _RESTRICTION[sr[0]])
        return SafetyVerdict(v * factor, w * factor, state, reason, nearest, _scale(v, w, v * factor, w * factor))

    # The speed at which something may come at the chair of its own (a person walking: ISO 13855's 1.6 m/s),
    # the most the closing estimate is taken to be, and how fast it forgets.
    MAX_CLOSING = 1.6  # m/s
    CLOSING_HALF_LIFE = 0.3  # s
    # The nearest point moving less than this in the world between checks is the same point: no news of
    # anything coming (m); a closing measured faster than JUMP_CLOSING is a nearer thing come into view
    # (a jamb as the chair turns), not one walking at it (m/s); two measurements agree only this close in
    # time (s).
    POINT_STILL = 0.02
    JUMP_CLOSING = 2.0 * MAX_CLOSING
    CLOSING_PAIR = 0.5

    def _note_closing(self, now: float, nearest: float, point=None) -> None:
        """Estimate how fast the nearest obstacle approaches beyond the chair's own speed (a person walking at
        it), from how fast its distance falls between the frames that move it; it decays when nothing comes.

        Only a nearest point that moved in the world is news (between frames the points stand where odometry
        carries them), and a closing counts once two such measurements within CLOSING_PAIR s agree: a nearer
        point that merely came into view (a jamb as the chair turns or a side camera's first frame) is one
        jump, which read as a person at 1.6 m/s had stopped the chair at every door."""
        previous = self._nearest
        if previous is not None and 0.0 <= now - previous[0] <= 1e-3:
            return  # a second check at the same moment: keep the earlier one to measure from
        self._nearest = (now, nearest)
        world = None
        if point is not None and math.isfinite(nearest):
            pose = self.odometry[1] if self.odometry is not None else (0.0, 0.0, 0.0)
            world = _to_world(np.asarray(point, dtype=np.float64).reshape(1, 2), pose)[0]
        if previous is None or now < previous[0] or world is None or not math.isfinite(previous[1]):
            # The first look, a clock gone back (a replay started again) or nothing near: start again,
            # measuring from what is seen now, so that the next frame that moves it gives the first rate.
            self.closing, self._last_rate = 0.0, (-math.inf, 0.0)
            self._nearest_moved = None if world is None else (now, world, nearest)
            return
        self.closing = min(self.MAX_CLOSING, self.closing * 0.5 ** ((now - previous[0]) / self.CLOSING_HALF_LIFE))
        moved = self._nearest_moved
        if moved is not None and math.hypot(*(world - moved[1])) <= self.POINT_STILL:
            return  # the same point where it was: nothing new
        self._nearest_moved = (now, world, nearest)
        if moved is None or not 0.0 < now - moved[0] <= self.CLOSING_PAIR:
            return  # still for long: how fast it comes now is measured from here
        rate = (moved[2] - nearest) / (now - moved[0]) - abs(self.velocity[0])
        if rate > self.JUMP_CLOSING:
            rate = 0.0  # no one walks that fast: something nearer came into view
        then, before = self._last_rate
        self._last_rate = (now, rate)
        agreed = min(rate, before) if now - then <= self.CLOSING_PAIR else 0.0
        self.closing = min(self.MAX_CLOSING, max(agreed, self.closing, 0.0))

    def _ahead(self, xy: np.ndarray, v: float) -> np.ndarray:
        """The points in the lane the outline sweeps (its width and the stop zone's either side) before its
        leading edge in the direction of travel ``v``: a wall beside the chair is passed, not run into."""
        length, width, x_offset = self._outline
        lane = np.abs(xy[:, 1]) <= width / 2.0 + self.settings.zones.stop_distance
        if v >= 0.0:
            return lane & (xy[:, 0] > x_offset + length / 2.0)
        return lane & (xy[:, 0] < x_offset - length / 2.0)

    def _away(self, xy, distance, v: float, w: float) -> tuple[float, float, str]:
        """In the stop zone only a motion that takes the outline away from what is this near passes, slowly:
        backing off a person pressed against the front or an edge, or a turn away from a jamb. Anything
        else would hold the chair and whoever is in front of it in each other's way for good."""
        v_most, w_most = self._stop_zone_limits()
        v_away = max(-v_most, min(v_most, v))
        w_away = max(-w_most, min(w_most, w))
        if v_away and self._moves_away(xy, distance, v_away, w_away):
            return v_away, w_away, "backing away" if v_away < 0.0 else "moving away"
        if w_away and self._moves_away(xy, distance, 0.0, w_away):
            return 0.0, w_away, "turning in place away"
        return 0.0, 0.0, "stopped"

    def _cannot_stop_short(self, xy, counts, closing: float | None = None) -> bool:
        """Speed and separation (ISO 13482): whether the outline, running on at the chair's measured velocity
        for the reaction time and then braking at emergency_decel, comes within stop_distance of
        ``min_points`` obstacle points. The command does not move the chair at once: the base's limits
        (and its comfort) take it there over a while, and the chair is where its speed takes it."""
        v, w = self.velocity
        s = self.settings
        if not len(xy) or abs(v) < 0.05:
            return False
        stop_time = s.reaction_time + abs(v) / s.envelope.emergency_decel
        # Something coming at the chair closes the gap while it stops: keep that much more room.
        margin = s.zones.stop_distance + (self.closing if closing is None else closing) * stop_time
        times = np.linspace(0.0, stop_time, max(2, int(math.ceil(stop_time / 0.05)) + 1))[1:]
        # Distance along the way: at speed through the reaction time, then slowing evenly to rest.
        braking = np.clip(times - s.reaction_time, 0.0, None)
        travelled = (abs(v) * np.minimum(times, s.reaction_time) + abs(v) * braking
                     - 0.5 * s.envelope.emergency_decel * braking ** 2)
        equivalent = np.where(times > 0.0, travelled / times, 0.0)  # the constant speed that goes as far
        poses = np.stack([poses_along(math.copysign(e, v), w * (e / abs(v)), np.array([t]))[0]
                          for e, t in zip(equivalent, times)])
        near = outline_distance(in_frame(xy, poses), self._outline) <= margin
        return bool(((near * counts[None, :]).sum(axis=1) >= s.zones.min_points).any())

    def _approach_factor(self, xy, counts, v: float, w: float) -> float:
        """Nav2's approach: the fraction of the command at which the outline, moving along it, first meets
        ``min_points`` obstacle points no sooner than ``time_to_collision`` (1: it meets none)."""
        zones = self.settings.zones
        if not len(xy) or (v == 0.0 and w == 0.0):
            return 1.0
        step = self._approach_step(v, w)
        times = np.arange(1, int(math.ceil(zones.time_to_collision / step)) + 1) * step
        inside = outline_distance(in_frame(xy, poses_along(v, w, times)), self._outline) <= 0.0
        hits = (inside * counts[None, :]).sum(axis=1) >= zones.min_points
        if not hits.any():
            return 1.0
        first = float(times[int(np.argmax(hits))])
        # Steps before the first hit are clear: at this fraction of the speed that hit comes at the horizon.
        return max(0.0, (first - step) / zones.time_to_collision)

    def _approach_step(self, v: float, w: float) -> float:
        """The approach rule's time step (s): APPROACH_STEP, or shorter where the outline's fastest point
        (a corner, at |v| + |w| r) would move more than the stop distance between samples (point_spacing
        where stop_distance is 0), so that no sample jumps over what lies in between."""
        length, width, x_offset = self._outline
        reach = math.hypot(abs(x_offset) + length / 2.0, width / 2.0)
        gap = self.settings.zones.stop_distance or self.settings.band.point_spacing
        return min(self.APPROACH_STEP, gap / max(abs(v) + abs(w) * reach, 1e-9))

    def _lookahead(self) -> float:
        return max(self.TURN_LOOKAHEAD, 2.0 * self.settings.reaction_time)

    def _stop_zone_limits(self) -> tuple[float, float]:
        """The speed (m/s) and yaw rate (rad/s) a motion away in the stop zone is held to: slow enough that
        all the chair goes on after its command is cut (the reaction time at that rate, then braking at
        emergency_decel and max_yaw_accel) lies within the look ahead ``_moves_away`` sweeps. At the top
        yaw rate, 0.8 rad/s, a turn coasts 0.44 rad, where 0.3 s of it sweeps 0.24: a corner past a point's
        nearest passage would come back nearer after the check. Shipped values: 0.3 m/s, 0.3 rad/s."""
        s = self.settings
        spare = self._lookahead() - s.reaction_time  # rate * (reaction + rate / 2a) <= rate * lookahead
        brakes = s.envelope
        return min(s.zones.slowdown_speed, 2.0 * brakes.emergency_decel * spare), 2.0 * brakes.max_yaw_accel * spare

    def _moves_away(self, xy, distance, v: float, w: float) -> bool:
        """Whether driving at (v, w) for a moment brings the outline no nearer any point in the stop zone
        and no other point into it (swept finely: a corner passing a point comes nearest between coarse
        samples)."""
        stop = self.settings.zones.stop_distance
        lookahead = self._lookahead()
        reach = abs(v) * lookahead + stop + max(self._outline[:2])  # points a moment's sweep can meet
        # A turn in place is judged on the points already in the zone alone, as it always was; a motion that
        # travels must also bring no other point into the zone.
        watched = distance <= (reach if v else stop)
        moved = poses_along(v, w, np.linspace(0.0, lookahead, 16)[1:])
        after = outline_distance(in_frame(xy[watched], moved), self._outline)
        floor = np.minimum(distance[watched], stop)[None, :] - 1e-3
        return bool((after >= floor).all())


_RESTRICTION = {state: i for i, state in enumerate(SafetyState)}


def _scale(v_in: float, w_in: float, v_out: float, w_out: float) -> float:
    """Output / input speed (the yaw rate's ratio for a turn in place; 1 for a zero command)."""
    if abs(v_in) > 1e-9:
        return abs(v_out) / abs(v_in)
    if abs(w_in) > 1e-9:
        return abs(w_out) / abs(w_in)
    return 1.0
