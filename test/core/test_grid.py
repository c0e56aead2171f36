"""Grid geometry, the snapped rolling window, and resampling."""

import math

import numpy as np
import pytest

from lrm_nav.core.grid import GridGeometry, resample, sample


def test_world_to_cell_and_back():
    g = GridGeometry(0.5, 4, 3, origin_x=-1.0, origin_y=2.0)
    col, row = g.world_to_cell([-1.0, -0.01, 0.99, 1.0], [2.0, 2.49, 3.49, 3.5])
    assert col.tolist() == [0, 1, 3, 4]
    assert row.tolist() == [0, 0, 2, 3]
    assert g.contains_cell(col, row).tolist() == [True, True, True, False]
    x, y = g.cell_to_world(np.array([0, 3]), np.array([0, 2]))
    assert x.tolist() == pytest.approx([-0.75, 0.75])
    assert y.tolist() == pytest.approx([2.25, 3.25])


def test_rotated_origin():
    g = GridGeometry(1.0, 2, 2, origin_x=1.0, origin_y=1.0, origin_yaw=math.pi / 2)
    # Grid x runs along world +y; grid y along world -x.
    x, y = g.cell_to_world(1, 0)
    assert (float(x), float(y)) == pytest.approx((0.5, 2.5))
    col, row = g.world_to_cell(0.5, 2.5)
    assert (int(col), int(row)) == (1, 0)


def test_rolling_window_size_and_snapping():
    w = GridGeometry.rolling_window(0.0, 0.0, 10.0, 0.30)
    assert w.shape == (34, 34)  # ceil(10 / 0.3) = 34, not 35 from float noise
    for cx, cy in [(0.0, 0.0), (1.234, -7.77), (100.01, 55.55)]:
        w = GridGeometry.rolling_window(cx, cy, 10.0, 0.30)
        # Origin on the resolution lattice ...
        assert w.origin_x / 0.30 == pytest.approx(round(w.origin_x / 0.30), abs=1e-6)
        assert w.origin_y / 0.30 == pytest.approx(round(w.origin_y / 0.30), abs=1e-6)
        # ... and the centre within one cell of the window's middle.
        assert abs(w.origin_x + 34 * 0.3 / 2 - cx) <= 0.30 + 1e-9
        assert abs(w.origin_y + 34 * 0.3 / 2 - cy) <= 0.30 + 1e-9
    # Two windows around nearby poses share cell boundaries exactly.
    a = GridGeometry.rolling_window(3.01, 4.02, 10.0, 0.30)
    b = GridGeometry.rolling_window(3.40, 3.95, 10.0, 0.30)
    shift = (b.origin_x - a.origin_x) / 0.30
    assert shift == pytest.approx(round(shift), abs=1e-6)


def test_resample_same_lattice_is_a_copy():
    g = GridGeometry(0.3, 3, 2, 0.3, -0.6)
    data = np.arange(6, dtype=np.float32).reshape(2, 3)
    out = resample(data, g, GridGeometry(0.3, 3, 2, 0.3, -0.6))
    np.testing.assert_array_equal(out, data)
    out[0, 0] = 99
    assert data[0, 0] == 0


def test_resample_offset_origin_same_resolution():
    src = GridGeometry(1.0, 3, 3, 0.0, 0.0)
    data = np.arange(9, dtype=np.float32).reshape(3, 3)
    dst = GridGeometry(1.0, 3, 3, 1.0, -1.0)  # shifted one cell right and one down
    out = resample(data, src, dst)
    expected = np.array([[np.nan, np.nan, np.nan], [1, 2, np.nan], [4, 5, np.nan]], dtype=np.float32)
    np.testing.assert_array_equal(out, expected)


def test_resample_fine_to_coarse_keeps_the_highest_risk():
    # 0.1 m source with one lethal 0.1 m post; a 0.3 m window must not lose it.
    src = GridGeometry(0.1, 9, 9, 0.0, 0.0)
    data = np.zeros((9, 9), dtype=np.float32)
    data[4, 7] = 100.0
    data[0:3, 0:3] = np.nan  # a wholly unknown coarse cell
    data[3, 3] = np.nan  # partly unknown: the known part counts
    dst = GridGeometry(0.3, 3, 3, 0.0, 0.0)
    out = resample(data, src, dst)
    assert out[1, 2] == 100.0
    assert np.isnan(out[0, 0])
    assert out[1, 1] == 0.0
    assert np.nansum(out) == 100.0


