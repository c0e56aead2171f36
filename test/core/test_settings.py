"""Typed settings: flat parameter names, conversion and validation, the camera rig's mount parameters."""

import math

import pytest

from lrm_nav.core.mppi.controller import ControllerSettings
from lrm_nav.core.settings import (CameraMount, SettingsError, from_flat, parameters, replace_flat, to_flat)
from lrm_nav.core.stack import MPPIControllerSettings, TerrainLayerSettings


def test_flat_names_follow_prefixes_and_flattening():
    names = [p.name for p in parameters(MPPIControllerSettings)]
    assert names[0] == "autostart" and names.index("samples") + 1 == names.index("horizon")
    assert {"terminal.weight", "heading.weight", "risk.power", "route.enabled", "critics"} <= set(names)
    assert {"route_risk_weight", "route_method", "route_unknown_risk", "use_stamped_cmd_vel"} <= set(names)
    assert len(names) == len(set(names))  # no name twice
    by_name = {p.name: p for p in parameters(MPPIControllerSettings)}
    assert by_name["dt"].unit == "s" and by_name["terminal.weight"].default == 12.0


def test_round_trip_and_overrides():
    settings = from_flat(MPPIControllerSettings, {"sigma_w": 0.3, "terminal.weight": 5, "critics": ["risk"]})
    assert settings.controller.mppi.sigma_w == 0.3
    assert settings.controller.critics.terminal.weight == 5.0 and isinstance(settings.controller.critics.terminal.weight, float)
    assert settings.controller.critics.critics == ("risk",)
    assert from_flat(MPPIControllerSettings, to_flat(settings)) == settings
    assert replace_flat(settings, {"sigma_w": 0.1}).controller.mppi.sigma_w == 0.1


def test_unknown_names_wrong_types_and_bad_values_are_refused():
    with pytest.raises(SettingsError, match="unknown parameter.*w_terminal"):
        from_flat(MPPIControllerSettings, {"w_terminal": 12.0})  # the old name
    with pytest.raises(SettingsError, match="samples: expected int"):
        from_flat(MPPIControllerSettings, {"samples": 10.5})
    with pytest.raises(SettingsError, match="critics names unknown critics"):
        from_flat(MPPIControllerSettings, {"critics": ["risk", "obstacles"]})
    with pytest.raises(SettingsError, match="route_method must be one of|method must be one of"):
        from_flat(MPPIControllerSettings, {"route_method": "sum"})
    with pytest.raises(SettingsError, match="must be finite"):
        from_flat(MPPIControllerSettings, {"goal_tolerance": math.inf})
    with pytest.raises(SettingsError, match="v_min"):
        from_flat(MPPIControllerSettings, {"v_min": 1.0})


def test_the_camera_rig_names_its_mount_parameters_by_its_cameras():
    names = {p.name for p in parameters(TerrainLayerSettings, cameras=["cam_left", "/front/cam"])}
    assert {"cameras", "cam_left.xyz", "cam_left.rpy", "front.cam.xyz"} <= names
    rig = from_flat(TerrainLayerSettings, {"cameras": ["a", "b"], "a.xyz": [1.0, 2.0, 3.0]}).camera.rig
    assert rig.mount("a").xyz == (1.0, 2.0, 3.0)
    assert rig.mount("b") == CameraMount()  # the default mount
    assert to_flat(from_flat(TerrainLayerSettings, {"cameras": ["a"]}))["a.rpy"] == CameraMount().rpy
    with pytest.raises(SettingsError, match="unknown parameter"):
        from_flat(TerrainLayerSettings, {"cameras": ["a"], "b.xyz": [0.0, 0.0, 0.0]})  # not a camera of the rig
    with pytest.raises(SettingsError, match="3 values"):
        from_flat(TerrainLayerSettings, {"cameras": ["a"], "a.xyz": [0.0, 0.0]})


def test_the_footprint_parameter_builds_the_padded_outline():
    footprint = from_flat(ControllerSettings, {"footprint": [1.2, 0.7, 0.1], "footprint_padding": 0.02}).footprint_model()
    assert (footprint.length, footprint.width, footprint.x_offset, footprint.padding) == (1.2, 0.7, 0.1, 0.02)
    with pytest.raises(SettingsError, match="footprint must be"):
        from_flat(ControllerSettings, {"footprint": [1.2]})
