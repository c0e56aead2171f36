"""GeoTIFF DEMs through rasterio: read, slope with gdaldem's scaling, and placement in ``world_frame``.

The scaling from the DEM's horizontal units to metres is the one current
gdaldem computes by itself (GDAL >= 3.11, ``GDALDEMProcessing``): for a
projected CRS, the CRS's linear unit in metres; for a geographic CRS (FABDEM,
SRTM: EPSG:4326), ``yscale = angular unit (rad) * semi-major axis`` metres per
degree of latitude and ``xscale = yscale * cos(centre latitude of the raster)``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lrm_nav.core.geometry import bilinear
from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.layers.slope import SlopeTiers, horn_slope_deg, slope_tiers


class DemError(RuntimeError):
    """A DEM that cannot be used; the text says why."""


@dataclass
class Dem:
    elevation: np.ndarray  # metres, NaN where nodata; row 0 is the raster's first (usually northern) row
    transform: tuple  # GDAL geotransform (x0, dx, rx, y0, ry, dy) in CRS units
    geographic: bool
    xscale: float  # metres per CRS unit along x (east)
    yscale: float  # metres per CRS unit along y (north)
    crs_name: str

    @property
    def pixel_size_m(self) -> tuple[float, float]:
        return abs(self.transform[1]) * self.xscale, abs(self.transform[5]) * self.yscale


def _semi_major_axis(wkt: str) -> float:
    match = re.search(r'(?:SPHEROID|ELLIPSOID)\["[^"]*",\s*([0-9.eE+-]+)', wkt)
    if not match:
        raise DemError("the DEM's geographic CRS names no ellipsoid")
    return float(match.group(1))


def read_dem(path) -> Dem:
    """Read band 1 of a GeoTIFF DEM; raises DemError when missing, unreadable, rotated or without a CRS."""
    import rasterio
    from rasterio.errors import RasterioIOError

    path = Path(path)
    if not path.is_file():
        raise DemError(f"DEM file not found: {path}")
    try:
        with rasterio.open(path) as ds:
            if ds.crs is None:
                raise DemError(f"DEM {path} has no CRS; cannot place it in the world")
            gt = ds.transform.to_gdal()
            if gt[2] != 0.0 or gt[4] != 0.0:
                raise DemError(f"DEM {path} has a rotated geotransform; warp it north-up first")
            band = ds.read(1, masked=True)
            crs = ds.crs
            elevation = np.ma.filled(band.astype(np.float64), np.nan)
            height = ds.height
    except RasterioIOError as err:
        raise DemError(f"cannot read DEM {path}: {err}") from None
    if crs.is_geographic:
        _, angular = crs.units_factor
        yscale = angular * _semi_major_axis(crs.to_wkt())
        centre_lat = (gt[3] + height * gt[5] / 2.0) * angular  # radians
        xscale = yscale * math.cos(centre_lat)
    else:
        _, linear = crs.linear_units_factor
        xscale = yscale = float(linear)
    return Dem(elevation, gt, bool(crs.is_geographic), xscale, yscale, crs.to_string())


def dem_slope_deg(dem: Dem) -> np.ndarray:
    """Slope (degrees) of every DEM pixel, as gdaldem slope computes it."""
    width_m, height_m = dem.pixel_size_m
    return horn_slope_deg(dem.elevation, width_m, height_m)


def world_to_dem(dem: Dem, x, y, origin, yaw: float):
    """World points (m) to the DEM's CRS: world (0, 0) is ``origin`` (CRS units), world x is ``yaw`` rad
    counter-clockwise from the DEM's east. Geographic DEMs use a local tangent plane at the origin."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    east = math.cos(yaw) * x - math.sin(yaw) * y
    north = math.sin(yaw) * x + math.cos(yaw) * y
    if dem.geographic:
        per_degree_lat = dem.yscale
        per_degree_lon = dem.yscale * math.cos(math.radians(origin[1]))
        return origin[0] + east / per_degree_lon, origin[1] + north / per_degree_lat
    return origin[0] + east / dem.xscale, origin[1] + north / dem.yscale


def dem_centre(dem: Dem) -> tuple[float, float]:
    """The CRS coordinates of the DEM's centre."""
    rows, cols = dem.elevation.shape
    gt = dem.transform
    return gt[0] + cols * gt[1] / 2.0, gt[3] + rows * gt[5] / 2.0


def sample_on_grid(dem: Dem, values: np.ndarray, geometry: GridGeometry, origin, yaw: float) -> np.ndarray:
    """``values`` on the DEM's pixels (e.g. its slope) interpolated bilinearly at every cell centre of
    ``geometry`` (world frame); NaN outside the DEM or next to nodata."""
    x, y = geometry.cell_centers()
    X, Y = world_to_dem(dem, x, y, origin, yaw)
    gt = dem.transform
    # Fractional pixel coordinates, 0 at the centre of pixel 0.
    col = (X - gt[0]) / gt[1] - 0.5
    row = (Y - gt[3]) / gt[5] - 0.5
    return bilinear(values, col, row)


def slope_risk_grid(dem: Dem, origin, yaw: float, extent, resolution: float, tiers: SlopeTiers):
    """The slope layer: (risk 0..100 with NaN unknown, geometry, fraction covered) over ``extent`` [xmin,
    ymin, xmax, ymax] (world m) at ``resolution``. Raises DemError when the DEM covers none of the extent."""
    geometry = GridGeometry.covering(*extent, resolution)
    slope = sample_on_grid(dem, dem_slope_deg(dem), geometry, origin, yaw)
    covered = np.isfinite(slope)
    if not covered.any():
        raise DemError(f"the DEM does not cover the extent {list(extent)} (world m) placed at origin "
                       f"{list(origin)} with yaw {yaw}")
    return slope_tiers(slope, tiers), geometry, float(covered.mean())


@dataclass
class SlopeMap:
    """What ``slope_layer`` publishes, and where it came from."""

    risk: np.ndarray
    geometry: GridGeometry
    covered: float  # fraction of the extent the DEM covers
    dem: Dem
    origin: tuple  # the DEM CRS point that is world (0, 0)


def slope_layer_map(settings) -> SlopeMap:
    """The slope layer of ``SlopeLayerSettings``: its DEM read, placed and tiered over its extent."""
    if not settings.dem_file:
        raise DemError("dem_file is not set")
    dem = read_dem(settings.dem_file)
    origin = tuple(settings.dem_origin)
    if origin[0] != origin[0]:  # NaN: not given, so world (0, 0) is the DEM's centre
        origin = dem_centre(dem)
    risk, geometry, covered = slope_risk_grid(dem, origin, settings.dem_yaw, settings.area.extent,
                                              settings.window.resolution, settings.tiers)
    return SlopeMap(risk, geometry, covered, dem, origin)


def write_dem(path, elevation: np.ndarray, transform: tuple, crs: str, nodata: float = -9999.0) -> Path:
    """A one-band float32 GeoTIFF of ``elevation`` (row 0 the northern edge; NaN written as ``nodata``)
    with GDAL geotransform ``transform`` (x0, dx, rx, y0, ry, dy) in ``crs``."""
    import rasterio
    from rasterio.transform import Affine

    path = Path(path)
    data = np.where(np.isnan(elevation), nodata, elevation).astype(np.float32)
    with rasterio.open(path, "w", driver="GTiff", height=data.shape[0], width=data.shape[1], count=1,
                       dtype="float32", crs=crs, transform=Affine.from_gdal(*transform), nodata=nodata) as ds:
        ds.write(data, 1)
    return path
