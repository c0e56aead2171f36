"""Every node starts from its shipped params file in config/ (with only the site-specific paths given)."""

import pytest
from dem_files import SHARED_DEM

from lrm_nav.io.paths import config_path
from lrm_nav.io.ply import write_ply_points
from lrm_nav.process import wait_for

CASES = {
    "risk_fusion": ("risk_fusion.yaml", {}, "fusing slope"),
    "slope_layer": ("slope_layer.yaml", {"dem_file": str(SHARED_DEM)}, "published"),
    "terrain_layer": ("terrain_layer.yaml", {"label_source": "topic"}, "terrain from segmentation topics"),
    "dynamic_layer": ("dynamic_layer.yaml", {}, "moving hazards from cameras"),
    "mppi_controller": ("mppi_controller.yaml", {}, "MPPI 1000 x 40"),
    "q500m_base": ("q500m.yaml", {}, "Q500M base (fake)"),
}


@pytest.mark.parametrize("node", sorted(CASES) + ["static_layer"])
def test_node_starts_from_its_config(node, launch, tmp_path):
    if node == "static_layer":
        ply = write_ply_points(tmp_path / "map.ply", [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
        config, params, expect = "static_layer.yaml", {"map_file": str(ply)}, "static map from"
    else:
        config, params, expect = CASES[node]
    proc = launch(node, params_file=config_path(config), params=params)
    assert wait_for(lambda: expect in proc.log() or not proc.alive(), 60.0)
    assert proc.alive(), proc.log()
    assert expect in proc.log()
