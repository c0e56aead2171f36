"""The one grid geometry every layer and the fused map share.

A grid is a row-major array ``data[row, col]`` over a geometry: ``resolution``
metres per cell, ``width`` columns along the grid's x axis, ``height`` rows
along its y axis, and the origin pose (x, y, yaw) of the lower-left corner of
cell (0, 0) in ``world_frame``, exactly as ``nav_msgs/OccupancyGrid`` defines
it. Risk arrays in the core are float: 0..100 is risk, NaN is unknown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.bounds import check_allocation
from lrm_nav.core.settings import nested, setting

# Lets 10.0 / 0.30 count as 34 cells, not 35 from float noise (33.333...).
_CELL_EPS = 1e-9
# The risk of a known obstacle (a grid's 100): it stays lethal through every resampling and fusion rule.
LETHAL = 100.0


def lattice_floor(value: float, resolution: float, tolerance: float = 0.0) -> float:
    """``value`` snapped down to a multiple of ``resolution`` (the windows' lattice, so that grids built by
    different layers and poses line up cell for cell); ``tolerance`` (in cells) lets a value a rounding
    error below a multiple count as on it."""
    return math.floor(value / resolution + tolerance) * resolution


@dataclass(frozen=True)
class FrameSettings:
    """The one fixed frame every grid and pose is expressed in (there is no tf2 in this stack)."""

    world_frame: str = setting("map", "fixed frame of every grid and pose; other frames are refused")


@dataclass(frozen=True)
class WindowSettings:
    """The live window every grid node shares: its size and resolution, in ``world_frame``."""

    frame: FrameSettings = nested(FrameSettings)
    resolution: float = setting(0.30, "cell size of the live windows (the paper's 0.30 m)", "m")
    window_size: float = setting(10.0, "side of the square live window centred on the chair", "m")

    @property
    def world_frame(self) -> str:
        return self.frame.world_frame

    def validate(self) -> None:
        if not self.resolution > 0.0:
            raise ValueError(f"resolution must be positive, got {self.resolution}")
        if not self.window_size >= self.resolution:
            raise ValueError(f"window_size must be at least one cell, got {self.window_size}")

    def around(self, x: float, y: float) -> GridGeometry:
        """The window geometry centred on (x, y)."""
        return GridGeometry.rolling_window(x, y, self.window_size, self.resolution)


@dataclass(frozen=True)
class GridGeometry:
    """Geometry of a grid: resolution (m), shape (cells), origin pose in the world frame."""

    resolution: float
    width: int
    height: int
    origin_x: float = 0.0
    origin_y: float = 0.0
    origin_yaw: float = 0.0

    def __post_init__(self):
        if not (math.isfinite(self.resolution) and self.resolution > 0.0):
            raise ValueError(f"resolution must be a positive number of metres, got {self.resolution}")
        if self.width < 0 or self.height < 0:
            raise ValueError(f"grid shape must not be negative, got {self.width}x{self.height}")
        if not all(math.isfinite(v) for v in (self.origin_x, self.origin_y, self.origin_yaw)):
            raise ValueError("grid origin must be finite")

    @property
    def shape(self) -> tuple[int, int]:
        """Array shape (rows, cols) = (height, width)."""
        return (self.height, self.width)

    @classmethod
    def rolling_window(cls, center_x: float, center_y: float, size: float, resolution: float) -> GridGeometry:
        """The square live window of ``size`` metres centred on (center_x, center_y).

        ceil(size / resolution) cells a side; the origin is snapped down to a
        multiple of ``resolution`` so that windows built around different poses
        (and by different layers) line up cell for cell, as Nav2's rolling window does.
        """
        if not (size > 0.0):
            raise ValueError(f"window size must be positive, got {size}")
        cells = int(math.ceil(size / resolution - _CELL_EPS))
        half = cells * resolution / 2.0
        origin_x = lattice_floor(center_x - half, resolution, _CELL_EPS)
        origin_y = lattice_floor(center_y - half, resolution, _CELL_EPS)
        return cls(resolution, cells, cells, origin_x, origin_y, 0.0)

    @classmethod
    def covering(cls, xmin: float, ymin: float, xmax: float, ymax: float, resolution: float) -> GridGeometry:
        """An axis-aligned grid whose cells cover the extent [xmin, xmax] x [ymin, ymax]."""
        if not (xmax > xmin and ymax > ymin):
            raise ValueError(f"extent must have xmax > xmin and ymax > ymin, got {[xmin, ymin, xmax, ymax]}")
        width = int(math.ceil((xmax - xmin) / resolution - _CELL_EPS))
        height = int(math.ceil((ymax - ymin) / resolution - _CELL_EPS))
        return cls(resolution, width, height, xmin, ymin, 0.0)

    def world_to_grid(self, x, y):
        """World points to continuous grid coordinates (u, v) in cells: cell (c, r) spans [c, c+1) x [r, r+1)."""
        dx = np.asarray(x, dtype=np.float64) - self.origin_x
        dy = np.asarray(y, dtype=np.float64) - self.origin_y
        if self.origin_yaw != 0.0:
            c, s = math.cos(self.origin_yaw), math.sin(self.origin_yaw)
            dx, dy = c * dx + s * dy, -s * dx + c * dy
        return dx / self.resolution, dy / self.resolution

    def world_to_cell(self, x, y):
        """World points (m) to integer (col, row); points off the grid get indices outside 0..width/height-1."""
        u, v = self.world_to_grid(x, y)
        return np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)

    def cell_to_world(self, col, row):
        """Integer (col, row) to the world coordinates (m) of the cell centres."""
        u = (np.asarray(col, dtype=np.float64) + 0.5) * self.resolution
        v = (np.asarray(row, dtype=np.float64) + 0.5) * self.resolution
        if self.origin_yaw != 0.0:
            c, s = math.cos(self.origin_yaw), math.sin(self.origin_yaw)
            u, v = c * u - s * v, s * u + c * v
        return u + self.origin_x, v + self.origin_y

    def contains_cell(self, col, row):
        """True where (col, row) is a cell of this grid."""
        col = np.asarray(col)
        row = np.asarray(row)
        return (col >= 0) & (col < self.width) & (row >= 0) & (row < self.height)

    def cell_centers(self):
        """World (x, y) of every cell centre, each an array of shape (height, width)."""
        check_allocation(self.width * self.height, "the cell centres of a grid")
        rows, cols = np.mgrid[0 : self.height, 0 : self.width]
        return self.cell_to_world(cols, rows)

    def same_lattice(self, other: GridGeometry) -> bool:
        """True when both grids are the same geometry (cell for cell)."""
        return (
            self.shape == other.shape
            and math.isclose(self.resolution, other.resolution, rel_tol=1e-6)
            and math.isclose(self.origin_x, other.origin_x, abs_tol=1e-5)
            and math.isclose(self.origin_y, other.origin_y, abs_tol=1e-5)
            and math.isclose(self.origin_yaw, other.origin_yaw, abs_tol=1e-6)
        )


def sample(data: np.ndarray, geometry: GridGeometry, x, y, outside=np.nan) -> np.ndarray:
    """Values of ``data`` (on ``geometry``) at world points (x, y); ``outside`` where a point is off the grid."""
    col, row = geometry.world_to_cell(x, y)
    inside = geometry.contains_cell(col, row)
    out = np.full(np.shape(col), outside, dtype=np.result_type(data.dtype, np.float32))
    out[inside] = data[row[inside], col[inside]]
    return out


def _cell_shift(src: GridGeometry, dst: GridGeometry):
    """(columns, rows) from src's origin to dst's when both are axis-aligned on one lattice; else None."""
    if src.origin_yaw != 0.0 or dst.origin_yaw != 0.0 or not math.isclose(src.resolution, dst.resolution,
                                                                           rel_tol=1e-9):
        return None
    dc = (dst.origin_x - src.origin_x) / src.resolution
    dr = (dst.origin_y - src.origin_y) / src.resolution
    if abs(dc - round(dc)) > 1e-4 or abs(dr - round(dr)) > 1e-4:
        return None
    return int(round(dc)), int(round(dr))


def resample(data: np.ndarray, src: GridGeometry, dst: GridGeometry) -> np.ndarray:
    """Resample a float risk grid (NaN unknown) from ``src`` onto ``dst``; cells off the source are NaN.

    Same lattice: a copy. Otherwise each destination cell is sampled at k x k
    points spread over it and takes the highest known value among them, so that
    shrinking a fine grid onto a coarse window never loses a small obstacle; NaN
    only where no sample is known. The samples form one lattice of spacing
    dst.resolution / k; k is chosen so that every source cell holds one: spacing
    below a source cell's side when the grids are aligned (below, not equal: samples
    spaced exactly one side apart can fall on both edges of a cell and round out of
    it on both), below side / sqrt(2) when the source is turned against the
    destination (a turned square of side s only surely holds a lattice point that close).
    """
    if data.shape != src.shape:
        raise ValueError(f"data shape {data.shape} does not match the grid geometry {src.shape}")
    check_allocation(dst.width * dst.height, "a resampled grid")
    if src.same_lattice(dst):
        return np.array(data, dtype=np.float32, copy=True)
    shift = _cell_shift(src, dst)
    if shift is not None:
        # The same lattice, shifted by whole cells (rolling windows over a site map): a slice copy.
        dc, dr = shift
        out = np.full(dst.shape, np.nan, dtype=np.float32)
        r0, r1 = max(0, -dr), min(dst.height, src.height - dr)
        c0, c1 = max(0, -dc), min(dst.width, src.width - dc)
        if r0 < r1 and c0 < c1:
            out[r0:r1, c0:c1] = data[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        return out
    turn = (src.origin_yaw - dst.origin_yaw) % (math.pi / 2)
    aligned = min(turn, math.pi / 2 - turn) < 1e-6
    k = int(math.floor(dst.resolution / src.resolution * (1.0 if aligned else math.sqrt(2.0)) + 1e-6)) + 1
    # Each destination cell takes k x k samples: a source far finer than the destination costs k squared.
    check_allocation(dst.width * dst.height * k * k, f"resampling a {src.resolution:g} m grid onto {dst.resolution:g} m")
    # Sub-sample offsets inside a destination cell, in cells: (i + 0.5) / k - 0.5 around the centre.
    offsets = (np.arange(k) + 0.5) / k - 0.5
    rows, cols = np.mgrid[0 : dst.height, 0 : dst.width]
    sub_cols, sub_rows = np.broadcast_arrays(
        cols[..., None, None] + offsets[None, None, None, :],
        rows[..., None, None] + offsets[None, None, :, None],
    )
    x, y = dst.cell_to_world(sub_cols, sub_rows)
    values = sample(np.asarray(data, dtype=np.float32), src, x, y)
    # fmax ignores NaN unless every operand is NaN: the max over the known samples.
    return np.fmax.reduce(values.reshape(dst.height, dst.width, k * k), axis=2).astype(np.float32)


def quantise_risk(risk: np.ndarray) -> np.ndarray:
    """A float risk grid (NaN unknown) as an ``OccupancyGrid`` carries it: int8, -1 unknown, else
    round(clip(risk, 0, 100)) with halves rounded up."""
    values = np.asarray(risk, dtype=np.float32)
    return np.where(np.isnan(values), -1, np.floor(np.clip(values, 0.0, 100.0) + 0.5)).astype(np.int8)


def risk_from_cells(cells: np.ndarray) -> np.ndarray:
    """int8 cells (-1 unknown, 0..100) back to float32 risk with NaN unknown."""
    risk = np.asarray(cells).astype(np.float32)
    risk[risk < 0] = np.nan
    return risk
