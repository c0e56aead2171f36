"""Writing GeoTIFF DEMs for tests, among them a geographic one like FABDEM's or SRTM's tiles.

No real DEM whose licence fits ours (Apache-2.0) is at hand: the pysheds DEM we found is GPL-3.0, so
the geographic DEM is generated here instead, shaped as a real SRTM-derived tile is stored.
"""

import numpy as np
import rasterio
from rasterio.transform import Affine

NODATA_INT16 = -32768


def write_dem(path, elevation, transform: Affine, crs="EPSG:32633", nodata=-9999.0, dtype="float32"):
    """A one-band GeoTIFF at ``path``; NaN in ``elevation`` is written as ``nodata``. crs=None writes none."""
    data = np.where(np.isnan(elevation), nodata, elevation).astype(dtype)
    profile = dict(driver="GTiff", height=data.shape[0], width=data.shape[1], count=1, dtype=dtype,
                   transform=transform, nodata=nodata)
    if crs is not None:
        profile["crs"] = crs
    with rasterio.open(path, "w", **profile) as ds:
        ds.write(data, 1)
    return path


def geographic_dem(path, rows=240, cols=240, seed=5):
    """A DEM stored as SRTM-derived tiles are: EPSG:4326, 3 arc-second pixels (about 92 m), int16 whole
    metres with nodata -32768, north-up. Its ground is a gently rolling plain (about 1100-1160 m, as
    round Lake Victoria) cut by a river valley whose banks reach 5-12 degrees, and a patch of void (no
    data, as SRTM has over water and in radar shadow). Centred near 32.9 E, 0.9 N."""
    rng = np.random.default_rng(seed)
    step = 3.0 / 3600.0  # degrees
    lon0, lat0 = 32.8, 1.0
    r, c = np.mgrid[0:rows, 0:cols].astype(np.float64)
    x, y = c * 92.0, r * 92.0  # metres, roughly
    plain = 1130.0 + 8.0 * np.sin(x / 2100.0) * np.cos(y / 1700.0) + 4.0 * np.sin((x + y) / 900.0)
    valley_axis = 0.5 * cols * 92.0 + 1500.0 * np.sin(y / 4000.0)
    distance = np.abs(x - valley_axis)
    valley = -25.0 * np.clip(1.0 - distance / 300.0, 0.0, None) ** 1.5  # banks of about 5-12 degrees
    noise = rng.normal(0.0, 0.6, (rows, cols))
    z = np.round(plain + valley + noise)
    z[30:42, 150:175] = np.nan  # a void
    transform = Affine(step, 0.0, lon0, 0.0, -step, lat0)
    return write_dem(path, z, transform, crs="EPSG:4326", nodata=NODATA_INT16, dtype="int16")
