# slope_layer: terrain slope tiers from a DEM (INTERFACES.md; the paper's "Terrain slope").
slope_layer:
  ros__parameters:
    world_frame: map
    # A GeoTIFF DEM in any CRS: projected (metres) or geographic (FABDEM / SRTM, EPSG:4326).
    dem_file: ""
    # The point of the DEM's CRS (metres, or lon/lat for a geographic CRS) that is world (0, 0);
    # leave NaN for the DEM's centre.
    dem_origin: [.nan, .nan]
    dem_yaw: 0.0            # rad, world x axis counter-clockwise from the DEM's east
    extent: [-50.0, -50.0, 50.0, 50.0]   # world m: xmin, ymin, xmax, ymax
    resolution: 0.30
    # Degrees: ADA ramp limit (1:12 ~ 4.8), Q500M rated maximum 8, ISO 7176-2 stability ~20.
    tier_bounds: [5.0, 8.0, 20.0]
    tier_risks: [0.0, 50.0, 80.0, 100.0]
