"""Bookkeeping behind ``risk_fusion``: the newest grid of each layer, staleness, and the fused window.

Pure Python and numpy; the node feeds it grids and times (seconds on the
node's clock) and asks for the fused window around the chair.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lrm_nav.core.fusion import FUSION_METHODS, fuse
from lrm_nav.core.grid import GridGeometry, resample

LAYER_NAMES = ("slope", "terrain", "static", "dynamic")
# Obstacle layers: their lethal cells stay lethal under every fusion method.
OBSTACLE_LAYERS = ("static", "dynamic")
# Precomputed whole maps published once (latched); they never go stale.
PRECOMPUTED_LAYERS = ("slope", "static")


@dataclass
class LayerGrid:
    """The newest grid of one layer: risk (0..100, NaN unknown), its geometry, and when it arrived (s)."""

    risk: np.ndarray
    geometry: GridGeometry
    received: float


@dataclass
class FusionSettings:
    method: str = "noisy_or"
    resolution: float = 0.30
    window_size: float = 10.0
    stale_timeout: float = 1.0
    required_layers: tuple = LAYER_NAMES
    unknown_risk: float = 0.0
    log_odds_eps: float = 0.01

    def validate(self) -> None:
        """Raise ValueError with the reason when a setting is unusable."""
        if self.method not in FUSION_METHODS:
            raise ValueError(f"method must be one of {', '.join(FUSION_METHODS)}, got {self.method!r}")
        if not self.resolution > 0.0:
            raise ValueError(f"resolution must be positive, got {self.resolution}")
        if not self.window_size >= self.resolution:
            raise ValueError(f"window_size must be at least one cell, got {self.window_size}")
        if not self.stale_timeout > 0.0:
            raise ValueError(f"stale_timeout must be positive, got {self.stale_timeout}")
        unknown = [n for n in self.required_layers if n not in LAYER_NAMES]
        if unknown:
            raise ValueError(f"required_layers names unknown layers {unknown}; layers are {', '.join(LAYER_NAMES)}")
        if not 0.0 <= self.unknown_risk <= 1.0:
            raise ValueError(f"unknown_risk must be in [0, 1], got {self.unknown_risk}")
        if not 0.0 < self.log_odds_eps < 0.5:
            raise ValueError(f"log_odds_eps must be in (0, 0.5), got {self.log_odds_eps}")


class RiskFuser:
    """Holds the newest grid per layer and fuses them onto the window around a pose."""

    def __init__(self, settings: FusionSettings):
        settings.validate()
        self.settings = settings
        self.layers: dict[str, LayerGrid] = {}

    def update(self, name: str, risk: np.ndarray, geometry: GridGeometry, now: float) -> None:
        """Store the newest grid of layer ``name`` (one of LAYER_NAMES), received at ``now`` (s)."""
        if name not in LAYER_NAMES:
            raise ValueError(f"unknown layer {name!r}")
        if risk.shape != geometry.shape:
            raise ValueError(f"layer {name}: risk shape {risk.shape} does not match geometry {geometry.shape}")
        self.layers[name] = LayerGrid(risk, geometry, now)

    def blocking_reason(self, now: float) -> str | None:
        """Why no fused map may be published now (a required layer missing, a live layer stale), or None."""
        missing = [n for n in self.settings.required_layers if n not in self.layers]
        if missing:
            return f"waiting for required layers: {', '.join(missing)}"
        # The text stays the same while the same layers are stale, so it is logged once, not every cycle.
        stale = [name for name in LAYER_NAMES if name in self.layers and name not in PRECOMPUTED_LAYERS
                 and now - self.layers[name].received > self.settings.stale_timeout]
        if stale:
            return (f"stale layers: {', '.join(stale)} (no grid for over stale_timeout "
                    f"{self.settings.stale_timeout:.2f} s); fused map stopped")
        return None

    def window(self, x: float, y: float) -> GridGeometry:
        """The live window geometry centred on the chair at (x, y)."""
        return GridGeometry.rolling_window(x, y, self.settings.window_size, self.settings.resolution)

    def fuse_at(self, x: float, y: float) -> tuple[np.ndarray, GridGeometry]:
        """mu_fused (rows, cols, 0..1) over the window centred on (x, y), from every layer held."""
        geometry = self.window(x, y)
        names = [n for n in LAYER_NAMES if n in self.layers]
        if names:
            stack = np.stack([resample(self.layers[n].risk, self.layers[n].geometry, geometry) for n in names])
        else:
            stack = np.zeros((0,) + geometry.shape, dtype=np.float32)
        mu = fuse(stack, self.settings.method,
                  lethal_layers=[n in OBSTACLE_LAYERS for n in names],
                  unknown_risk=self.settings.unknown_risk,
                  log_odds_eps=self.settings.log_odds_eps)
        return mu, geometry
