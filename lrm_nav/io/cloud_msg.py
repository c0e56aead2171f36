"""``sensor_msgs/PointCloud2`` <-> (n, 3) points, for the fields x, y, z (float32 or float64)."""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from lrm_nav.core.bounds import InputBounds, InputRefused


class CloudMessageError(InputRefused):
    """A cloud message that cannot be used; ``cause`` says why in fixed words, the text with the numbers."""


_FIELD_TYPES = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}
_DEFAULT_BOUNDS = InputBounds()


def points_from_cloud(msg: PointCloud2, bounds: InputBounds = _DEFAULT_BOUNDS) -> np.ndarray:
    """x, y, z of every finite point, float64 (n, 3). The layout (fields, steps, data length, size) is
    checked before any point is read."""
    fields = {f.name: f for f in msg.fields}
    missing = [axis for axis in "xyz" if axis not in fields]
    if missing:
        raise CloudMessageError("cloud fields missing", f"no field(s) {', '.join(missing)}")
    count = int(msg.width) * int(msg.height)
    try:
        bounds.check_cloud_size(count)
    except InputRefused as err:
        raise CloudMessageError(err.cause, err.detail) from None
    step = int(msg.point_step)
    order = ">" if msg.is_bigendian else "<"
    formats = []
    for axis in "xyz":
        f = fields[axis]
        if f.datatype not in _FIELD_TYPES:
            raise CloudMessageError("cloud field type unusable",
                                    f"field {axis} has datatype {f.datatype}; only float32 and float64 are read")
        if f.offset + np.dtype(_FIELD_TYPES[f.datatype]).itemsize > step:
            raise CloudMessageError("cloud layout wrong", f"field {axis} at offset {f.offset} does not fit a "
                                                          f"{step}-byte point")
        formats.append(order + _FIELD_TYPES[f.datatype])
    row_bytes = int(msg.width) * step
    rows = int(msg.height)
    row_step = int(msg.row_step) if rows > 1 else row_bytes
    if row_step < row_bytes or len(msg.data) < row_step * max(rows - 1, 0) + row_bytes:
        raise CloudMessageError("cloud data length wrong", f"{len(msg.data)} bytes for {rows} rows of "
                                                           f"{msg.width} points of {step} bytes, row_step {msg.row_step}")
    if count == 0:
        return np.zeros((0, 3))
    dtype = np.dtype({"names": list("xyz"), "formats": formats,
                      "offsets": [fields[a].offset for a in "xyz"], "itemsize": step})
    raw = np.frombuffer(msg.data, dtype=np.uint8, count=count * step)
    if rows > 1 and row_step != row_bytes:
        raw = np.frombuffer(msg.data, dtype=np.uint8, count=row_step * rows).reshape(rows, row_step)[:, :row_bytes]
        raw = np.ascontiguousarray(raw).reshape(-1)
    table = raw.view(dtype)
    xyz = np.stack([table["x"], table["y"], table["z"]], axis=1).astype(np.float64)
    finite = np.isfinite(xyz).all(axis=1)
    if not finite.any():
        # A cloud replaces the one before it: one of nothing but NaN would wipe its obstacles off the map.
        raise CloudMessageError("cloud has no finite points", f"all {count} points hold NaN or infinite values")
    return xyz[finite]


def cloud_from_points(points: np.ndarray, frame_id: str, stamp=None) -> PointCloud2:
    """An unorganised float32 x, y, z cloud."""
    points = np.ascontiguousarray(points, dtype="<f4").reshape(-1, 3)
    msg = PointCloud2()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.height, msg.width = 1, len(points)
    msg.fields = [PointField(name=a, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, a in enumerate("xyz")]
    msg.is_bigendian = False
    msg.point_step, msg.row_step = 12, 12 * len(points)
    msg.is_dense = True
    msg.data = points.tobytes()
    return msg
