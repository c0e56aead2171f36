"""Moving hazards by hand: detection in the band, the static margin, see-through clearing and decay."""

import numpy as np

from lrm_nav.core.camera import DepthCamera, Intrinsics, Pose3
from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.grid import WindowSettings
from lrm_nav.core.layers.dynamic import DynamicMapper, DynamicSettings, dilate

WINDOW = WindowSettings(resolution=0.30, window_size=10.0)

# 20 x 10 pixels, f = 10: a forward camera 0.6 m up. A pixel (u, v) at depth d sees
# x = d, y = -(u - 9.5) * d / 10, height = 0.6 - (v - 4.5) * d / 10.
K = Intrinsics(10.0, 10.0, 9.5, 4.5, 20, 10)
CAMERA = DepthCamera(Pose3.from_xyz_rpy([0.0, 0.0, 0.6], [0.0, 0.0, 0.0]))
CHAIR = Pose3.planar(0.0, 0.0, 0.0)
# A person 3.1 m ahead in image columns 8..11: y = 0.465, 0.155, -0.155, -0.465, i.e. window rows
# 18, 17, 16, 15 (edges at -5.1 + 0.3 k), column 27 (x in [3.0, 3.3)); rows v = 1..6 lie in the
# 0.10..1.80 m band, six returns per cell.
PERSON_CELLS = {(15, 27), (16, 27), (17, 27), (18, 27)}


def person_depth():
    depth = np.full((10, 20), np.nan, np.float32)
    depth[:, 8:12] = 3.1
    return depth


def detected(risk):
    return {tuple(c) for c in np.argwhere(risk == 100)}


def test_person_cells_by_hand():
    m = DynamicMapper(WINDOW, DynamicSettings())
    assert m.add_frame(CAMERA, person_depth(), K, CHAIR, now=0.0) == 4
    risk, g = m.window(0.0, 0.0, now=0.0)
    assert g.origin_x == np.float64(-5.1) or abs(g.origin_x + 5.1) < 1e-9
    assert detected(risk) == PERSON_CELLS


def test_too_few_returns_are_noise():
    depth = np.full((10, 20), np.nan, np.float32)
    depth[3:5, 9] = 3.1  # two returns in one cell
    m = DynamicMapper(WINDOW, DynamicSettings(min_points=3))
    assert m.add_frame(CAMERA, depth, K, CHAIR, 0.0) == 0


def test_returns_near_static_obstacles_are_not_moving():
    m = DynamicMapper(WINDOW, DynamicSettings(static_margin=0.30))
    static_g = GridGeometry(0.3, 34, 34, -5.1, -5.1)
    static = np.zeros(static_g.shape, np.float32)
    static[16, 27] = 100.0  # a tent pole where the person stands
    m.set_static(static, static_g)
    m.add_frame(CAMERA, person_depth(), K, CHAIR, 0.0)
    risk, _ = m.window(0, 0, 0.0)
    assert detected(risk) == {(18, 27)}  # rows 15..17 lie within one cell (0.3 m) of the pole


def test_seeing_through_clears_and_decay_forgets():
    m = DynamicMapper(WINDOW, DynamicSettings(decay=1.0))
    m.add_frame(CAMERA, person_depth(), K, CHAIR, 0.0)
    risk, _ = m.window(0, 0, 0.9)
    assert detected(risk) == PERSON_CELLS  # not seen since, but within decay
    risk, _ = m.window(0, 0, 1.1)
    assert not detected(risk) and np.isnan(risk).all()  # forgotten: unknown, not a wall

    # The person walks away: the next frame sees a wall 4.5 m ahead (column 32) through where they stood.
    m = DynamicMapper(WINDOW, DynamicSettings(decay=1.0))
    m.add_frame(CAMERA, person_depth(), K, CHAIR, 0.0)
    wall = np.full((10, 20), 4.5, np.float32)
    m.add_frame(CAMERA, wall, K, CHAIR, 0.2)
    risk, _ = m.window(0, 0, 0.2)
    assert all(risk[c] == 0.0 for c in PERSON_CELLS)  # seen through: cleared at once
    wall_cells = np.argwhere(risk == 100)
    # The wall itself is in no static map, so it is a hazard: column 32 (x in [4.5, 4.8)), one cell per
    # image column that hits it (its pixels are 0.45 m apart, wider than a cell).
    assert set(wall_cells[:, 1]) == {32} and len(wall_cells) == 20
    assert (risk[17, 20:26] == 0.0).all()  # the ground track in front is seen empty


def test_dilate_reaches_every_cell_nearer_than_the_radius_diagonals_too():
    mask = np.zeros((7, 7), bool)
    mask[3, 3] = True
    assert dilate(mask, 1).sum() == 9  # the 3 x 3 block: the diagonal cells' corners touch the marked one
    grown = dilate(mask, 2)
    assert grown.sum() == 25 and grown[1:6, 1:6].all()  # a whole cell between: 1 cell < 2
    assert not grown[0, 3] and not grown[3, 6]  # two whole cells between: not nearer than 2
    assert (dilate(mask, 0) == mask).all()


def test_a_return_at_a_walls_corner_is_the_wall():
    # The static map marks a wall's end cell; a return in the cell diagonal to it (a jamb's corner seen
    # from inside the tent, a few cm from the wall) is that wall, not a moving hazard.
    m = DynamicMapper(WINDOW, DynamicSettings(static_margin=0.30))
    geometry = GridGeometry(0.3, 40, 40)
    static = np.zeros(geometry.shape, np.float32)
    static[20, 20] = 100.0  # the cell x, y in [6.0, 6.3]
    m.set_static(static, geometry)
    window = m.hits.recentre(6.0, 6.0)
    near = m._near_static(window)
    col, row = window.world_to_cell(np.array([5.98]), np.array([5.98]))  # 2 cm from the wall cell's corner
    assert near[row[0], col[0]]
    col, row = window.world_to_cell(np.array([6.7]), np.array([6.7]))  # a whole cell between: not the wall
    assert not near[row[0], col[0]]


def test_rising_ground_ahead_is_not_a_moving_hazard():
    # A forward camera facing a 25-degree slope that starts 2 m ahead: its ground rises into the band
    # above the chair's ground plane, but its normal is within 35 degrees of vertical.
    slope = np.tan(np.radians(25.0))
    k = Intrinsics(40.0, 40.0, 19.5, 14.5, 40, 30)
    v, u = np.mgrid[0:30, 0:40].astype(np.float64)
    ry = (v - k.cy) / k.fy
    # A ray from 0.6 m up, direction (1, -ry) in x/z (the camera is level): z(t) = 0.6 - ry t, and the
    # ground is z = slope * (x - 2) for x > 2. Depth t where they meet (rays that meet it at all).
    t = (0.6 + 2 * slope) / (slope + ry)
    depth = np.where((t > 2.0) & (t < 8.0), t, np.nan).astype(np.float32)
    m = DynamicMapper(WINDOW, DynamicSettings(min_points=1))
    assert m.add_frame(CAMERA, depth, Intrinsics(40.0, 40.0, 19.5, 14.5, 40, 30), CHAIR, 0.0) == 0
    # The same returns from a wall (a vertical surface) are hazards.
    wall = np.full((30, 40), 3.0, np.float32)
    assert DynamicMapper(WINDOW, DynamicSettings()).add_frame(CAMERA, wall, k, CHAIR, 0.0) > 0
