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
                     min_range: float, max_range: float):
        """Valid pixels of ``depth_m`` (metres along the optical axis; 0, NaN, inf are no return) to points.

        Returns (mask (h, w) of the pixels used, world xyz (n, 3) float32, height of each point above the
        ``base_link`` ground plane (n,)). Valid: min_range <= depth <= max_range.
        """
        if depth_m.shape != (intrinsics.height, intrinsics.width):
            raise ValueError(f"depth image {depth_m.shape[::-1]} does not match camera_info "
                             f"{intrinsics.width}x{intrinsics.height}")
        rx, ry = self.optical_rays(intrinsics)
        with np.errstate(invalid="ignore"):
            mask = np.isfinite(depth_m) & (depth_m >= min_range) & (depth_m <= max_range)
        d = depth_m[mask].astype(np.float32)
        # Optical point d * (rx, ry, 1) -> base_link -> world, without building an (n, 3) intermediate.
        cam_in_base = Pose3(self.mount.rotation @ R_BODY_OPTICAL, self.mount.translation)
        cam_in_world = base_in_world @ cam_in_base
        rxv, ryv = rx[mask], ry[mask]
        out = np.empty((d.size, 3), dtype=np.float32)
        R, t = cam_in_world.rotation.astype(np.float32), cam_in_world.translation.astype(np.float32)
        for axis in range(3):
            out[:, axis] = d * (R[axis, 0] * rxv + R[axis, 1] * ryv + R[axis, 2]) + t[axis]
        Rb, tb = cam_in_base.rotation.astype(np.float32), cam_in_base.translation.astype(np.float32)
        height = d * (Rb[2, 0] * rxv + Rb[2, 1] * ryv + Rb[2, 2]) + tb[2]
        return mask, out, height


def max_into_grid(geometry, x: np.ndarray, y: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The highest of ``values`` at points (x, y) in each cell of ``geometry``; NaN where no point fell."""
    col, row = geometry.world_to_cell(x, y)
    inside = geometry.contains_cell(col, row)
    flat = np.full(geometry.width * geometry.height, -np.inf, dtype=np.float32)
    np.maximum.at(flat, row[inside] * geometry.width + col[inside], values[inside].astype(np.float32))
    flat[np.isneginf(flat)] = np.nan
    return flat.reshape(geometry.shape)