def test_resample_coarse_to_fine_is_nearest_cell():
    src = GridGeometry(1.0, 2, 1, 0.0, 0.0)
    data = np.array([[10.0, 60.0]], dtype=np.float32)
    dst = GridGeometry(0.25, 8, 1, 0.0, 0.0)
    out = resample(data, src, dst)
    assert out.tolist() == [[10.0] * 4 + [60.0] * 4]


def test_resample_from_rotated_source():
    # A grid whose x axis points along world +y.
    src = GridGeometry(1.0, 2, 1, origin_x=0.0, origin_y=0.0, origin_yaw=math.pi / 2)
    data = np.array([[10.0, 60.0]], dtype=np.float32)
    # World cells (x in [-1, 0], y in [0, 1]) and (x in [-1, 0], y in [1, 2]).
    dst = GridGeometry(1.0, 1, 2, origin_x=-1.0, origin_y=0.0)
    assert resample(data, src, dst).tolist() == [[10.0], [60.0]]


def test_sample_outside_is_unknown():
    g = GridGeometry(1.0, 2, 2)
    data = np.ones((2, 2), dtype=np.float32)
    out = sample(data, g, np.array([0.5, 5.0]), np.array([0.5, 0.5]))
    assert out[0] == 1.0 and np.isnan(out[1])


def test_bad_geometry_is_rejected():
    with pytest.raises(ValueError, match="resolution"):
        GridGeometry(0.0, 1, 1)
    with pytest.raises(ValueError, match="resolution"):
        GridGeometry(-0.3, 1, 1)
    with pytest.raises(ValueError, match="shape"):
        resample(np.zeros((2, 2)), GridGeometry(1.0, 3, 2), GridGeometry(1.0, 3, 2))


@pytest.mark.parametrize("shift", [(0, 0), (3, -2), (-5, 4), (18, 1), (40, 40)])
def test_resample_whole_cell_shift_matches_sampling_at_cell_centres(shift):
    src = GridGeometry(0.3, 20, 15, -3.0, 1.5)
    data = np.random.default_rng(0).random((15, 20)).astype(np.float32)
    data[2, 3] = np.nan
    dst = GridGeometry(0.3, 12, 9, -3.0 + 0.3 * shift[0], 1.5 + 0.3 * shift[1])
    x, y = dst.cell_centers()
    np.testing.assert_array_equal(resample(data, src, dst), sample(data, src, x, y))


@pytest.mark.parametrize("source", [
    # Found by the property test: a 0.15 m grid turned 0.7 rad against the window; k = 2 samples per
    # window cell, spaced one source cell apart, passed beside the lethal cell's diamond.
    GridGeometry(0.15, 6, 6, 1.0, 0.0, 0.7),
    # A 0.05 m grid whose cell edges fall on the samples (0.3 / 0.05 rounds to 5.999...: k was 6, one
    # spacing a cell wide, and both edge samples rounded out of the lethal cell).
    GridGeometry(0.05, 4, 4, 0.0, 0.125),
])
def test_resampling_keeps_a_lone_lethal_cell_whatever_the_lattices(source):
    risk = np.full(source.shape, np.nan, np.float32)
    row, col = (0, 2) if source.origin_yaw else (3, 3)
    risk[row, col] = 100.0
    out = resample(risk, source, GridGeometry.rolling_window(0.0, 0.0, 6.0, 0.3))
    assert (out == 100.0).sum() >= 1


def test_one_lattice_snap_for_windows_sites_and_route_grids():
    from lrm_nav.core.grid import lattice_floor

    assert lattice_floor(-28.0, 0.3) == pytest.approx(-28.2) and lattice_floor(0.61, 0.3) == pytest.approx(0.6)
    # Float noise just below a multiple: the tolerance (in cells) keeps it on that multiple.
    assert lattice_floor(0.3 * 3 - 1e-12, 0.3) == pytest.approx(0.6)
    assert lattice_floor(0.3 * 3 - 1e-12, 0.3, 1e-9) == pytest.approx(0.9)
    window = GridGeometry.rolling_window(1.23, -4.56, 10.0, 0.3)
    for origin in (window.origin_x, window.origin_y):
        assert abs(origin / 0.3 - round(origin / 0.3)) < 1e-9
