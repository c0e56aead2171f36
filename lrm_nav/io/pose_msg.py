"""``nav_msgs/Odometry`` and ``geometry_msgs/PoseStamped`` -> planar pose (x, y, yaw), with validation."""

from __future__ import annotations

import math

from lrm_nav.io.grid_msg import yaw_from_quaternion


class PoseMessageError(ValueError):
    """A pose message that cannot be used; the text says why."""


def planar_pose(pose, frame_id: str, world_frame: str) -> tuple[float, float, float]:
    """(x, y, yaw) of a ``geometry_msgs/Pose`` stamped in ``frame_id``; it must be ``world_frame`` and finite."""
    if frame_id != world_frame:
        raise PoseMessageError(f"pose is in frame '{frame_id}', expected world_frame '{world_frame}'")
    p, q = pose.position, pose.orientation
    values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        raise PoseMessageError("pose holds NaN or infinite values")
    if q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w < 1e-12:
        raise PoseMessageError("pose orientation is a zero quaternion")
    return float(p.x), float(p.y), yaw_from_quaternion(q.x, q.y, q.z, q.w)


def pose_from_odometry(msg, world_frame: str) -> tuple[float, float, float]:
    """(x, y, yaw) of the chair from a ``nav_msgs/Odometry`` whose header frame must be ``world_frame``."""
    return planar_pose(msg.pose.pose, msg.header.frame_id, world_frame)


def pose3_from_odometry(msg, world_frame: str):
    """The full 3-D pose of ``base_link`` in ``world_frame`` from a ``nav_msgs/Odometry`` (validated)."""
    import numpy as np

    from lrm_nav.core.camera import Pose3, rotation_quaternion

    planar_pose(msg.pose.pose, msg.header.frame_id, world_frame)  # raises on a bad frame or values
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return Pose3(rotation_quaternion(q.x, q.y, q.z, q.w), np.array([p.x, p.y, p.z], dtype=np.float64))


def stamp_seconds(stamp) -> float:
    """A ``builtin_interfaces/Time`` in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def odometry_msg(stamp, world_frame: str, base_frame: str, position, quaternion, v: float, w: float):
    """A ``nav_msgs/Odometry`` of the chair: ``position`` (x, y, z) and ``quaternion`` (x, y, z, w) of
    ``base_frame`` in ``world_frame``, forward speed ``v`` (m/s) and yaw rate ``w`` (rad/s)."""
    from nav_msgs.msg import Odometry

    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = world_frame
    msg.child_frame_id = base_frame
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = (float(c) for c in position)
    o.x, o.y, o.z, o.w = (float(c) for c in quaternion)
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = float(v), float(w)
    return msg
