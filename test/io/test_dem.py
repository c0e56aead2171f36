"""DEMs through rasterio: gdaldem's slope (checked against real GDAL), placement, tiers, and bad files."""

import math

import numpy as np
import pytest
import rasterio
from helpers.dem_files import geographic_dem, write_dem
from helpers.gdal_reference import LIBGDAL, gdaldem_slope
from rasterio.transform import Affine

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.layers.slope import SlopeTiers
from lrm_nav.io.dem import DemError, dem_centre, dem_slope_deg, read_dem, sample_on_grid, slope_risk_grid

TIERS = SlopeTiers()  # the paper's

needs_gdal = pytest.mark.skipif(LIBGDAL is None, reason="rasterio's bundled libgdal not found")
WGS84_A = 6378137.0


def rough_terrain(rows=40, cols=50, seed=3):
    rng = np.random.default_rng(seed)
    r, c = np.mgrid[0:rows, 0:cols]
    return 100 + 3.0 * np.sin(c / 4.0) + 2.0 * np.cos(r / 5.0) + rng.normal(0, 0.3, (rows, cols))


@needs_gdal
def test_projected_slope_matches_gdaldem(tmp_path):
    z = rough_terrain()
    z[10:13, 20:22] = np.nan
    src = write_dem(tmp_path / "dem.tif", z, Affine(5.0, 0, 500000.0, 0, -5.0, 4100000.0))
    ours = dem_slope_deg(read_dem(src))
    ref = gdaldem_slope(src, tmp_path / "ref.tif")
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(ref))  # same nodata, edges included
    assert np.nanmax(np.abs(ours - ref)) < 0.01
    assert np.nanmax(ours) > 10.0  # the terrain is not flat, so this compares something


@needs_gdal
def test_geographic_slope_matches_gdaldem_scaling(tmp_path):
    path = geographic_dem(tmp_path / "srtm_like.tif")
    dem = read_dem(path)
    assert dem.geographic
    # GDAL >= 3.11 scales a geographic DEM by itself: yscale = (pi / 180) * a, xscale = yscale * cos(lat_c).
    with rasterio.open(path) as ds:
        gt = ds.transform.to_gdal()
        lat_c = gt[3] + ds.height * gt[5] / 2.0
        z = ds.read(1).astype(np.float64)
        z[z == ds.nodata] = np.nan
    yscale = math.pi / 180.0 * WGS84_A
    assert dem.yscale == pytest.approx(yscale)
    assert dem.xscale == pytest.approx(yscale * math.cos(math.radians(lat_c)))
    # rasterio's GDAL (3.10) predates that, so give it the same DEM with those pixel sizes in metres.
    metric = write_dem(tmp_path / "metric.tif", z, Affine(gt[1] * dem.xscale, 0, 0, 0, gt[5] * yscale, 0),
                       crs="EPSG:3857")
    ref = gdaldem_slope(metric, tmp_path / "ref.tif")
    ours = dem_slope_deg(dem)
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(ref))
    assert np.nanmax(np.abs(ours - ref)) < 0.01
    # A plain with a valley's banks, and its void left unknown.
    assert np.isnan(ours).any() and 0.0 < np.nanmedian(ours) < 2.0 and np.nanmax(ours) > 5.0


def test_placement_by_origin_and_yaw(tmp_path):
    # A projected DEM: flat west of easting 1000, a 10% ramp (5.7 deg) east of it.
    cols = np.arange(60)
    east = 900.0 + 5.0 * (cols + 0.5)
    z = np.tile(np.where(east > 1000.0, (east - 1000.0) * 0.1, 0.0), (40, 1))
    path = write_dem(tmp_path / "ramp.tif", z, Affine(5.0, 0, 900.0, 0, -5.0, 2200.0))
    dem = read_dem(path)
    grid = GridGeometry.covering(-30.0, -30.0, 30.0, 30.0, 1.0)
    x, y = grid.cell_centers()
    # World (0, 0) at easting 1000, northing 2100; world x points north (yaw 90 degrees).
    slope = sample_on_grid(dem, dem_slope_deg(dem), grid, (1000.0, 2100.0), math.pi / 2)
    ramp = math.degrees(math.atan(0.1))
    # World y points west, so the ramp lies at y < 0; the Horn window (one 5 m pixel) and the bilinear
    # sampling (one more) blur the kink over |y| < 12.5 m.
    assert np.allclose(slope[y < -13.0], ramp, atol=1e-6)
    assert np.allclose(slope[y > 13.0], 0.0, atol=1e-6)
    risk, geometry, covered = slope_risk_grid(dem, (1000.0, 2100.0), math.pi / 2, [-30, -30, 30, 30], 1.0, TIERS)
    assert covered == 1.0
    assert set(np.unique(risk[y < -13.0])) == {50.0}
    assert set(np.unique(risk[y > 13.0])) == {0.0}


def test_cells_outside_the_dem_are_unknown(tmp_path):
    path = write_dem(tmp_path / "flat.tif", np.zeros((20, 20)), Affine(1.0, 0, 0.0, 0, -1.0, 20.0))
    dem = read_dem(path)
    risk, geometry, covered = slope_risk_grid(dem, (10.0, 10.0), 0.0, [-20, -5, 20, 5], 0.5, TIERS)
    x, _ = geometry.cell_centers()
    assert np.isnan(risk[np.abs(x) > 9.0]).all()
    assert (risk[np.abs(x) < 8.0] == 0.0).all()
    assert 0.3 < covered < 0.6


def test_geographic_placement(tmp_path):
    dem = read_dem(geographic_dem(tmp_path / "srtm_like.tif"))
    risk, geometry, covered = slope_risk_grid(dem, dem_centre(dem), 0.0, [-4000, -4000, 4000, 4000], 30.0, TIERS)
    assert covered > 0.5
    assert set(np.unique(risk[np.isfinite(risk)])) <= {0.0, 50.0, 80.0, 100.0}
    assert (risk == 0.0).mean() > 0.5 and (risk >= 50.0).any()  # mostly flat, the valley's banks steeper


def test_bad_files_give_one_clear_error(tmp_path):
    with pytest.raises(DemError, match="DEM file not found"):
        read_dem(tmp_path / "nope.tif")
    (tmp_path / "junk.tif").write_bytes(b"not a tiff")
    with pytest.raises(DemError, match="cannot read DEM"):
        read_dem(tmp_path / "junk.tif")
    no_crs = write_dem(tmp_path / "nocrs.tif", np.zeros((5, 5)), Affine(1.0, 0, 0, 0, -1.0, 5.0), crs=None)
    with pytest.raises(DemError, match="has no CRS"):
        read_dem(no_crs)
    dem = read_dem(write_dem(tmp_path / "small.tif", np.zeros((5, 5)), Affine(1.0, 0, 0, 0, -1.0, 5.0)))
    with pytest.raises(DemError, match="does not cover the extent"):
        slope_risk_grid(dem, (0.0, 0.0), 0.0, [100, 100, 110, 110], 1.0, TIERS)
