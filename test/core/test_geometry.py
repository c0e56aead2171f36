"""The shared geometry: bilinear interpolation and the point-in-polygon test, checked by hand."""

import numpy as np
import pytest

from lrm_nav.core.geometry import bilinear, points_in_polygon


def test_bilinear_interpolation():
    values = np.array([[0.0, 10.0], [20.0, np.nan]])
    assert np.isnan(bilinear(np.array([[0.0, 10.0]]), np.array([0.5]), np.array([0.0]))[0])  # one row: no cell
    full = np.array([[0.0, 10.0], [20.0, 30.0]])
    out = bilinear(full, np.array([0.5, 1.0, 0.0, -0.1]), np.array([0.5, 1.0, 0.25, 0.0]))
    assert out[:3].tolist() == pytest.approx([15.0, 30.0, 5.0])
    assert np.isnan(out[3])
    assert np.isnan(bilinear(values, np.array([0.5]), np.array([0.5]))[0])
    # Beyond the outermost samples: the caller's value.
    assert bilinear(full, np.array([1.5]), np.array([0.5]), outside=-1.0)[0] == -1.0


def test_points_in_polygon_even_odd():
    square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]
    x = np.array([1.0, 3.0, -0.5, 1.9, 1.0])
    y = np.array([1.0, 1.0, 1.0, 1.9, 2.5])
    assert points_in_polygon(square, x, y).tolist() == [True, False, False, True, False]
    # A concave U: the notch is outside.
    u = [[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]]
    assert points_in_polygon(u, np.array([0.5, 1.5, 2.5, 1.5]), np.array([2.0, 2.0, 2.0, 0.5])).tolist() == \
        [True, False, True, True]
    assert points_in_polygon([[0, 0], [1, 1]], np.zeros(2), np.zeros(2)).tolist() == [False, False]
