"""Every node starts from its shipped params file in config/ (with only the site-specific paths given),
and declares exactly the parameters of its settings class, with their defaults."""

import pytest
from dem_files import SHARED_DEM
from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from lrm_nav.core.settings import to_flat
from lrm_nav.executables import settings_class
from lrm_nav.io.config import load_settings, node_files
from lrm_nav.io.ply import write_ply_points
from lrm_nav.process import wait_for

CASES = {
    "risk_fusion": ({}, "fusing slope"),
    "slope_layer": ({"dem_file": str(SHARED_DEM)}, "published"),
    "terrain_layer": ({"label_source": "topic"}, "terrain from segmentation topics, cameras ['cam_left', 'cam_right']"),
    "dynamic_layer": ({}, "moving hazards from cameras ['cam_left', 'cam_right']"),
    "mppi_controller": ({}, "MPPI 1000 x 40"),
    "q500m_base": ({}, "Q500M base (fake)"),
    "field_sim": ({}, "cameras ['cam_left', 'cam_right'] 64x48"),
}


@pytest.mark.parametrize("node", sorted(CASES) + ["static_layer"])
def test_node_starts_from_its_config(node, launch, ros, tmp_path):
    if node == "static_layer":
        ply = write_ply_points(tmp_path / "map.ply", [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
        params, expect = {"map_file": str(ply)}, "static map from"
    else:
        params, expect = CASES[node]
    # As bringup and the launch file start it: the shared hardware files, then the node's own.
    proc = launch(node, params_file=node_files(node), params=params)
    assert wait_for(lambda: expect in proc.log() or not proc.alive(), 60.0)
    assert proc.alive(), proc.log()
    assert expect in proc.log()

    # What the node declares, asked over its parameter services as `ros2 param dump` would, is what the
    # loader (and so the study) reads from the same files.
    client = AsyncParameterClient(ros.node, node)
    assert client.wait_for_services(20.0), proc.log()
    listed = client.list_parameters()
    assert wait_for(listed.done, 10.0)
    names = sorted(set(listed.result().result.names) - {"use_sim_time", "start_type_description_service"})
    expected = to_flat(load_settings(settings_class(node), node, node_files(node), params))
    assert names == sorted(expected)
    values = client.get_parameters(names)
    assert wait_for(values.done, 10.0)
    for name, value in zip(names, values.result().values):
        assert same(parameter_value_to_python(value), expected[name]), name


def same(got, want) -> bool:
    """Equal as parameter values: lists as tuples, NaN equal to NaN."""
    if isinstance(want, tuple):
        return len(got) == len(want) and all(same(g, w) for g, w in zip(got, want))
    return got == want or (got != got and want != want)
