"""Pinhole RGB-D cameras: intrinsics, mount extrinsics on ``base_link``, and back-projection to the world.

Frames: the camera body frame is x forward, y left, z up (REP 103), mounted at
``xyz`` / ``rpy`` on ``base_link``; its optical frame (x right, y down, z
forward, as the image is) is rotated from the body frame by a fixed rotation
that we apply here, so users give the mount as they would measure it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.compiled import jit
from lrm_nav.core.settings import CameraRig, nested, setting

# Columns: the optical x (right), y (down), z (forward) axes expressed in the body frame.
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation matrix of fixed-axis roll (x), pitch (y), yaw (z): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def rotation_quaternion(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Rotation matrix of a (normalised here) quaternion."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_rotation(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix, w >= 0 (Shepperd's method: the largest term first, stable at 180
    degrees)."""
    m = np.asarray(rotation, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    else:
        i = int(np.argmax([m[0, 0], m[1, 1], m[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-12))
        v = [0.0, 0.0, 0.0]
        v[i] = 0.25 * s
        v[j] = (m[j, i] + m[i, j]) / s
        v[k] = (m[k, i] + m[i, k]) / s
        q = (v[0], v[1], v[2], (m[k, j] - m[j, k]) / s)
    n = math.sqrt(sum(c * c for c in q))
    q = tuple(float(c / n) for c in q)
    return q if q[3] >= 0.0 else tuple(-c for c in q)


@dataclass(frozen=True)
class DepthRange:
    """The depth returns a camera layer uses: nearer or farther ones are not trusted."""

    min_range: float = setting(0.3, "nearest depth used (the Gemini 336L's minimum)", "m")
    max_range: float = setting(8.0, "farthest depth used", "m")

    def validate(self) -> None:
        if not 0.0 < self.min_range < self.max_range:
            raise ValueError(f"need 0 < min_range < max_range, got {self.min_range}, {self.max_range}")


@dataclass(frozen=True)
class ClearanceBand:
    """Which depth returns are obstacles: within the camera's range, in the chair's vertical clearance
    band above its ground plane, on a surface steeper than ground. ``dynamic_layer`` and the safety monitor
    count obstacles by the same band (their settings extend this one)."""

    depth: DepthRange = nested(DepthRange)
    z_min: float = setting(0.10, "lowest return above the chair's ground plane that is an obstacle", "m")
    z_max: float = setting(1.80, "highest return above the chair's ground plane that is an obstacle", "m")
    # Beyond INTERFACES.md: a slope patch ahead is ground, not a wall (RTAB-Map's normal segmentation).
    max_ground_angle_deg: float = setting(35.0, "surfaces rising less steeply than this are ground", "deg")

    def validate(self) -> None:
        if not self.z_max > self.z_min:
            raise ValueError(f"z_max ({self.z_max}) must exceed z_min ({self.z_min})")
        if not 0.0 < self.max_ground_angle_deg < 90.0:
            raise ValueError(f"max_ground_angle_deg must be in (0, 90), got {self.max_ground_angle_deg}")


@dataclass(frozen=True)
class DropBand:
    """Where the ground drops away (a kerb, a ditch, a raised floor's edge): a depth return farther along an
    image column that lies more than ``max_drop`` below a nearer return before it, and falls from it more
    steeply than ``max_slope_deg`` over the gap between them. The ray passed over ground it should
    have met (depth_nav_tools' cliff_detector compares rows with the expected ground the same way); the
    gap between the two returns is the unseen drop, up to ``reach`` of it. No return (NaN, 0) proves
    nothing either way: it is neither a drop nor a floor. The dynamic layer and the safety monitor read the
    same settings."""

    max_drop: float = setting(0.05, "a return this much lower than a nearer one before it (and falling from it "
                                    "steeper than max_slope_deg) is a drop-off", "m")
    max_slope_deg: float = setting(15.0, "ground falling away less steeply than this between two returns is "
                                         "ground, not a drop-off (the chair climbs at most 8)", "deg")
    max_gap_rows: int = setting(4, "each return is compared with the ground returns up to this many image rows "
                                   "nearer (an edge has a pixel or two between its levels)")
    reach: float = setting(1.0, "how much of the unseen ground past an edge is marked, at most", "m")

    def validate(self) -> None:
        if not (self.max_drop > 0.0 and 0.0 <= self.max_slope_deg < 80.0 and 1 <= self.max_gap_rows < 16
                and self.reach >= 0.0):
            raise ValueError(f"need max_drop > 0, 0 <= max_slope_deg < 80, 1 <= max_gap_rows < 16 and reach >= 0, got "
                             f"{self.max_drop}, {self.max_slope_deg}, {self.max_gap_rows}, {self.reach}")


# Ground seen falling away as steeply as the ray that passes over it is ground the camera could not see (a
# shadow): a visible slope always falls less steeply than the ray that meets it. A pair falling at this
# share of its ray's descent or more is taken for a shadow, however far out (where 15 degrees of allowance
# would hide a kerb's shadow, which falls at the ray's few degrees).
SHADOW_SHARE = 0.8
# A fall is measured from the ground before the edge: the lowest return of the column within this span
# nearer than it, and only where the column has seen that much ground before it. The top of a brick or a
# threshold lower than z_min is no ground to fall from; an edge at the very bottom of the view, with no
# ground seen before it, is not judged by that frame (the monitor keeps the edge it saw on its way there).
REFERENCE_SPAN = 0.3  # m
REFERENCE_ROWS = 16  # the returns of a column that span is looked for in


def drop_edges(proj: "Projection", drop: DropBand, z_min: float, spacing: float, camera_height: float,
               reach: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) world points of the drop-offs in one back-projected frame: for each pair of returns along an
    image column where the farther one lies below the nearer past ``drop``'s allowance, the ground from the
    nearer return (the edge) on towards the farther one, every ``spacing`` m for up to ``reach`` (default
    ``drop.reach``; 0: the edge alone, one point per pair).
    Returns above ``z_min`` (obstacles) break a column's chain: what lies behind a person is not a drop.
    The fall must exceed ``max_drop`` from the lowest ground within REFERENCE_SPAN before the edge, and the
    pair must fall more steeply than the lesser of ``max_slope_deg`` and SHADOW_SHARE of the ray's own
    descent to the farther return (the camera ``camera_height`` above the chair's ground plane)."""
    rows, cols = proj.shape
    n = proj.pixels.size
    near = np.empty(n, np.int64)
    far = np.empty(n, np.int64)
    distance = np.hypot(proj.x - np.float32(proj.origin[0]), proj.y - np.float32(proj.origin[1]))
    count = _drop_pairs(proj.pixels, proj.x, proj.y, proj.height, distance.astype(np.float32), cols,
                        int(drop.max_gap_rows), float(drop.max_drop), math.tan(math.radians(drop.max_slope_deg)),
                        float(z_min), float(camera_height), near, far)
    if count == 0:
        return np.zeros(0, np.float32), np.zeros(0, np.float32)
    near, far = near[:count], far[:count]
    x0, y0 = proj.x[near].astype(np.float64), proj.y[near].astype(np.float64)
    dx, dy = proj.x[far] - x0, proj.y[far] - y0
    gap = np.hypot(dx, dy)
    length = np.minimum(gap, drop.reach if reach is None else reach)
    steps = np.floor(length / spacing).astype(np.int64) + 1  # the edge itself, then every spacing
    owner = np.repeat(np.arange(count), steps)
    along = (np.arange(owner.size) - np.repeat(np.cumsum(steps) - steps, steps)) * spacing
    unit = along / np.maximum(gap[owner], 1e-6)
    return ((x0[owner] + unit * dx[owner]).astype(np.float32), (y0[owner] + unit * dy[owner]).astype(np.float32))


@jit
def _drop_pairs(pixels, x, y, height, distance, cols, max_gap, max_drop, tan_slope, z_min, camera_height,
                near_out, far_out):
    """Scans the valid returns from the image's bottom row up (near to far for a camera looking ahead and
    down), keeping per column its recent ground returns; pairs a return with the nearest-to-it of those
    within ``max_gap`` rows that it lies below past the allowance (and farther from the camera). Several
    rows, not one: a rendered or a real edge has a pixel or two between the levels (flying pixels).
    Returns how many pairs.
    Each column's ring holds its kept returns' values (row, height, distance, position, reference), not
    only their indices: reading them back out of the frame's arrays, and dividing each pixel index by the
    width again, took 9.6 of a 640 x 480 frame's ms; from the rings, 6.3."""
    index = np.full((cols, REFERENCE_ROWS), -1, np.int64)  # per column, a ring of the kept returns ...
    ring_row = np.zeros((cols, REFERENCE_ROWS), np.int64)  # ... their image rows,
    ring_h = np.zeros((cols, REFERENCE_ROWS), np.float32)  # heights,
    ring_d = np.zeros((cols, REFERENCE_ROWS), np.float32)  # distances from the camera,
    ring_x = np.zeros((cols, REFERENCE_ROWS), np.float32)  # positions,
    ring_y = np.zeros((cols, REFERENCE_ROWS), np.float32)
    ring_ref = np.zeros((cols, REFERENCE_ROWS), np.float32)  # the lowest ground just before each,
    ring_seen = np.zeros((cols, REFERENCE_ROWS), np.float32)  # and how much ground its column saw before it
    head = np.zeros(cols, np.int64)
    chain_start = np.full(cols, np.inf)  # per column, where its ground since the last obstacle began (m)
    n = 0
    for k in range(pixels.shape[0] - 1, -1, -1):
        r = pixels[k] // cols
        c = pixels[k] - r * cols
        h = height[k]
        if h > z_min:
            index[c, :] = -1  # an obstacle: what lies behind it is hidden, not dropped away
            chain_start[c] = np.inf
            continue
        d_far = distance[k]
        chain_start[c] = min(chain_start[c], d_far)
        allowance = min(tan_slope, SHADOW_SHARE * (camera_height - h) / max(d_far, 1e-6))
        best = -1
        best_row = 1 << 40
        lowest = h
        for m in range(REFERENCE_ROWS):
            if index[c, m] < 0:
                continue
            d_near = ring_d[c, m]
            h_near = ring_h[c, m]
            if d_near >= d_far - REFERENCE_SPAN and h_near < lowest:
                lowest = h_near
            row = ring_row[c, m]
            if row - r > max_gap or row >= best_row or d_near >= d_far:
                continue
            fall = h_near - h
            if fall <= max_drop or ring_ref[c, m] - h <= max_drop or ring_seen[c, m] < REFERENCE_SPAN:
                continue
            if fall > allowance * math.hypot(x[k] - ring_x[c, m], y[k] - ring_y[c, m]):
                best, best_row = index[c, m], row
        if best >= 0:
            near_out[n] = best
            far_out[n] = k
            n += 1
        slot = head[c]
        index[c, slot], ring_row[c, slot], ring_h[c, slot], ring_d[c, slot] = k, r, h, d_far
        ring_x[c, slot], ring_y[c, slot] = x[k], y[k]
        ring_ref[c, slot], ring_seen[c, slot] = lowest, d_far - chain_start[c]
        head[c] = slot + 1 if slot + 1 < REFERENCE_ROWS else 0
    return n


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics (pixels) of an image of ``width`` x ``height``."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self):
        if not (self.fx > 0 and self.fy > 0 and self.width > 0 and self.height > 0):
            raise ValueError(f"camera intrinsics must have positive focal lengths and size, got {self}")

    @classmethod
    def from_fov(cls, width: int, height: int, hfov: float) -> Intrinsics:
        """A centred pinhole camera of ``width`` x ``height`` pixels and horizontal field of view ``hfov`` rad."""
        f = (width / 2.0) / math.tan(hfov / 2.0)
        return cls(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height)


@dataclass(frozen=True)
class Pose3:
    """A rigid transform: a point p in the child frame is ``rotation @ p + translation`` in the parent."""

    rotation: np.ndarray
    translation: np.ndarray

    @classmethod
    def from_xyz_rpy(cls, xyz, rpy) -> Pose3:
        return cls(rotation_rpy(*rpy), np.asarray(xyz, dtype=np.float64))

    @classmethod
    def planar(cls, x: float, y: float, yaw: float, z: float = 0.0) -> Pose3:
        return cls(rotation_rpy(0.0, 0.0, yaw), np.array([x, y, z], dtype=np.float64))

    def __matmul__(self, other: Pose3) -> Pose3:
        return Pose3(self.rotation @ other.rotation, self.rotation @ other.translation + self.translation)

    def inverse(self) -> Pose3:
        return Pose3(self.rotation.T, -self.rotation.T @ self.translation)

    @property
    def xy_yaw(self) -> tuple[float, float, float]:
        """(x, y, yaw): where the pose stands on the ground and which way it faces."""
        return (float(self.translation[0]), float(self.translation[1]),
                float(math.atan2(self.rotation[1, 0], self.rotation[0, 0])))


def depth_from_millimetres(depth_mm: np.ndarray) -> np.ndarray:
    """16UC1 depth (whole millimetres, 0 no return) in metres, float32 with NaN for no return."""
    depth = depth_mm.astype(np.float32) * np.float32(0.001)
    depth[depth_mm == 0] = np.nan
    return depth


def rig_cameras(rig: CameraRig) -> dict:
    """ns -> DepthCamera for every camera of the rig, each at its mount."""
    return {ns: DepthCamera(Pose3.from_xyz_rpy(rig.mount(ns).xyz, rig.mount(ns).rpy)) for ns in rig.cameras}


class DepthCamera:
    """One mounted camera; back-projects depth images with per-pixel rays cached for its intrinsics."""

    def __init__(self, mount: Pose3):
        self.mount = mount  # camera body frame on base_link
        self._rays_key = None
        self._rays = None

    @classmethod
    def from_optical(cls, optical_in_base: Pose3) -> DepthCamera:
        """A camera whose optical frame (x right, y down, z forward: as tf and its camera_info name it) is at
        ``optical_in_base`` on base_link."""
        return cls(Pose3(optical_in_base.rotation @ R_BODY_OPTICAL.T, optical_in_base.translation.copy()))

    def optical_mount(self) -> Pose3:
        """The optical frame on base_link: what a driver or a URDF publishes on /tf_static."""
        return Pose3(self.mount.rotation @ R_BODY_OPTICAL, self.mount.translation.copy())

    def optical_rays(self, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
        """(u - cx) / fx and (v - cy) / fy for every pixel, float32 (height, width); cached."""
        if self._rays_key != intrinsics:
            v, u = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width].astype(np.float32)
            self._rays = ((u - np.float32(intrinsics.cx)) / np.float32(intrinsics.fx),
                          (v - np.float32(intrinsics.cy)) / np.float32(intrinsics.fy))
            self._rays_key = intrinsics
        return self._rays

    def back_project(self, depth_m: np.ndarray, intrinsics: Intrinsics, base_in_world: Pose3,
                     depth_range: DepthRange, max_ground_angle: float | None = None) -> Projection:
        """Valid pixels of ``depth_m`` (metres along the optical axis; 0, NaN, inf are no return) to points.

        Valid: min_range <= depth <= max_range. Returns their world x, y and their height above the
        ``base_link`` ground plane (what the layers need; a world z is never used), float32, in row-major
        pixel order, with each one's flat pixel index. With ``max_ground_angle`` (rad), also whether the
        surface through each point's two vertical neighbours rises steeper than that (a wall or a person
        does; level ground and a slope patch do not; False where a neighbour has no depth): ground told
        from obstacles by the surface's tilt, as RTAB-Map's normal segmentation does, from the image
        column alone. One compiled pass over the image.
        """
        if depth_m.shape != (intrinsics.height, intrinsics.width):
            raise ValueError(f"depth image {depth_m.shape[::-1]} does not match camera_info "
                             f"{intrinsics.width}x{intrinsics.height}")
        rx, ry = self.optical_rays(intrinsics)
        cam_in_base = Pose3(self.mount.rotation @ R_BODY_OPTICAL, self.mount.translation)
        cam_in_world = base_in_world @ cam_in_base
        n = depth_m.size
        x, y, height = (np.empty(n, np.float32) for _ in range(3))
        steep, pixels = np.empty(n, np.bool_), np.empty(n, np.int64)
        tan_steep = -1.0 if max_ground_angle is None else math.tan(max_ground_angle)
        count = _project(np.ascontiguousarray(depth_m, dtype=np.float32), rx, ry,
                         cam_in_world.rotation.astype(np.float32), cam_in_world.translation.astype(np.float32),
                         cam_in_base.rotation[2].astype(np.float32), np.float32(cam_in_base.translation[2]),
                         np.float32(depth_range.min_range), np.float32(depth_range.max_range),
                         np.float32(tan_steep), x, y, height, steep, pixels)
        return Projection(depth_m.shape, pixels[:count], x[:count], y[:count], height[:count],
                          cam_in_world.translation.copy(), steep[:count] if max_ground_angle is not None else None)


@jit
def _project(depth, rx, ry, rw, tw, rb, tb, min_range, max_range, tan_steep, x_out, y_out, h_out, steep_out,
             pixel_out):
    """The valid pixels of ``depth`` in row-major order: world x, y (``rw``, ``tw``: the optical frame in
    the world), height above the chair's ground plane (``rb``, ``tb``: the z row of the optical frame on
    base_link), flat pixel index, and (``tan_steep`` >= 0) whether the surface through the vertical
    neighbours rises steeper than atan(tan_steep). Returns how many were valid."""
    rows, cols = depth.shape
    tan_sq = tan_steep * tan_steep
    n = 0
    for r in range(rows):
        for c in range(cols):
            d = depth[r, c]
            if not (d >= min_range and d <= max_range):  # NaN compares false, inf exceeds max_range
                continue
            px, py = d * rx[r, c], d * ry[r, c]
            x_out[n] = rw[0, 0] * px + rw[0, 1] * py + rw[0, 2] * d + tw[0]
            y_out[n] = rw[1, 0] * px + rw[1, 1] * py + rw[1, 2] * d + tw[1]
            h_out[n] = rb[0] * px + rb[1] * py + rb[2] * d + tb
            pixel_out[n] = r * cols + c
            steep = False
            if tan_steep >= 0.0 and 0 < r < rows - 1:
                da, db = depth[r - 1, c], depth[r + 1, c]
                if da > 0.0 and db > 0.0 and math.isfinite(da) and math.isfinite(db):
                    ex = db * rx[r + 1, c] - da * rx[r - 1, c]
                    ey = db * ry[r + 1, c] - da * ry[r - 1, c]
                    ez = db - da
                    dx = rw[0, 0] * ex + rw[0, 1] * ey + rw[0, 2] * ez
                    dy = rw[1, 0] * ex + rw[1, 1] * ey + rw[1, 2] * ez
                    dz = rw[2, 0] * ex + rw[2, 1] * ey + rw[2, 2] * ez
                    # |dz| > tan * hypot(dx, dy), squared: hypot's care for overflow cost half the pass.
                    steep = dz * dz > tan_sq * (dx * dx + dy * dy)
            steep_out[n] = steep
            n += 1
    return n


@dataclass
class Projection:
    """Back-projected pixels of an image of ``shape``: their flat pixel indices, world x, y, height above the
    chair's ground plane, and (when asked for) whether they lie on a steep surface."""

    shape: tuple
    pixels: np.ndarray
    x: np.ndarray
    y: np.ndarray
    height: np.ndarray
    origin: np.ndarray  # the camera's optical centre in the world
    steep: np.ndarray | None = None

    @property
    def mask(self) -> np.ndarray:
        """(h, w) True at the valid pixels."""
        mask = np.zeros(int(np.prod(self.shape)), dtype=bool)
        mask[self.pixels] = True
        return mask.reshape(self.shape)

    def cells(self, geometry, keep=None) -> np.ndarray:
        """Flat cell index (row * width + col) in ``geometry`` of each point (or of the ``keep`` ones); -1 off it."""
        x, y = (self.x, self.y) if keep is None else (self.x[keep], self.y[keep])
        return cell_index(geometry, x, y)


def cell_index(geometry, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Flat cell index of world points in an axis-aligned ``geometry``; -1 for points off the grid."""
    inv = np.float32(1.0 / geometry.resolution)
    w, h = geometry.width, geometry.height
    # Clipped to just outside the grid first, so the int32 casts below cannot overflow.
    u = np.floor(np.clip((x - np.float32(geometry.origin_x)) * inv, -1, w)).astype(np.int32)
    v = np.floor(np.clip((y - np.float32(geometry.origin_y)) * inv, -1, h)).astype(np.int32)
    # As unsigned, -1 is huge: one comparison per axis tests both bounds.
    inside = (u.view(np.uint32) < w) & (v.view(np.uint32) < h)
    return np.where(inside, v * w + u, -1)


def max_into_grid(geometry, cells: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The highest of ``values`` per cell (flat indices from ``cell_index``; -1 ignored); NaN where none fell."""
    flat = np.full(geometry.width * geometry.height, np.nan, dtype=np.float32)
    _max_into(np.ascontiguousarray(cells), np.ascontiguousarray(values, dtype=np.float32), flat)
    return flat.reshape(geometry.shape)


@jit
def _max_into(cells, values, flat):
    for i in range(cells.size):
        c = cells[i]
        if c >= 0 and values[i] == values[i] and not flat[c] >= values[i]:  # NaN: nothing yet (or no value)
            flat[c] = values[i]
