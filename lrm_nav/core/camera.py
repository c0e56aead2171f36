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

from lrm_nav.core.settings import CameraRig, setting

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


@dataclass(frozen=True)
class DepthRange:
    """The depth returns a camera layer uses: nearer or farther ones are not trusted."""

    min_range: float = setting(0.3, "nearest depth used (the Gemini 336L's minimum)", "m")
    max_range: float = setting(8.0, "farthest depth used", "m")

    def validate(self) -> None:
        if not 0.0 < self.min_range < self.max_range:
            raise ValueError(f"need 0 < min_range < max_range, got {self.min_range}, {self.max_range}")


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

    def optical_rays(self, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
        """(u - cx) / fx and (v - cy) / fy for every pixel, float32 (height, width); cached."""
        if self._rays_key != intrinsics:
            v, u = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width].astype(np.float32)
            self._rays = ((u - np.float32(intrinsics.cx)) / np.float32(intrinsics.fx),
                          (v - np.float32(intrinsics.cy)) / np.float32(intrinsics.fy))
            self._rays_key = intrinsics
        return self._rays

    def back_project(self, depth_m: np.ndarray, intrinsics: Intrinsics, base_in_world: Pose3,
                     depth_range: DepthRange) -> Projection:
        """Valid pixels of ``depth_m`` (metres along the optical axis; 0, NaN, inf are no return) to points.

        Valid: min_range <= depth <= max_range. Returns their world x, y and their height above the
        ``base_link`` ground plane (what the layers need; a world z is never used), float32, in the order
        of ``depth_m[mask]``.
        """
        if depth_m.shape != (intrinsics.height, intrinsics.width):
            raise ValueError(f"depth image {depth_m.shape[::-1]} does not match camera_info "
                             f"{intrinsics.width}x{intrinsics.height}")
        rx, ry = self.optical_rays(intrinsics)
        with np.errstate(invalid="ignore"):
            # NaN compares false and inf exceeds max_range: one test drops every kind of no-return.
            mask = (depth_m >= depth_range.min_range) & (depth_m <= depth_range.max_range)
        d = depth_m[mask].astype(np.float32, copy=False)
        rxv, ryv = rx[mask], ry[mask]
        cam_in_base = Pose3(self.mount.rotation @ R_BODY_OPTICAL, self.mount.translation)
        cam_in_world = base_in_world @ cam_in_base

        def axis(pose: Pose3, i: int) -> np.ndarray:
            # Optical point d * (rx, ry, 1), row i of the transform, without an (n, 3) intermediate.
            r = pose.rotation[i].astype(np.float32)
            return d * (r[0] * rxv + r[1] * ryv + r[2]) + np.float32(pose.translation[i])

        return Projection(mask, axis(cam_in_world, 0), axis(cam_in_world, 1), axis(cam_in_base, 2),
                          cam_in_world.translation.copy())


    def steep_surface(self, depth_m: np.ndarray, intrinsics: Intrinsics, base_in_world: Pose3,
                      max_ground_angle: float) -> np.ndarray:
        """Per pixel: does the surface through its two vertical neighbours rise steeper than
        ``max_ground_angle`` (rad)? A wall or a person does; level ground and a slope patch do not. False
        where a neighbour has no depth (no evidence). Ground is told from obstacles by the surface's
        tilt, as RTAB-Map's normal segmentation does, here from the image column alone, which is cheap.
        """
        rx, ry = self.optical_rays(intrinsics)
        with np.errstate(invalid="ignore"):
            d = np.where((depth_m > 0) & np.isfinite(depth_m), depth_m, np.nan).astype(np.float32)
        pose = base_in_world @ Pose3(self.mount.rotation @ R_BODY_OPTICAL, self.mount.translation)
        r = pose.rotation.astype(np.float32)

        def world(i):
            return d * (r[i, 0] * rx + r[i, 1] * ry + r[i, 2])  # relative to the camera: enough for differences

        x, y, z = world(0), world(1), world(2)
        steep = np.zeros(d.shape, dtype=bool)
        with np.errstate(invalid="ignore"):  # no depth (NaN) or inf - inf: no evidence, not steep
            rise = np.abs(z[2:] - z[:-2])
            run = np.hypot(x[2:] - x[:-2], y[2:] - y[:-2])
            steep[1:-1] = rise > np.float32(np.tan(max_ground_angle)) * run
        return steep


@dataclass
class Projection:
    """Back-projected pixels: which were valid, their world x, y and their height above the chair's ground."""

    mask: np.ndarray
    x: np.ndarray
    y: np.ndarray
    height: np.ndarray
    origin: np.ndarray  # the camera's optical centre in the world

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
    on = cells >= 0
    flat = np.full(geometry.width * geometry.height, -np.inf, dtype=np.float32)
    np.maximum.at(flat, cells[on], values[on].astype(np.float32, copy=False))
    flat[np.isneginf(flat)] = np.nan
    return flat.reshape(geometry.shape)
