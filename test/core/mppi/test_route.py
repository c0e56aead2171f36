"""The global route: the cheapest path, checked against scipy's Dijkstra on the same graph."""

import math

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.mppi.route import RouteSettings, blocked_cells, lethal_distance, plan, plan_route

RISK_WEIGHT = 10.0
# The paper's risk as cost, without the clearance gradient (tested on its own below).
COSTS = RouteSettings(risk_weight=RISK_WEIGHT, clearance_weight=0.0)


def _step_cost(mu, a, b, resolution):
    (ra, ca), (rb, cb) = a, b
    return resolution * math.hypot(ra - rb, ca - cb) * (1 + RISK_WEIGHT * 0.5 * (mu[ra, ca] + mu[rb, cb]))


def _reference_cost(mu, free, start, goal, resolution):
    rows, cols = mu.shape
    src, dst, weight = [], [], []
    for r in range(rows):
        for c in range(cols):
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    rr, cc = r + dr, c + dc
                    if (dr or dc) and 0 <= rr < rows and 0 <= cc < cols and free[r, c] and free[rr, cc]:
                        src.append(r * cols + c)
                        dst.append(rr * cols + cc)
                        weight.append(_step_cost(mu, (r, c), (rr, cc), resolution))
    graph = csr_matrix((weight, (src, dst)), shape=(rows * cols, rows * cols))
    return dijkstra(graph, indices=start[0] * cols + start[1])[goal[0] * cols + goal[1]]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_route_is_the_cheapest_path_on_the_grid(seed):
    rng = np.random.default_rng(seed)
    geometry = GridGeometry(0.3, 40, 30, 0.0, 0.0)
    mu = rng.uniform(0.0, 0.8, size=geometry.shape).astype(np.float32)
    mu[5:25, 12:14] = 1.0  # a wall with a way round either end
    mu[rng.random(geometry.shape) < 0.03] = 1.0
    start, goal = (15, 3), (14, 36)  # (row, col), both free of the inflation below
    mu[13:18, 1:6] = 0.0
    mu[12:17, 34:39] = 0.0
    half_width = 0.3
    route = plan_route(mu, geometry, geometry.cell_to_world(start[1], start[0]),
                       geometry.cell_to_world(goal[1], goal[0]), half_width, COSTS, lethal=1.0)
    assert route is not None
    col, row = geometry.world_to_cell(route[:, 0], route[:, 1])
    cells = list(zip(row, col))
    assert cells[0] == start and cells[-1] == goal
    free = ~blocked_cells(mu, geometry.resolution, half_width)
    assert all(free[r, c] for r, c in cells)
    steps = list(zip(cells[:-1], cells[1:]))
    assert all(max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1 for a, b in steps)  # 8-connected moves
    cost = sum(_step_cost(mu, a, b, geometry.resolution) for a, b in steps)
    assert cost == pytest.approx(_reference_cost(mu, free, start, goal, geometry.resolution), rel=1e-6)  # mu is float32


def test_no_route_when_the_goal_is_walled_off():
    geometry = GridGeometry(0.3, 30, 30, 0.0, 0.0)
    mu = np.zeros(geometry.shape, np.float32)
    mu[:, 15] = 1.0
    assert plan_route(mu, geometry, (1.0, 4.5), (8.0, 4.5), 0.3, COSTS, lethal=1.0) is None


def test_clearance_cost_keeps_the_route_off_the_walls_where_there_is_room():
    geometry = GridGeometry(0.3, 40, 40, 0.0, 0.0)
    x, y = geometry.cell_centers()
    mu = np.zeros(geometry.shape, np.float32)
    mu[(x > 4.5) & (x < 7.5) & (y < 8.0)] = 1.0  # a block to go round, open ground beyond its end
    start, goal = (2.0, 2.0), (10.0, 2.0)
    distance = lethal_distance(mu, geometry.resolution)

    def closest(route):
        col, row = geometry.world_to_cell(route[:, 0], route[:, 1])
        return distance[row, col].min()

    hugging = plan_route(mu, geometry, start, goal, 0.36, COSTS, lethal=1.0)
    keeping = plan_route(mu, geometry, start, goal, 0.36,
                         RouteSettings(risk_weight=RISK_WEIGHT, clearance_weight=3.0, clearance_distance=0.9), 1.0)
    assert closest(hugging) < 0.36 + 0.3  # the shortest way brushes the corners
    assert closest(keeping) >= 0.36 + 0.6  # a wider berth, with room all round
    assert len(keeping) < 1.5 * len(hugging)  # for a modest detour


@pytest.mark.parametrize("seed", [0, 1])
def test_a_search_stopped_round_the_chair_keeps_the_route_and_the_cost_to_go_within_reach(seed):
    rng = np.random.default_rng(seed)
    geometry = GridGeometry(0.3, 120, 60, 0.0, 0.0)
    mu = rng.uniform(0.0, 0.5, size=geometry.shape).astype(np.float32)
    mu[10:50, 60:62] = 1.0  # a wall across the middle
    mu[rng.random(geometry.shape) < 0.02] = 1.0
    start, goal = (13.0, 9.0), (33.0, 9.0)  # the far end of the grid lies beyond the chair
    mu[25:36, 38:48] = 0.0
    mu[25:36, 105:115] = 0.0
    args = (mu, geometry, start, goal, 0.3, RouteSettings(RISK_WEIGHT, 3.0, 0.9), 1.0)
    full_route, full = plan(*args)
    route, near = plan(*args, settle_radius=4.0)
    np.testing.assert_array_equal(route, full_route)
    x, y = geometry.cell_centers()
    within = np.hypot(x - start[0], y - start[1]) <= 4.0
    np.testing.assert_array_equal(near.value[within], full.value[within])
    np.testing.assert_array_equal(near.heading[within], full.heading[within])
    # The search stopped: the cells it left (the far value) cost more than any within reach, but for the
    # width of one bucket of its queue (the cheapest step, 0.3).
    left = near.value == near.value.max()
    assert left.mean() > 0.2
    assert full.value[left].min() >= full.value[within & ~blocked_cells(mu, 0.3, 0.3)].max() - 0.3
