"""Static obstacles: the clearance band, observed-free versus never-seen, and keep-out polygons."""

import numpy as np
import pytest

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.layers.static import StaticSettings, apply_keepouts, polygon_mask, static_grid

G = GridGeometry(1.0, 4, 3, 0.0, 0.0)


def test_band_free_and_unknown_by_hand():
    points = np.array([
        [0.5, 0.5, 0.0],    # ground: free
        [1.5, 0.5, 0.02],   # ground
        [1.5, 0.5, 1.0],    # and a post in the band: lethal wins
        [2.5, 0.5, 2.5],    # only above the clearance (a tent roof): not observed
        [3.5, 2.5, 0.05],   # exactly z_min: in the band
        [3.5, 1.5, 1.80],   # exactly z_max: in the band
        [9.0, 9.0, 1.0],    # off the grid
    ])
    risk = static_grid(points, G, StaticSettings(z_min=0.05, z_max=1.80))
    assert risk[0, 0] == 0.0 and risk[0, 1] == 100.0
    assert np.isnan(risk[0, 2])
    assert risk[2, 3] == 100.0 and risk[1, 3] == 100.0
    assert np.isnan(risk[1, 0])
    with pytest.raises(ValueError, match="must exceed"):
        StaticSettings(z_min=1.0, z_max=0.5).validate()


def test_keepout_polygon_interior_and_edges():
    g = GridGeometry(0.5, 20, 20, 0.0, 0.0)
    square = [[2.0, 2.0], [6.0, 2.0], [6.0, 6.0], [2.0, 6.0]]
    mask = polygon_mask(g, square)
    x, y = g.cell_centers()
    assert mask[(x > 2.0) & (x < 6.0) & (y > 2.0) & (y < 6.0)].all()
    assert not mask[(x < 1.5) | (x > 6.5) | (y < 1.5) | (y > 6.5)].any()
    # A sliver thinner than a cell still blocks the cells it crosses.
    sliver = polygon_mask(g, [[0.1, 8.1], [9.9, 8.1], [9.9, 8.15]])
    assert sliver[16, :].sum() >= 19
    risk = apply_keepouts(np.zeros(g.shape, np.float32), g, [square])
    assert risk[mask].min() == 100.0 and risk[~mask].max() == 0.0
    with pytest.raises(ValueError, match="at least 3"):
        polygon_mask(g, [[0, 0], [1, 1]])
