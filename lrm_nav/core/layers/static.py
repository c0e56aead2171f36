"""Static obstacles from the prior map: a point cloud in the world frame -> risk per cell, plus keep-outs.

As the paper's RTAB-Map pipeline does, heights are the points' z in
``world_frame`` (whose z = 0 is the ground): a point between ``z_min`` and
``z_max`` (the chair's vertical clearance band) makes its cell 100; a cell
with returns only below ``z_min`` (ground) is observed free, 0; a cell with
no return below ``z_max`` was never observed, unknown (NaN).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import yaml

from lrm_nav.core.bounds import check_allocation
from lrm_nav.core.geometry import points_in_polygon
from lrm_nav.core.grid import LETHAL, GridGeometry
from lrm_nav.core.settings import setting


@dataclass(frozen=True)
class StaticSettings:
    """The clearance band that makes a point an obstacle, and the zones that are always lethal."""

    z_min: float = setting(0.05, "points below this (world z) are ground", "m")
    z_max: float = setting(1.80, "points above this are above the chair's clearance with a seated patient", "m")
    keepout: str = setting("", "biohazard zone boundaries, always lethal: a YAML list of polygons of [x, y] "
                               "world points, as Nav2 writes footprints", "m")

    def validate(self) -> None:
        if not self.z_max > self.z_min:
            raise ValueError(f"z_max ({self.z_max}) must exceed z_min ({self.z_min})")
        parse_keepouts(self.keepout)

    def keepouts(self) -> list:
        return parse_keepouts(self.keepout)


def parse_keepouts(text: str) -> list:
    """``keepout`` as Nav2 writes footprints: a YAML/JSON string, a list of polygons of [x, y] points."""
    if not text.strip():
        return []
    try:
        polygons = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError(f"keepout is not a list of polygons: {err}") from None
    if not isinstance(polygons, list):
        raise ValueError(f"keepout must be a list of polygons [[[x, y], ...], ...], got {text!r}")
    for polygon in polygons:
        _polygon_array(polygon)  # raises with the reason when a polygon is malformed
    return polygons


def _polygon_array(polygon) -> np.ndarray:
    try:
        poly = np.asarray(polygon, dtype=np.float64)
    except (TypeError, ValueError):
        poly = np.zeros((0,))
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.isfinite(poly).all():
        raise ValueError(f"a keep-out polygon needs at least 3 finite [x, y] points, got {polygon!r}")
    return poly


def static_grid(points: np.ndarray, geometry: GridGeometry, band: StaticSettings) -> np.ndarray:
    """Risk (0, 100 or NaN unknown) of every cell of ``geometry`` from world points (n, 3)."""
    check_allocation(geometry.width * geometry.height, "a static map")
    risk = np.full(geometry.shape, np.nan, dtype=np.float32)
    if len(points) == 0:
        return risk
    col, row = geometry.world_to_cell(points[:, 0], points[:, 1])
    inside = geometry.contains_cell(col, row)
    z = points[inside, 2]
    flat = row[inside] * geometry.width + col[inside]
    cells = risk.reshape(-1)
    cells[flat[z < band.z_min]] = 0.0
    cells[flat[(z >= band.z_min) & (z <= band.z_max)]] = LETHAL
    return risk


def polygon_mask(geometry: GridGeometry, polygon) -> np.ndarray:
    """Cells of ``geometry`` inside ``polygon`` [(x, y), ...] (world m) or crossed by its edges.

    The edges are drawn too, so a thin keep-out boundary can never be slipped through between cell centres.
    """
    poly = _polygon_array(polygon)
    x, y = geometry.cell_centers()
    inside = points_in_polygon(poly, x, y)
    # Edge cells: sample each edge every half cell.
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0)):
        steps = max(2, int(np.ceil(np.hypot(x2 - x1, y2 - y1) / (geometry.resolution / 2))) + 1)
        t = np.linspace(0.0, 1.0, steps)
        col, row = geometry.world_to_cell(x1 + t * (x2 - x1), y1 + t * (y2 - y1))
        ok = geometry.contains_cell(col, row)
        inside[row[ok], col[ok]] = True
    return inside


def apply_keepouts(risk: np.ndarray, geometry: GridGeometry, keepouts) -> np.ndarray:
    """``risk`` with every keep-out polygon (biohazard zone boundaries) set lethal."""
    out = risk.copy()
    for polygon in keepouts:
        out[polygon_mask(geometry, polygon)] = LETHAL
    return out


def static_layer(points: np.ndarray, geometry: GridGeometry, settings: StaticSettings) -> np.ndarray:
    """What ``static_layer`` publishes: the cloud's obstacles on ``geometry`` with the keep-outs lethal."""
    return apply_keepouts(static_grid(points, geometry, settings), geometry, settings.keepouts())
