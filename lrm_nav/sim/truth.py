"""The ground-truth risk of a world, for the evaluation: what each cell really costs the chair."""

from __future__ import annotations

import numpy as np

from lrm_nav.core.fusion import noisy_or
from lrm_nav.core.grid import LETHAL, GridGeometry
from lrm_nav.core.layers.slope import SlopeTiers, slope_tiers
from lrm_nav.core.layers.static import polygon_mask
from lrm_nav.core.layers.terrain import CostTable
from lrm_nav.sim.layout import SURFACE_ADE, WALL_THICKNESS
from lrm_nav.sim.world import World


def surface_costs(table: CostTable) -> np.ndarray:
    """Traversability cost 0..100 of each surface kind, from the ADE20K cost table (a dropped class: 0)."""
    return np.nan_to_num(table.costs[SURFACE_ADE], nan=0.0).astype(np.float32)


def true_risk(world: World, geometry: GridGeometry, table: CostTable, tiers: SlopeTiers) -> np.ndarray:
    """The ground-truth risk map 0..100 on ``geometry``: the true slope's tier and the surface's cost
    combined by Noisy-OR, tent walls (and a wall's thickness round them) and keep-outs 100. One map for
    every method under evaluation."""
    x, y = geometry.cell_centers()
    _, gx, gy = world.ground(x, y)
    slope = slope_tiers(np.degrees(np.arctan(np.hypot(gx, gy))), tiers) / 100.0
    terrain = surface_costs(table)[world.surface(x, y)] / 100.0
    risk = noisy_or(np.stack([slope, terrain]).astype(np.float32)) * 100.0
    margin = WALL_THICKNESS
    for box in world.wall_boxes():
        inside = ((x >= box[0] - margin) & (x <= box[1] + margin) & (y >= box[2] - margin)
                  & (y <= box[3] + margin))
        risk[inside] = LETHAL
    for polygon in world.keepouts:
        risk[polygon_mask(geometry, polygon)] = LETHAL
    return risk.astype(np.float32)
