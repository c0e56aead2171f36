"""The global route to the goal (beyond the paper): A* over a risk grid, risk as cost.

Goals in a field hospital lie behind tents, beyond the 10 m window and the 4 s horizon, so MPPI tracks a
route: the latched precomputed layers with the newest fused window pasted over them, lethal cells blocked
with the chair's half-width inflated, unknown ground passable, and each metre costing 1 + risk_weight * mu.
"""

from __future__ import annotations

import heapq

import numpy as np
from scipy.ndimage import distance_transform_edt

from lrm_nav.core.compiled import jit
from lrm_nav.core.grid import GridGeometry


def blocked_cells(mu: np.ndarray, resolution: float, half_width: float, lethal: float = 1.0) -> np.ndarray:
    """Cells the chair's centre may not be in: within ``half_width`` (m, centre to centre) of a lethal cell."""
    lethal_cells = np.nan_to_num(mu, nan=0.0) >= lethal
    if not lethal_cells.any():
        return lethal_cells
    return distance_transform_edt(~lethal_cells) * resolution <= half_width


def plan_route(mu: np.ndarray, geometry: GridGeometry, start, goal, half_width: float,
               risk_weight: float = 10.0, unknown_risk: float = 0.0, lethal: float = 1.0):
    """The cheapest 8-connected path of cell centres from ``start`` to ``goal`` (world m), as (n, 2), or None.

    ``mu`` (rows, cols): fused risk 0..1, NaN unknown (costed as ``unknown_risk``). Start and goal are
    moved to the nearest unblocked cell if they sit in the inflation (the chair may start next to a wall).
    """
    rows, cols = geometry.shape
    blocked = blocked_cells(mu, geometry.resolution, half_width, lethal)
    risk = np.nan_to_num(np.asarray(mu, dtype=np.float64), nan=unknown_risk)
    free = ~blocked
    if not free.any():
        return None
    start_cell = _nearest_free(geometry, free, start)
    goal_cell = _nearest_free(geometry, free, goal)
    if start_cell is None or goal_cell is None:
        return None
    start_index = start_cell[0] * cols + start_cell[1]
    goal_index = goal_cell[0] * cols + goal_cell[1]
    pred = np.full(rows * cols, -1, dtype=np.int64)
    if not np.isfinite(_grid_astar(free, risk, geometry.resolution, float(risk_weight), start_index, goal_index,
                                   pred)):
        return None
    path = [goal_index]
    while path[-1] != start_index:
        path.append(int(pred[path[-1]]))
    cells = np.array(path[::-1])
    x, y = geometry.cell_to_world(cells % cols, cells // cols)
    return np.stack([x, y], axis=1)


@jit
def _grid_astar(free, risk, resolution, risk_weight, start, goal, pred):
    """A* over the 8-connected free cells from ``start`` until ``goal`` is settled (flat indices); a step
    between cells a and b costs its length * (1 + risk_weight * (mu_a + mu_b) / 2), so the octile distance
    (every metre costs at least 1) is a consistent heuristic and the path is the cheapest, as Dijkstra's.
    Fills ``pred`` and returns the goal's cost (inf when unreachable)."""
    rows, cols = free.shape
    goal_r, goal_c = goal // cols, goal % cols
    dist = np.full(rows * cols, np.inf)
    done = np.zeros(rows * cols, dtype=np.bool_)
    dist[start] = 0.0
    heap = [(0.0, start)]
    diagonal = resolution * np.sqrt(2.0)
    while len(heap) > 0:
        _, cell = heapq.heappop(heap)
        if done[cell]:
            continue
        done[cell] = True
        if cell == goal:
            break
        d = dist[cell]
        r, c = cell // cols, cell % cols
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr, cc = r + dr, c + dc
                if (dr == 0 and dc == 0) or rr < 0 or rr >= rows or cc < 0 or cc >= cols or not free[rr, cc]:
                    continue
                step = diagonal if dr != 0 and dc != 0 else resolution
                nd = d + step * (1.0 + risk_weight * 0.5 * (risk[r, c] + risk[rr, cc]))
                other = rr * cols + cc
                if nd < dist[other]:
                    dist[other] = nd
                    pred[other] = cell
                    du, dv = abs(cc - goal_c), abs(rr - goal_r)
                    heuristic = (max(du, dv) - min(du, dv)) * resolution + min(du, dv) * diagonal
                    heapq.heappush(heap, (nd + heuristic, other))
    return dist[goal]


def _nearest_free(geometry: GridGeometry, free: np.ndarray, point):
    col, row = geometry.world_to_cell(point[0], point[1])
    col, row = int(np.clip(col, 0, geometry.width - 1)), int(np.clip(row, 0, geometry.height - 1))
    if free[row, col]:
        return row, col
    rows, cols = np.nonzero(free)
    if rows.size == 0:
        return None
    x, y = geometry.cell_to_world(cols, rows)
    i = int(np.argmin(np.hypot(x - point[0], y - point[1])))
    return int(rows[i]), int(cols[i])


def route_blocked(route: np.ndarray, mu: np.ndarray, geometry: GridGeometry, half_width: float,
                  lethal: float = 1.0) -> bool:
    """True when the route passes through a blocked cell of ``mu`` (e.g. the newest fused window)."""
    blocked = blocked_cells(mu, geometry.resolution, half_width, lethal)
    col, row = geometry.world_to_cell(route[:, 0], route[:, 1])
    inside = geometry.contains_cell(col, row)
    return bool(blocked[row[inside], col[inside]].any())


def lookahead_point(route: np.ndarray, position, distance: float) -> tuple[np.ndarray, int]:
    """The point ``distance`` m along the route past its point nearest ``position``, and that point's index."""
    nearest = int(np.argmin(np.hypot(route[:, 0] - position[0], route[:, 1] - position[1])))
    steps = np.hypot(*np.diff(route[nearest:], axis=0).T) if nearest < len(route) - 1 else np.zeros(0)
    travelled = np.cumsum(steps)
    ahead = int(np.searchsorted(travelled, distance))
    index = min(nearest + ahead + 1, len(route) - 1) if len(steps) else nearest
    return route[index], nearest
