"""Terrain slope risk from a DEM: Horn's slope in degrees, then the paper's tiers.

Slope follows GDAL's ``gdaldem slope`` (Horn 1981): for the 3x3 window

    a b c
    d e f
    g h i

dz/dx = ((a + 2d + g) - (c + 2f + i)) / (8 * pixel width in metres),
dz/dy = ((g + 2h + i) - (a + 2b + c)) / (8 * pixel height in metres),
slope = atan(sqrt(dz/dx^2 + dz/dy^2)). A pixel whose window touches nodata or
the raster's edge has no slope (NaN), as gdaldem without -compute_edges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lrm_nav.core.settings import setting


@dataclass(frozen=True)
class SlopeTiers:
    """The paper's slope tiers: ADA ramp limit (1:12, about 4.8 degrees), the Q500M's rated 8 degrees,
    ISO 7176-2 stability about 20 degrees."""

    tier_bounds: tuple[float, ...] = setting((5.0, 8.0, 20.0), "slope tier boundaries, increasing", "deg")
    tier_risks: tuple[float, ...] = setting((0.0, 50.0, 80.0, 100.0), "risk of each tier (one more than bounds)",
                                            "0..100")

    def validate(self) -> None:
        validate_tiers(self.tier_bounds, self.tier_risks)


def horn_slope_deg(elevation: np.ndarray, pixel_width_m: float, pixel_height_m: float) -> np.ndarray:
    """Slope (degrees) of every pixel of ``elevation`` (metres, NaN nodata), by Horn's method.

    ``pixel_width_m`` / ``pixel_height_m``: ground size of one pixel (m). NaN
    where the 3x3 window holds nodata or runs off the raster.
    """
    z = np.asarray(elevation, dtype=np.float64)
    out = np.full(z.shape, np.nan)
    if z.shape[0] < 3 or z.shape[1] < 3:
        return out
    a, b, c = z[:-2, :-2], z[:-2, 1:-1], z[:-2, 2:]
    d, f = z[1:-1, :-2], z[1:-1, 2:]
    g, h, i = z[2:, :-2], z[2:, 1:-1], z[2:, 2:]
    dzdx = ((a + 2 * d + g) - (c + 2 * f + i)) / (8.0 * abs(pixel_width_m))
    dzdy = ((g + 2 * h + i) - (a + 2 * b + c)) / (8.0 * abs(pixel_height_m))
    # NaN in any neighbour propagates; 0 * e carries a nodata centre too (Horn does not use e).
    out[1:-1, 1:-1] = np.degrees(np.arctan(np.hypot(dzdx, dzdy))) + 0.0 * z[1:-1, 1:-1]
    return out


def slope_tiers(slope_deg: np.ndarray, tiers: SlopeTiers = SlopeTiers()) -> np.ndarray:
    """Risk 0..100 of each slope (degrees): below bounds[0] -> risks[0], [bounds[i-1], bounds[i]) -> risks[i],
    bounds[-1] and above -> risks[-1]; NaN (unknown) stays NaN."""
    bounds = np.asarray(tiers.tier_bounds, dtype=np.float64)
    risks = np.asarray(tiers.tier_risks, dtype=np.float64)
    validate_tiers(bounds, risks)
    slope = np.asarray(slope_deg, dtype=np.float64)
    risk = risks[np.digitize(np.nan_to_num(slope, nan=0.0), bounds, right=False)]
    return np.where(np.isnan(slope), np.nan, risk).astype(np.float32)


def validate_tiers(bounds, risks) -> None:
    """Raise ValueError unless bounds increase and there is one more risk (0..100) than bounds."""
    bounds = np.asarray(bounds, dtype=np.float64)
    risks = np.asarray(risks, dtype=np.float64)
    if bounds.ndim != 1 or bounds.size == 0 or np.any(np.diff(bounds) <= 0):
        raise ValueError(f"tier_bounds must be increasing degrees, got {bounds.tolist()}")
    if risks.shape != (bounds.size + 1,):
        raise ValueError(f"tier_risks needs {bounds.size + 1} values for {bounds.size} bounds, got {risks.tolist()}")
    if np.any((risks < 0) | (risks > 100)):
        raise ValueError(f"tier_risks must lie in 0..100, got {risks.tolist()}")
