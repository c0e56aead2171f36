"""slope_layer as its own process: a DEM the test writes in, the latched slope map out over DDS."""

import time

import numpy as np
from helpers.dem_files import write_dem
from nav_msgs.msg import OccupancyGrid
from rasterio.transform import Affine

from lrm_nav.io.ros import LATCHED_QOS
from lrm_nav.orchestration.process import wait_for


def write_params(path, dem_file, extra=""):
    path.write_text(f"""
slope_layer:
  ros__parameters:
    world_frame: map
    dem_file: "{dem_file}"
    dem_origin: [1000.0, 2000.0]
    dem_yaw: 0.0
    extent: [-20.0, -10.0, 20.0, 10.0]
    resolution: 0.5
    tier_bounds: [5.0, 8.0, 20.0]
    tier_risks: [0.0, 50.0, 80.0, 100.0]
{extra}""")
    return path


def test_slope_map_is_published_latched_with_the_tiers(ros, launch, tmp_path):
    # 2 m pixels, easting 960..1040: flat west of 990, 12% (6.8 deg, tier 50) to 1010, 60% (31 deg, 100) east.
    east = 960.0 + 2.0 * (np.arange(40) + 0.5)
    profile = np.where(east < 990, 0.0, np.where(east < 1010, (east - 990) * 0.12, 2.4 + (east - 1010) * 0.6))
    z = np.tile(profile, (20, 1))
    z[:2, :] = np.nan  # the northernmost 4 m are nodata: unknown, never 0
    dem = write_dem(tmp_path / "dem.tif", z, Affine(2.0, 0, 960.0, 0, -2.0, 2020.0))
    proc = launch("slope_layer", params_file=write_params(tmp_path / "slope.yaml", dem))
    assert wait_for(lambda: "published" in proc.log(), 20.0), proc.log()
    time.sleep(0.5)
    # Subscribed only after the map went out: the latched QoS must still deliver it.
    grids = ros.collect(OccupancyGrid, "/lrm/risk/slope", LATCHED_QOS)
    assert wait_for(lambda: grids, 10.0), "latched slope map never arrived"
    msg = grids[0]
    assert msg.header.frame_id == "map"
    assert (msg.info.width, msg.info.height, msg.info.resolution) == (80, 40, 0.5)
    assert (msg.info.origin.position.x, msg.info.origin.position.y) == (-20.0, -10.0)
    risk = np.array(msg.data).reshape(40, 80)
    # World x = easting - 1000, y = northing - 2000; columns by hand: x = -20 + 0.5 * (col + 0.5).
    flat, ramp, cliff = risk[20, 10], risk[20, 40], risk[20, 70]  # x = -14.75, 0.25, 15.25
    assert (flat, ramp, cliff) == (0, 50, 100)
    # Nodata north of northing 2016 (world y > 16) lies outside this extent; the south edge of the DEM
    # is at y = -20, also outside: every cell is known here.
    assert (risk >= 0).all()
    assert proc.alive()


def test_nodata_is_published_unknown(ros, launch, tmp_path):
    z = np.zeros((20, 40))
    z[:5, :] = np.nan  # northings 2010..2020: world y 10..20, plus the Horn window one pixel further
    dem = write_dem(tmp_path / "dem.tif", z, Affine(2.0, 0, 960.0, 0, -2.0, 2020.0))
    params = write_params(tmp_path / "slope.yaml", dem).read_text().replace(
        "extent: [-20.0, -10.0, 20.0, 10.0]", "extent: [-20.0, 0.0, 20.0, 20.0]")
    (tmp_path / "slope.yaml").write_text(params)
    grids = ros.collect(OccupancyGrid, "/lrm/risk/slope", LATCHED_QOS)
    launch("slope_layer", params_file=tmp_path / "slope.yaml")
    assert wait_for(lambda: grids, 20.0)
    risk = np.array(grids[0].data).reshape(40, 80)
    y = 0.0 + 0.5 * (np.arange(40) + 0.5)
    assert (risk[y > 10.0] == -1).all()  # nodata -> unknown
    assert (risk[y < 6.0] == 0).all()


def test_unusable_inputs_are_one_fatal_line_and_nothing_published(ros, launch, tmp_path):
    grids = ros.collect(OccupancyGrid, "/lrm/risk/slope", LATCHED_QOS)
    no_crs = write_dem(tmp_path / "nocrs.tif", np.zeros((5, 5)), Affine(1.0, 0, 0, 0, -1.0, 5.0), crs=None)
    far = write_dem(tmp_path / "far.tif", np.zeros((5, 5)), Affine(1.0, 0, 0, 0, -1.0, 5.0))
    cases = {
        "missing": (tmp_path / "missing.tif", "DEM file not found"),
        "no_crs": (no_crs, "has no CRS"),
        "not_covering": (far, "does not cover the extent"),
    }
    procs = {name: launch("slope_layer", params_file=write_params(tmp_path / f"{name}.yaml", path))
             for name, (path, _) in cases.items()}
    for name, proc in procs.items():
        assert wait_for(lambda: not proc.alive(), 20.0), f"{name}: still running"
        assert proc.returncode() == 1
        log = proc.log()
        assert cases[name][1] in log, log
        assert log.count("slope map not published") == 1 and "Traceback" not in log
    time.sleep(0.5)
    assert not grids
