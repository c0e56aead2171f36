"""Bookkeeping behind ``risk_fusion``: the newest grid of each layer, staleness, and the fused window.

Pure Python and numpy; the node feeds it grids and times (seconds on the
node's clock) and asks for the fused window around the chair.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.fusion import FusionRule, fuse
from lrm_nav.core.grid import GridGeometry, WindowSettings, resample
from lrm_nav.core.settings import check, nested, setting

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


@dataclass(frozen=True)
class FusionSettings:
    """How the layers are combined, and when the fused map must stop."""

    window: WindowSettings = nested(WindowSettings)
    rule: FusionRule = nested(FusionRule)
    stale_timeout: float = setting(1.0, "a live layer older than this stops the fused map", "s")
    required_layers: tuple[str, ...] = setting(LAYER_NAMES, "layers that must have arrived before the first fused map")

    def validate(self) -> None:
        """Raise ValueError with the reason when a setting is unusable."""
        if not self.stale_timeout > 0.0:
            raise ValueError(f"stale_timeout must be positive, got {self.stale_timeout}")
        unknown = [n for n in self.required_layers if n not in LAYER_NAMES]
        if unknown:
            raise ValueError(f"required_layers names unknown layers {unknown}; layers are {', '.join(LAYER_NAMES)}")


class Blocked(enum.Enum):
    """Why no fused map may go out."""

    MISSING = "missing"  # a required layer has not arrived yet: waiting, not a fault
    STALE = "stale"  # a live layer stopped: a fault, the chair must stop


@dataclass(frozen=True)
class Block:
    kind: Blocked
    message: str


class RiskFuser:
    """Holds the newest grid per layer and fuses them onto the window around a pose."""

    def __init__(self, settings: FusionSettings):
        check(settings)
        self.settings = settings
        self.layers: dict[str, LayerGrid] = {}

    def update(self, name: str, risk: np.ndarray, geometry: GridGeometry, now: float) -> None:
        """Store the newest grid of layer ``name`` (one of LAYER_NAMES), received at ``now`` (s)."""
        if name not in LAYER_NAMES:
            raise ValueError(f"unknown layer {name!r}")
        if risk.shape != geometry.shape:
            raise ValueError(f"layer {name}: risk shape {risk.shape} does not match geometry {geometry.shape}")
        self.layers[name] = LayerGrid(risk, geometry, now)

    def blocking_reason(self, now: float) -> Block | None:
        """Why no fused map may be published now (a required layer missing, a live layer stale), or None."""
        missing = [n for n in self.settings.required_layers if n not in self.layers]
        if missing:
            return Block(Blocked.MISSING, f"waiting for required layers: {', '.join(missing)}")
        # The text stays the same while the same layers are stale, so it is logged once, not every cycle.
        stale = [name for name in LAYER_NAMES if name in self.layers and name not in PRECOMPUTED_LAYERS
                 and now - self.layers[name].received > self.settings.stale_timeout]
        if stale:
            return Block(Blocked.STALE, f"stale layers: {', '.join(stale)} (no grid for over stale_timeout "
                                        f"{self.settings.stale_timeout:.2f} s); fused map stopped")
        return None

    def window(self, x: float, y: float) -> GridGeometry:
        """The live window geometry centred on the chair at (x, y)."""
        return self.settings.window.around(x, y)

    def fuse_at(self, x: float, y: float) -> tuple[np.ndarray, GridGeometry]:
        """mu_fused (rows, cols, 0..1) over the window centred on (x, y), from every layer held."""
        geometry = self.window(x, y)
        names = [n for n in LAYER_NAMES if n in self.layers]
        if names:
            stack = np.stack([resample(self.layers[n].risk, self.layers[n].geometry, geometry) for n in names])
        else:
            stack = np.zeros((0,) + geometry.shape, dtype=np.float32)
        mu = fuse(stack, self.settings.rule, lethal_layers=[n in OBSTACLE_LAYERS for n in names])
        return mu, geometry
