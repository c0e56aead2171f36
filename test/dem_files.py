"""Writing small GeoTIFF DEMs for tests."""

import numpy as np
import rasterio
from rasterio.transform import Affine

SHARED_DEM = __import__("pathlib").Path(__file__).resolve().parents[2] / "shared" / "data" / "pysheds_dem.tif"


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
