"""The demo, as far as the stack exists: four synthetic hazard layers fused by all four methods.

Each layer lives on its own grid, as on the chair (a 0.5 m DEM-derived slope
map, a 0.1 m prior obstacle map, live 0.3 m windows for terrain and people),
and is resampled onto the fused window around the chair by the same core code
that ``risk_fusion`` runs. Writes ``<out>/fusion_demo.png`` and prints a summary.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from lrm_nav.core.fused_map import LAYER_NAMES, FusionSettings, RiskFuser
from lrm_nav.core.fusion import FUSION_METHODS, FusionRule, to_risk_percent
from lrm_nav.core.grid import GridGeometry, resample
from lrm_nav.demo.viz import panel, risk_tile, write_png

CHAIR = (0.0, 0.0)


def synthetic_layers(fuser: RiskFuser) -> dict:
    """name -> (risk 0..100 with NaN unknown, geometry) for a small scene around the chair."""
    slope_g = GridGeometry.covering(-15.0, -15.0, 15.0, 15.0, 0.5)
    x, y = slope_g.cell_centers()
    slope = np.zeros(slope_g.shape)
    slope[(x > 1.0) & (x < 3.5)] = 50.0  # a 5-8 degree ramp across the walkway
    slope[(x - -3.0) ** 2 + (y - 3.0) ** 2 < 1.5**2] = 80.0  # a steep mound
    slope[(x - -3.0) ** 2 + (y - 3.0) ** 2 < 0.6**2] = 100.0  # its crest, beyond the stability envelope

    static_g = GridGeometry.covering(-15.0, -15.0, 15.0, 15.0, 0.1)
    x, y = static_g.cell_centers()
    static = np.zeros(static_g.shape)
    static[(y > 3.8) & (y < 4.0) & (x > 0.5)] = 100.0  # a tent wall
    static[(np.abs(x - 2.0) < 0.15) & (np.abs(y + 2.5) < 0.15)] = 100.0  # a guy-line stake
    static[x < -4.5] = np.nan  # never mapped

    window = fuser.window(*CHAIR)
    x, y = window.cell_centers()
    terrain = np.full(window.shape, 5.0)  # gravel walkway
    terrain[y < -1.0] = 25.0  # grass
    terrain[(x > 2.0) & (x < 4.5) & (y > -3.0) & (y < 2.0)] = 55.0  # mud, on the ramp
    terrain[x > 4.5] = np.nan  # out of the cameras' view

    dynamic = np.zeros(window.shape)
    dynamic[(x - -1.5) ** 2 + (y - -2.0) ** 2 < 0.35**2] = 100.0  # a person in PPE
    return {"slope": (slope, slope_g), "terrain": (terrain, window), "static": (static, static_g),
            "dynamic": (dynamic, window)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="output folder (default: out)")
    args = parser.parse_args(argv)

    fuser = RiskFuser(FusionSettings())
    layers = synthetic_layers(fuser)
    for name, (risk, geometry) in layers.items():
        fuser.update(name, risk.astype(np.float32), geometry, now=0.0)
    window = fuser.window(*CHAIR)
    tiles = [risk_tile(resample(fuser.layers[n].risk, fuser.layers[n].geometry, window), f"input: {n}")
             for n in LAYER_NAMES]

    # The cell where mud (55) meets the ramp (50): the compounding risk the paper is about.
    col, row = window.world_to_cell(3.0, 0.0)
    print(f"fused window: {window.width}x{window.height} cells of {window.resolution} m around {CHAIR}")
    print(f"{'method':<10} {'time (ms)':>9} {'mud+ramp cell':>14} {'cells >= 30':>12} {'lethal cells':>13}")
    for method in FUSION_METHODS:
        fuser.settings = dataclasses.replace(fuser.settings, rule=FusionRule(method))
        start = time.perf_counter()
        mu, _ = fuser.fuse_at(*CHAIR)
        elapsed = (time.perf_counter() - start) * 1e3
        percent = to_risk_percent(mu)
        tiles.append(risk_tile(percent.astype(np.float32), f"fused: {method}"))
        print(f"{method:<10} {elapsed:>9.2f} {int(percent[row, col]):>14d} "
              f"{int((percent >= 30).sum()):>12d} {int((percent >= 100).sum()):>13d}")
    path = write_png(f"{args.out}/fusion_demo.png", panel(tiles, columns=4))
    print(f"wrote {path} (top: the four input layers on the window; bottom: the four fusion methods)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
