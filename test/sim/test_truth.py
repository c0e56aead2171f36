"""A trial's answer under the ground truth: reachable or not, and the least peak risk of the way."""

import math

import numpy as np

from lrm_nav.core.grid import GridGeometry
from lrm_nav.sim.truth import footprint_risk, route_answer

G = GridGeometry.covering(0.0, 0.0, 6.0, 3.0, 0.3)  # 20 x 10 cells


def test_the_least_peak_risk_way_is_found_and_a_wall_makes_the_goal_unreachable():
    truth = np.zeros(G.shape, np.float32)
    truth[:, 9:11] = 80.0  # a high-risk band across the site ...
    truth[0:3, 9:11] = 30.0  # ... with a lower-risk gap at the bottom, 0.9 m wide
    answer = route_answer(truth, G, (0.5, 1.5), (5.5, 1.5), half_width=0.31)
    assert answer.reachable and math.isclose(answer.peak_risk, 0.3)
    truth[0:3, 9:11] = 100.0  # the gap closed: only the 80 band is left
    assert route_answer(truth, G, (0.5, 1.5), (5.5, 1.5), 0.31).peak_risk == 0.8
    truth[:, 9:11] = 100.0  # a wall across: no way
    answer = route_answer(truth, G, (0.5, 1.5), (5.5, 1.5), 0.31)
    assert not answer.reachable and math.isnan(answer.peak_risk)


def test_the_footprint_does_not_fit_through_a_gap_narrower_than_the_chair():
    truth = np.zeros(G.shape, np.float32)
    truth[:, 10] = 100.0
    truth[4, 10] = 0.0  # a one-cell (0.3 m) gap: narrower than the chair's 0.62 m
    assert not route_answer(truth, G, (0.5, 1.5), (5.5, 1.5), 0.31).reachable
    truth[2:7, 10] = 0.0  # 1.5 m: wide enough
    assert route_answer(truth, G, (0.5, 1.5), (5.5, 1.5), 0.31).reachable
    assert footprint_risk(truth, G, 0.31)[4, 9] == 0.0 and footprint_risk(truth, G, 0.31)[0, 9] == 100.0


def test_ground_steeper_than_the_chair_may_lean_is_no_way_whatever_its_risk():
    truth = np.zeros(G.shape, np.float32)
    truth[:, 9:11] = 80.0  # a steep band: high risk, below lethal
    steep = np.zeros(G.shape, bool)
    steep[:, 9:11] = True
    assert route_answer(truth, G, (0.5, 1.5), (5.5, 1.5), 0.31).reachable
    assert not route_answer(truth, G, (0.5, 1.5), (5.5, 1.5), 0.31, impassable=steep).reachable
    steep[0:4, 9:11] = False  # a gentler way round the bottom, 1.2 m wide
    answer = route_answer(truth, G, (0.5, 1.5), (5.5, 1.5), 0.31, impassable=steep)
    assert answer.reachable and answer.peak_risk == 0.8


def test_the_true_slope_is_the_hills_gradient():
    from lrm_nav.sim.truth import true_slope
    from lrm_nav.sim.world import generate_world
    from lrm_nav.sim.world_files import load_layout

    world = generate_world(1, 1.0, load_layout())
    geometry = GridGeometry.covering(-28.0, -18.0, 28.0, 18.0, 0.5)
    slope = true_slope(world, geometry)
    x, y = geometry.cell_centers()
    _, gx, gy = world.ground(x, y)
    assert slope.shape == geometry.shape and slope.max() > 5.0  # seed 1 has a steep hill
    i = np.unravel_index(np.argmax(slope), slope.shape)
    assert np.isclose(np.tan(np.radians(slope[i])), np.hypot(gx[i], gy[i]))
