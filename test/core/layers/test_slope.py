"""Horn's slope and the paper's tiers, by hand."""

import math

import numpy as np
import pytest

from lrm_nav.core.layers.slope import SlopeTiers, horn_slope_deg, slope_tiers


def test_plane_slope_by_hand():
    rows, cols = np.mgrid[0:6, 0:7]
    z = 0.1 * cols * 2.0 + 0.05 * rows * 2.0  # 2 m pixels: dz/dx = 0.1, dz/dy = 0.05 per metre
    slope = horn_slope_deg(z, 2.0, 2.0)
    expected = math.degrees(math.atan(math.hypot(0.1, 0.05)))  # 6.38 degrees
    np.testing.assert_allclose(slope[1:-1, 1:-1], expected, atol=1e-9)
    assert np.isnan(slope[0]).all() and np.isnan(slope[:, -1]).all()  # edges: no full window


def test_nodata_anywhere_in_the_window_is_unknown_never_zero():
    z = np.zeros((5, 5))
    z[2, 2] = np.nan
    slope = horn_slope_deg(z, 1.0, 1.0)
    assert np.isnan(slope[1:4, 1:4]).all()  # every window that touches it, its centre included
    assert np.isfinite(slope[1:4, 1:4]).sum() == 0


def test_anisotropic_pixels():
    cols = np.mgrid[0:5, 0:5][1]
    z = cols * 1.0  # 1 m rise per pixel along x
    assert horn_slope_deg(z, 10.0, 1.0)[2, 2] == pytest.approx(math.degrees(math.atan(0.1)))
    assert horn_slope_deg(z, 1.0, 10.0)[2, 2] == pytest.approx(45.0)


def test_tiers_at_the_boundaries():
    slope = np.array([0.0, 4.99, 5.0, 7.99, 8.0, 19.99, 20.0, 45.0, np.nan])
    risk = slope_tiers(slope)
    assert risk[:-1].tolist() == [0, 0, 50, 50, 80, 80, 100, 100]
    assert np.isnan(risk[-1])
    custom = slope_tiers(np.array([1.0, 3.0, 9.0]), SlopeTiers((2.0, 6.0), (10, 20, 30)))
    assert custom.tolist() == [10, 20, 30]


def test_bad_tiers_are_rejected():
    with pytest.raises(ValueError, match="increasing"):
        slope_tiers(np.zeros(1), SlopeTiers(tier_bounds=(8.0, 5.0, 20.0)))
    with pytest.raises(ValueError, match="needs 4 values"):
        slope_tiers(np.zeros(1), SlopeTiers(tier_risks=(0, 50, 100)))
    with pytest.raises(ValueError, match="0..100"):
        slope_tiers(np.zeros(1), SlopeTiers(tier_risks=(0, 50, 80, 120)))
