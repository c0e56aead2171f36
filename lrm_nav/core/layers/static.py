"""Static obstacles from the prior map: a point cloud in the world frame -> risk per cell, plus keep-outs.

As the paper's RTAB-Map pipeline does, heights are the points' z in
``world_frame`` (whose z = 0 is the ground): a point between ``z_min`` and
``z_max`` (the chair's vertical clearance band) makes its cell 100; a cell
with returns only below ``z_min`` (ground) is observed free, 0; a cell with
no return below ``z_max`` was never observed, unknown (NaN).
"""

from __future__ import annotations

import numpy as np

from lrm_nav.core.grid import GridGeometry

LETHAL = 100.0


def static_grid(points: np.ndarray, geometry: GridGeometry, z_min: float, z_max: float) -> np.ndarray:
    """Risk (0, 100 or NaN unknown) of every cell of ``geometry`` from world points (n, 3)."""
    if not z_max > z_min:
        raise ValueError(f"z_max ({z_max}) must exceed z_min ({z_min})")
    risk = np.full(geometry.shape, np.nan, dtype=np.float32)
    if len(points) == 0:
        return risk
    col, row = geometry.world_to_cell(points[:, 0], points[:, 1])
    inside = geometry.contains_cell(col, row)
    z = points[inside, 2]
    flat = row[inside] * geometry.width + col[inside]
    cells = risk.reshape(-1)
    cells[flat[z < z_min]] = 0.0
    cells[flat[(z >= z_min) & (z <= z_max)]] = LETHAL
    return risk


def polygon_mask(geometry: GridGeometry, polygon) -> np.ndarray:
    """Cells of ``geometry`` inside ``polygon`` [(x, y), ...] (world m) or crossed by its edges.

    The edges are drawn too, so a thin keep-out boundary can never be slipped through between cell centres.
    """
    poly = np.asarray(polygon, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise ValueError(f"a keep-out polygon needs at least 3 [x, y] points, got {polygon!r}")
    x, y = geometry.cell_centers()
    inside = np.zeros(geometry.shape, dtype=bool)
    # Even-odd rule over all edges at once per edge (few edges, many cells).
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0)):
        crosses = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (x < x_at)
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
