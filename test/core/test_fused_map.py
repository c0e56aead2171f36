"""RiskFuser: required and stale layers, and the fused window around the chair."""

import numpy as np
import pytest

from lrm_nav.core.fused_map import Blocked, FusionSettings, RiskFuser
from lrm_nav.core.fusion import FusionRule
from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.settings import SettingsError


def window_layer(fuser, value, x=0.0, y=0.0):
    g = fuser.window(x, y)
    return np.full(g.shape, value, dtype=np.float32), g


def test_required_layers_must_arrive_first():
    fuser = RiskFuser(FusionSettings(required_layers=("slope", "terrain")))
    assert "slope, terrain" in fuser.blocking_reason(0.0).message
    fuser.update("terrain", *window_layer(fuser, 10.0), now=0.0)
    block = fuser.blocking_reason(0.0)
    assert block.kind is Blocked.MISSING and block.message == "waiting for required layers: slope"
    big = GridGeometry.covering(-20, -20, 20, 20, 0.5)
    fuser.update("slope", np.zeros(big.shape, np.float32), big, now=0.0)
    assert fuser.blocking_reason(0.5) is None


def test_live_layers_go_stale_precomputed_ones_do_not():
    fuser = RiskFuser(FusionSettings(required_layers=("slope",), stale_timeout=1.0))
    big = GridGeometry.covering(-20, -20, 20, 20, 0.5)
    fuser.update("slope", np.zeros(big.shape, np.float32), big, now=0.0)
    fuser.update("dynamic", *window_layer(fuser, 0.0), now=0.0)
    assert fuser.blocking_reason(0.9) is None
    reason = fuser.blocking_reason(1.2)
    assert reason.kind is Blocked.STALE
    assert reason.message.startswith("stale layers: dynamic (no grid for over stale_timeout 1.00 s)")
    assert fuser.blocking_reason(5.0) == reason  # the same text while the same layers are stale
    fuser.update("dynamic", *window_layer(fuser, 0.0), now=1.3)
    assert fuser.blocking_reason(2.2) is None  # slope is 2.2 s old and still fine


def test_fused_window_is_centred_and_combines_layers():
    fuser = RiskFuser(FusionSettings(required_layers=()))
    # Terrain 50 everywhere on one window; slope 50 only where x > 0 (a 0.1 m DEM-derived map).
    fuser.update("terrain", *window_layer(fuser, 50.0, 1.0, 1.0), now=0.0)
    slope_geom = GridGeometry.covering(-10, -10, 10, 10, 0.1)
    xs, _ = slope_geom.cell_centers()
    fuser.update("slope", np.where(xs > 0.0, 50.0, 0.0).astype(np.float32), slope_geom, now=0.0)
    mu, g = fuser.fuse_at(1.0, 1.0)
    assert g.shape == (34, 34)
    cx, _ = g.cell_centers()
    assert np.allclose(mu[cx > 0.2], 0.75)
    assert np.allclose(mu[cx < -0.2], 0.5)


def test_settings_are_validated():
    with pytest.raises(SettingsError, match="method"):
        RiskFuser(FusionSettings(rule=FusionRule(method="sum")))
    with pytest.raises(ValueError, match="required_layers"):
        RiskFuser(FusionSettings(required_layers=("lidar",)))
