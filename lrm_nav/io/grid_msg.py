"""``nav_msgs/OccupancyGrid`` <-> (float risk array, GridGeometry), with validation.

In the message a cell is -1 (unknown) or 0..100 (risk); in the core it is NaN
or 0.0..100.0. Anything else in a message is rejected with the reason, so a
node can log one line and drop it.
"""

from __future__ import annotations

import array
import math

import numpy as np
from nav_msgs.msg import OccupancyGrid

from lrm_nav.core.bounds import InputBounds, InputRefused
from lrm_nav.core.geometry import quaternion_from_yaw, yaw_from_quaternion
from lrm_nav.core.grid import GridGeometry, quantise_risk, risk_from_cells


class GridMessageError(InputRefused):
    """A grid message that cannot be used; ``cause`` says why in fixed words, the text with the numbers."""


class GridFrameError(GridMessageError):
    """A well-formed grid in a frame other than ``world_frame``."""


# The bounds a grid is held to when the caller gives none: INTERFACES.md's defaults.
DEFAULT_BOUNDS = InputBounds()


def geometry_from_msg(msg: OccupancyGrid, bounds: InputBounds = DEFAULT_BOUNDS,
                      node_resolution: float | None = None) -> GridGeometry:
    """The grid geometry of an OccupancyGrid, checked against ``bounds`` (and, when given, the node's own
    resolution) before its data is touched; raises GridMessageError when it is unusable."""
    info = msg.info
    q = info.origin.orientation
    position = (info.origin.position.x, info.origin.position.y, info.origin.position.z)
    try:
        bounds.check_grid(int(info.width), int(info.height), float(info.resolution), len(msg.data), position,
                          node_resolution)
    except InputRefused as err:
        raise GridMessageError(err.cause, err.detail) from None
    quat = (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in quat):
        raise GridMessageError("grid origin not finite", f"orientation {quat}")
    norm = math.sqrt(sum(v * v for v in quat))
    if norm < 1e-6:
        raise GridMessageError("grid origin orientation unusable", "a zero quaternion")
    qx, qy, qz, qw = (v / norm for v in quat)
    # A grid must lie in the ground plane: roll and pitch would tilt its cells.
    if abs(qx) > 1e-3 or abs(qy) > 1e-3:
        raise GridMessageError("grid not planar", "its origin has roll or pitch; grids must lie in the x-y plane")
    return GridGeometry(float(info.resolution), int(info.width), int(info.height), position[0], position[1],
                        yaw_from_quaternion(qx, qy, qz, qw))


def grid_from_msg(msg: OccupancyGrid, bounds: InputBounds = DEFAULT_BOUNDS,
                  node_resolution: float | None = None) -> tuple[np.ndarray, GridGeometry]:
    """OccupancyGrid -> (float32 risk array (rows, cols), NaN unknown; geometry).

    Raises GridMessageError for anything INTERFACES.md's input bounds refuse: an empty grid, a data
    length other than width x height, too many cells, a resolution not finite or too fine, an origin not
    finite, too far or not planar, a value outside -1..100.
    """
    geometry = geometry_from_msg(msg, bounds, node_resolution)
    raw = np.frombuffer(msg.data, dtype=np.int8)
    bad = (raw < -1) | (raw > 100)
    if bad.any():
        raise GridMessageError("grid values out of range",
                               f"{int(bad.sum())} cells outside -1..100 (first: {int(raw[bad][0])})")
    return risk_from_cells(raw.reshape(geometry.shape)), geometry


def msg_from_grid(risk: np.ndarray, geometry: GridGeometry, frame_id: str, stamp=None) -> OccupancyGrid:
    """(risk array 0..100 with NaN unknown, or int8 -1..100; geometry) -> OccupancyGrid in ``frame_id``."""
    if risk.shape != geometry.shape:
        raise ValueError(f"risk shape {risk.shape} does not match the geometry {geometry.shape}")
    cells = risk if risk.dtype == np.int8 else quantise_risk(risk)
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.info.resolution = float(geometry.resolution)
    msg.info.width = geometry.width
    msg.info.height = geometry.height
    msg.info.origin.position.x = float(geometry.origin_x)
    msg.info.origin.position.y = float(geometry.origin_y)
    qx, qy, qz, qw = quaternion_from_yaw(geometry.origin_yaw)
    msg.info.origin.orientation.x = qx
    msg.info.origin.orientation.y = qy
    msg.info.origin.orientation.z = qz
    msg.info.origin.orientation.w = qw
    # array('b', bytes) is ~1000x faster than assigning a list for large grids.
    msg.data = array.array("b", np.ascontiguousarray(cells).tobytes())
    return msg


def grid_in_frame(msg: OccupancyGrid, world_frame: str, bounds: InputBounds = DEFAULT_BOUNDS,
                  node_resolution: float | None = None) -> tuple[np.ndarray, GridGeometry]:
    """``grid_from_msg`` for a grid that must be in ``world_frame`` (there is no tf2 to move it)."""
    if msg.header.frame_id != world_frame:
        raise GridFrameError("grid in the wrong frame",
                             f"frame '{msg.header.frame_id}', expected world_frame '{world_frame}'")
    return grid_from_msg(msg, bounds, node_resolution)
