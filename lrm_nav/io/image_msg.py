"""``sensor_msgs/Image`` and ``CameraInfo`` <-> arrays, as the Orbbec and RealSense drivers publish them.

Depth: 16UC1 (millimetres) or 32FC1 (metres); 0, NaN and inf are no return.
Colour: rgb8 or bgr8 (returned as RGB). Labels: mono8 / mono16 (8UC1 / 16UC1)
class ids. Anything else raises ImageMessageError with the reason.
"""

from __future__ import annotations

import math

import numpy as np
from sensor_msgs.msg import CameraInfo, Image

from lrm_nav.core.bounds import InputBounds, InputRefused
from lrm_nav.core.camera import Intrinsics, depth_from_millimetres


class ImageMessageError(InputRefused):
    """An image message that cannot be used; ``cause`` says why in fixed words, the text with the numbers."""


_DEFAULT_BOUNDS = InputBounds()


_LAYOUTS = {  # encoding -> (dtype, channels)
    "16UC1": (np.uint16, 1), "mono16": (np.uint16, 1),
    "32FC1": (np.float32, 1),
    "8UC1": (np.uint8, 1), "mono8": (np.uint8, 1),
    "rgb8": (np.uint8, 3), "bgr8": (np.uint8, 3),
}
DEPTH_ENCODINGS = ("16UC1", "32FC1")
COLOR_ENCODINGS = ("rgb8", "bgr8")
LABEL_ENCODINGS = ("mono8", "mono16", "8UC1", "16UC1")


def _array(msg: Image, allowed, bounds: InputBounds) -> np.ndarray:
    if msg.encoding not in allowed:
        raise ImageMessageError("image encoding unsupported",
                                f"'{msg.encoding}'; expected one of {', '.join(allowed)}")
    try:
        bounds.check_image_size(int(msg.width), int(msg.height))
    except InputRefused as err:
        raise ImageMessageError(err.cause, err.detail) from None
    dtype, channels = _LAYOUTS[msg.encoding]
    dtype = np.dtype(dtype).newbyteorder(">" if msg.is_bigendian else "<")
    row_bytes = msg.width * channels * dtype.itemsize
    if msg.step < row_bytes:
        raise ImageMessageError("image step too short", f"step {msg.step} is shorter than a row of {row_bytes} bytes")
    if len(msg.data) < msg.step * msg.height:
        raise ImageMessageError("image data length wrong",
                                f"data has {len(msg.data)} bytes, expected step*height = {msg.step * msg.height}")
    raw = np.frombuffer(msg.data, dtype=np.uint8, count=msg.step * msg.height).reshape(msg.height, msg.step)
    pixels = raw[:, :row_bytes].copy().view(dtype).reshape(msg.height, msg.width, channels)
    return pixels.astype(dtype.newbyteorder("="), copy=False)


def depth_from_msg(msg: Image, bounds: InputBounds = _DEFAULT_BOUNDS) -> np.ndarray:
    """Depth in metres (float32, NaN where there is no return)."""
    pixels = _array(msg, DEPTH_ENCODINGS, bounds)[..., 0]
    if msg.encoding == "16UC1":
        return depth_from_millimetres(pixels)
    depth = pixels.astype(np.float32)
    depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
    return depth


def color_from_msg(msg: Image, bounds: InputBounds = _DEFAULT_BOUNDS) -> np.ndarray:
    """An RGB uint8 image (height, width, 3)."""
    pixels = _array(msg, COLOR_ENCODINGS, bounds)
    return pixels[..., ::-1].copy() if msg.encoding == "bgr8" else pixels


def labels_from_msg(msg: Image, bounds: InputBounds = _DEFAULT_BOUNDS) -> np.ndarray:
    """Class ids (int32, height x width)."""
    return _array(msg, LABEL_ENCODINGS, bounds)[..., 0].astype(np.int32)


def intrinsics_from_msg(msg: CameraInfo, bounds: InputBounds = _DEFAULT_BOUNDS) -> Intrinsics:
    """Pinhole intrinsics from ``k`` (row-major 3x3); raises ImageMessageError when unusable (a size out of
    bounds, focal lengths not finite and positive, a principal point not finite)."""
    k = list(msg.k)
    try:
        bounds.check_image_size(int(msg.width), int(msg.height))
    except InputRefused as err:
        raise ImageMessageError(f"camera_info {err.cause}", err.detail) from None
    fx, fy, cx, cy = (float(k[i]) for i in (0, 4, 2, 5))
    if not all(math.isfinite(v) for v in (fx, fy, cx, cy)) or fx <= 0.0 or fy <= 0.0:
        raise ImageMessageError("camera_info intrinsics unusable", f"fx {fx}, fy {fy}, cx {cx}, cy {cy}")
    return Intrinsics(fx, fy, cx, cy, int(msg.width), int(msg.height))


def image_msg(array: np.ndarray, encoding: str, frame_id: str = "", stamp=None) -> Image:
    """An Image message of ``array`` (height, width[, channels]) in ``encoding``."""
    dtype, channels = _LAYOUTS[encoding]
    pixels = np.ascontiguousarray(array, dtype=dtype)
    msg = Image()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.height, msg.width = int(pixels.shape[0]), int(pixels.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = msg.width * channels * pixels.dtype.itemsize
    msg.data = pixels.tobytes()
    return msg


def camera_info_msg(intrinsics: Intrinsics, frame_id: str = "", stamp=None) -> CameraInfo:
    msg = CameraInfo()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.width, msg.height = intrinsics.width, intrinsics.height
    msg.distortion_model = "plumb_bob"
    msg.d = [0.0] * 5
    msg.k = [intrinsics.fx, 0.0, intrinsics.cx, 0.0, intrinsics.fy, intrinsics.cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [intrinsics.fx, 0.0, intrinsics.cx, 0.0, 0.0, intrinsics.fy, intrinsics.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg
