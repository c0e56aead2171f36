"""Every executable of the package and the settings class its parameters come from (without importing
ROS: the study and the docs read this too)."""

from __future__ import annotations

import importlib

# executable -> (module, settings class); each node declares exactly the parameters of its class.
EXECUTABLES = {
    "slope_layer": ("lrm_nav.core.stack", "SlopeLayerSettings"),
    "static_layer": ("lrm_nav.core.stack", "StaticLayerSettings"),
    "terrain_layer": ("lrm_nav.core.stack", "TerrainLayerSettings"),
    "dynamic_layer": ("lrm_nav.core.stack", "DynamicLayerSettings"),
    "risk_fusion": ("lrm_nav.core.stack", "RiskFusionSettings"),
    "mppi_controller": ("lrm_nav.core.stack", "MPPIControllerSettings"),
    "q500m_base": ("lrm_nav.core.stack", "Q500MBaseSettings"),
    "field_sim": ("lrm_nav.sim.field", "FieldSimSettings"),
    "bag_replay": ("lrm_nav.io.bags", "BagReplaySettings"),
}


def settings_class(executable: str):
    module, name = EXECUTABLES[executable]
    return getattr(importlib.import_module(module), name)
