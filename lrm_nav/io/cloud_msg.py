"""``sensor_msgs/PointCloud2`` <-> (n, 3) points, for the fields x, y, z (float32 or float64)."""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField


class CloudMessageError(ValueError):
    """A cloud message that cannot be used; the text says why."""


_FIELD_TYPES = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}


def points_from_cloud(msg: PointCloud2) -> np.ndarray:
    """x, y, z of every finite point, float64 (n, 3)."""
    fields = {f.name: f for f in msg.fields}
    missing = [axis for axis in "xyz" if axis not in fields]
    if missing:
        raise CloudMessageError(f"cloud has no field(s) {', '.join(missing)}")
    count = msg.width * msg.height
    if msg.point_step == 0 or len(msg.data) < count * msg.point_step:
        raise CloudMessageError(f"cloud data has {len(msg.data)} bytes, expected {count} points of "
                                f"{msg.point_step} bytes")
    order = ">" if msg.is_bigendian else "<"
    formats = []
    for axis in "xyz":
        f = fields[axis]
        if f.datatype not in _FIELD_TYPES:
            raise CloudMessageError(f"field {axis} has datatype {f.datatype}; only float32 and float64 are read")
        formats.append(order + _FIELD_TYPES[f.datatype])
    dtype = np.dtype({"names": list("xyz"), "formats": formats,
                      "offsets": [fields[a].offset for a in "xyz"], "itemsize": msg.point_step})
    raw = np.frombuffer(msg.data, dtype=np.uint8, count=count * msg.point_step)
    if msg.height > 1 and msg.row_step != msg.width * msg.point_step:
        raw = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.height, msg.row_step)[:, : msg.width * msg.point_step]
        raw = np.ascontiguousarray(raw).reshape(-1)
    table = raw.view(dtype)
    xyz = np.stack([table["x"], table["y"], table["z"]], axis=1).astype(np.float64)
    return xyz[np.isfinite(xyz).all(axis=1)]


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
