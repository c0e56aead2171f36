"""The global route to the goal (beyond the paper): Dijkstra from the goal over a risk grid, risk as cost.

Goals in a field hospital lie behind tents, beyond the 10 m window and the 4 s horizon, so MPPI tracks a
route: the latched precomputed layers with the newest fused window pasted over them, lethal cells blocked
with the chair's half-width inflated, unknown ground passable, and each metre costing 1 + risk_weight * mu.
The same search gives the cost-to-go from every cell, which MPPI's terminal terms read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt

from lrm_nav.core.bounds import check_allocation
from lrm_nav.core.compiled import jit
from lrm_nav.core.fusion import FusionRule
from lrm_nav.core.geometry import bilinear_at
from lrm_nav.core.grid import GridGeometry, sample
from lrm_nav.core.mppi.costmap import _as_2d
from lrm_nav.core.settings import nested, setting


@dataclass(frozen=True)
class RouteSettings:
    """What a metre of route costs: 1, plus risk, plus nearness to walls (Nav2's inflation gradient)."""

    risk_weight: float = setting(10.0, "a metre through fused risk mu costs 1 + this * mu metres")
    clearance_weight: float = setting(3.0, "... plus up to this much more next to lethal cells: routes keep to "
                                           "the middle of passages and meet doors square on")
    clearance_distance: float = setting(0.9, "over which the clearance cost fades out", "m")
    # How the latched precomputed layers (slope, static) combine for the route; none: obstacles only.
    rule: FusionRule = nested(FusionRule)

    def validate(self) -> None:
        if self.risk_weight < 0.0 or self.clearance_weight < 0.0 or not self.clearance_distance > 0.0:
            raise ValueError("route_risk_weight and route_clearance_weight must not be negative and "
                             f"route_clearance_distance must be positive, got {self.risk_weight}, "
                             f"{self.clearance_weight}, {self.clearance_distance}")


def lethal_distance(mu: np.ndarray, resolution: float, lethal: float = 1.0) -> np.ndarray:
    """Distance (m, centre to centre) from each cell to the nearest lethal cell; inf when there is none."""
    lethal_cells = np.nan_to_num(mu, nan=0.0) >= lethal
    if not lethal_cells.any():
        return np.full(lethal_cells.shape, np.inf)
    return distance_transform_edt(~lethal_cells) * resolution


def blocked_cells(mu: np.ndarray, resolution: float, half_width: float, lethal: float = 1.0) -> np.ndarray:
    """Cells the chair's centre may not be in: within ``half_width`` (m, centre to centre) of a lethal cell."""
    return lethal_distance(mu, resolution, lethal) <= half_width


@dataclass
class CostToGo:
    """The route planner's cost from every cell to the goal (m, each metre weighted 1 + risk_weight * mu;
    on open risk-free ground, the distance to the goal around obstacles) and the direction of travel there
    (rad: towards the cell about a metre further along the cheapest way). MPPI's terminal terms read it,
    so a rollout is rewarded for progress along the way to the goal, never for cutting a corner through
    a wall towards a point beyond it."""

    geometry: GridGeometry
    value: np.ndarray  # (rows, cols) float32, finite
    heading: np.ndarray  # (rows, cols) float32

    def __post_init__(self):
        self._highest = np.float32(self.value.max())  # the value off the grid, once per field

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear cost-to-go at world points (any shape); the grid's highest value off it."""
        x = np.asarray(x, dtype=np.float32)
        out = np.empty(x.size, dtype=np.float32)
        g = self.geometry
        _bilinear(self.value, self._highest, np.float32(g.origin_x), np.float32(g.origin_y),
                  np.float32(1.0 / g.resolution), np.ascontiguousarray(x).reshape(-1),
                  np.ascontiguousarray(y, dtype=np.float32).reshape(-1), out)
        return out.reshape(x.shape)

    def heading_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Direction of travel (rad) of the cell under each world point; 0 off the grid."""
        return sample(self.heading, self.geometry, x, y, outside=0.0)


# A blocked cell's steps cost this many times a free one's: the field stays finite and rises into the
# inflation round obstacles, so rollouts ending near a wall still compare sensibly.
BLOCKED_STEP_FACTOR = 5.0
# How far along the cheapest way (m) the direction of travel looks ahead: 3 cells at 0.3 m.
HEADING_LOOKAHEAD = 0.9


def heading_cells(resolution: float) -> int:
    """Cells of the cheapest way that the direction of travel looks ahead at ``resolution``."""
    return max(1, int(round(HEADING_LOOKAHEAD / resolution)))


def plan(mu: np.ndarray, geometry: GridGeometry, start, goal, half_width: float, costs: RouteSettings,
         lethal: float, settle_radius: float = 0.0):
    """(route, cost_to_go): the cheapest 8-connected path of cell centres from ``start`` to ``goal`` (world
    m) as (n, 2), and the cost-to-go field it descends; (None, None) when no free path exists.

    ``mu`` (rows, cols): fused risk 0..1, NaN unknown (costed as ``costs.rule.unknown_risk``); ``lethal``: mu
    at and above which a cell is an obstacle. Each metre costs 1 + risk_weight * mu, plus up to
    ``clearance_weight`` more at the edge of the inflation, falling to nothing ``clearance_distance`` m further out (Nav2's inflation gradient): the route keeps to the middle
    of passages and meets a door square on, leaving a 1.1 m chair room to turn. Start and goal are moved
    to the nearest unblocked cell if they sit in the inflation (the chair may start next to a wall).

    ``settle_radius`` (m, 0: the whole grid): the search from the goal stops once every free cell within
    this distance of the start is settled, so the cost-to-go is exact where the chair can get to before the
    next plan, and the far value (as for unreachable cells) beyond; the route is the same either way.
    """
    if geometry.origin_yaw != 0.0:
        raise ValueError("the route grid must be axis-aligned")
    rows, cols = geometry.shape
    if mu.shape != geometry.shape or mu.size == 0:
        raise ValueError(f"the route grid needs cells: risk {mu.shape} on a grid of {geometry.shape}")
    check_allocation(rows * cols, "a route search")
    distance = lethal_distance(mu, geometry.resolution, lethal)
    blocked = distance <= half_width
    risk = np.nan_to_num(np.asarray(mu, dtype=np.float64), nan=costs.rule.unknown_risk)
    # Each cell's cost per metre beyond the first: risk, and nearness to lethal cells.
    extra = costs.risk_weight * risk
    if costs.clearance_weight > 0.0:
        extra += costs.clearance_weight * np.clip(1.0 - (distance - half_width) / costs.clearance_distance, 0.0, 1.0)
    if not extra.min() >= 0.0:  # the search needs no step to cost less than its length
        raise ValueError("route costs must not be negative (risk_weight, unknown_risk, clearance_weight)")
    free = ~blocked
    if not free.any():
        return None, None
    start_cell = _nearest_free(geometry, free, start)
    goal_cell = _nearest_free(geometry, free, goal)
    if start_cell is None or goal_cell is None:
        return None, None
    start_index = start_cell[0] * cols + start_cell[1]
    goal_index = goal_cell[0] * cols + goal_cell[1]
    dist = np.full(rows * cols, np.inf)
    towards = np.full(rows * cols, -1, dtype=np.int64)
    _cost_to_go(free, extra, geometry.resolution, goal_index, BLOCKED_STEP_FACTOR, dist, towards,
                start_index, settle_radius / geometry.resolution)
    # The first pass settles free cells only: a free start reached in it has a free path all the way.
    if start_index != goal_index and not _reached_freely(towards, free.reshape(-1), start_index, goal_index):
        return None, None
    path = [start_index]
    while path[-1] != goal_index:
        path.append(int(towards[path[-1]]))
    cells = np.array(path)
    x, y = geometry.cell_to_world(cells % cols, cells // cols)
    route = np.stack([x, y], axis=1)

    finite = np.isfinite(dist)
    value = np.where(finite, dist, (dist[finite].max() if finite.any() else 0.0) + 100.0).astype(np.float32)
    heading = np.empty(rows * cols, dtype=np.float32)
    _headings(towards, cols, heading_cells(geometry.resolution), heading)
    return route, CostToGo(geometry, value.reshape(rows, cols), heading.reshape(rows, cols))


def _reached_freely(towards, free, start, goal) -> bool:
    # The start's way to the goal exists and never leaves the free cells.
    cell, steps = start, 0
    while cell != goal:
        cell = int(towards[cell])
        steps += 1
        if cell < 0 or not free[cell] or steps > towards.size:
            return False
    return True


def plan_route(mu: np.ndarray, geometry: GridGeometry, start, goal, half_width: float, costs: RouteSettings,
               lethal: float) -> np.ndarray | None:
    """The route of ``plan`` alone: (n, 2) or None. The search stops once the start is settled."""
    return plan(mu, geometry, start, goal, half_width, costs, lethal, settle_radius=geometry.resolution)[0]


TIE = 1e-9  # m: costs closer than this are the same (sums of the same steps in another order)


@jit
def _cost_to_go(free, extra, resolution, goal, blocked_factor, dist, towards, centre, settle_cells):
    """Dijkstra from ``goal`` (a flat index) over the 8-connected free cells; a step between cells a and b
    costs its length * (1 + (extra_a + extra_b) / 2), stopping once every free cell within
    ``settle_cells`` (cells; 0: no limit) of the cell ``centre`` is settled. Then the blocked cells are filled
    from the settled free ones, their steps costing ``blocked_factor`` times more. ``dist``: cost to the
    goal; ``towards``: the neighbour one step closer (-1 at the goal and where unreachable or unsettled)."""
    rows, cols = free.shape
    n = rows * cols
    free_cells = free.reshape(-1)
    centre_r, centre_c = centre // cols, centre % cols
    near = np.zeros(n, dtype=np.bool_)  # the free cells that must be settled before the search may stop
    unsettled = 0
    if settle_cells > 0.0:
        reach = int(settle_cells) + 1
        for r in range(max(centre_r - reach, 0), min(centre_r + reach + 1, rows)):
            for c in range(max(centre_c - reach, 0), min(centre_c + reach + 1, cols)):
                if free[r, c] and (r - centre_r) ** 2 + (c - centre_c) ** 2 <= settle_cells * settle_cells:
                    near[r * cols + c] = True
                    unsettled += 1
    done = np.zeros(n, dtype=np.bool_)
    dist[goal] = 0.0
    seeds = np.array([goal])
    if _settle(free_cells, extra.reshape(-1), rows, cols, resolution, 1.0, True, seeds, dist, towards, done,
               near, unsettled):
        for i in range(n):  # what is left unsettled is beyond reach: unknown, as if unreachable
            if not done[i]:
                dist[i] = np.inf
                towards[i] = -1
    # The blocked cells, from the settled free cells that border them.
    border = np.zeros(n, dtype=np.bool_)
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            if free[r, c] and np.isfinite(dist[i]):
                for rr in range(max(r - 1, 0), min(r + 2, rows)):
                    for cc in range(max(c - 1, 0), min(c + 2, cols)):
                        border[i] |= not free[rr, cc]
    seeds = np.nonzero(border)[0]
    if seeds.size:
        _settle(free_cells, extra.reshape(-1), rows, cols, resolution, blocked_factor, False, seeds, dist, towards,
                done, near, 0)


@jit
def _settle(free, extra, rows, cols, resolution, factor, on_free, seeds, dist, towards, done, near, unsettled):
    """One Dijkstra pass from ``seeds`` (their ``dist`` set) over the cells whose ``free`` is ``on_free``,
    each step costing ``factor`` times its length * (1 + mean extra). A bucket queue (Dial's, buckets of
    the cheapest step's width, so every cell in the lowest bucket is settled): each cell is queued,
    moved and taken in constant time. Returns True when it stopped early, once the ``unsettled`` cells
    marked ``near`` were settled."""
    n = rows * cols
    diagonal = resolution * np.sqrt(2.0)
    width = 0.999 * resolution * factor  # just under the cheapest step (extras are never negative)
    lowest, highest = np.inf, 0.0
    for i in seeds:
        lowest, highest = min(lowest, dist[i]), max(highest, dist[i])
    # Every queued cost lies within (the seeds' span + the dearest step) of the lowest: the buckets wrap.
    buckets = int((highest - lowest + diagonal * factor * (1.0 + extra.max())) / width) + 2
    head = np.full(buckets, -1, dtype=np.int64)  # each bucket a doubly linked list of cells
    after = np.empty(n, dtype=np.int64)
    before = np.empty(n, dtype=np.int64)
    bucket_of = np.full(n, -1, dtype=np.int64)
    for i in seeds:
        done[i] = False
        b = int(dist[i] / width) % buckets
        after[i], before[i] = head[b], -1
        if head[b] >= 0:
            before[head[b]] = i
        head[b], bucket_of[i] = i, b
    queued = seeds.size
    current = int(lowest / width)
    while queued > 0:
        b = current % buckets
        cell = head[b]
        while cell >= 0:
            head[b] = after[cell]
            if after[cell] >= 0:
                before[after[cell]] = -1
            bucket_of[cell] = -1
            queued -= 1
            done[cell] = True
            if unsettled > 0 and near[cell]:
                unsettled -= 1
                if unsettled == 0:
                    return True
            d = dist[cell]
            here = 1.0 + 0.5 * extra[cell]
            r, c = cell // cols, cell % cols
            for dr in (-1, 0, 1):
                rr = r + dr
                if rr < 0 or rr >= rows:
                    continue
                for dc in (-1, 0, 1):
                    cc = c + dc
                    if (dr == 0 and dc == 0) or cc < 0 or cc >= cols:
                        continue
                    other = rr * cols + cc
                    if done[other] or free[other] != on_free:
                        continue
                    step = diagonal if dr != 0 and dc != 0 else resolution
                    value = d + step * factor * (here + 0.5 * extra[other])
                    if value >= dist[other] - TIE:
                        # Of equally cheap ways (open ground has many), step to the cell nearest the goal:
                        # the way takes its diagonals first and runs straight at the end, through a door.
                        if value <= dist[other] + TIE and d < dist[towards[other]]:
                            towards[other] = cell
                        continue
                    dist[other], towards[other] = value, cell
                    was = bucket_of[other]
                    if was >= 0:  # out of its old bucket
                        if before[other] >= 0:
                            after[before[other]] = after[other]
                        else:
                            head[was] = after[other]
                        if after[other] >= 0:
                            before[after[other]] = before[other]
                    else:
                        queued += 1
                    into = int(value / width) % buckets
                    after[other], before[other] = head[into], -1
                    if head[into] >= 0:
                        before[head[into]] = other
                    head[into], bucket_of[other] = other, into
            cell = head[b]
        current += 1
    return False


@jit
def _headings(towards, cols, steps, out):
    """Per cell, the direction (rad, on the axis-aligned grid) to the cell ``steps`` further along its
    cheapest way (as far as the way goes; 0 where it goes nowhere)."""
    for i in range(towards.size):
        if towards[i] < 0:  # the goal, or unreached
            out[i] = 0.0
            continue
        ahead = i
        for _ in range(steps):
            if towards[ahead] >= 0:
                ahead = towards[ahead]
        out[i] = np.arctan2(ahead // cols - i // cols, ahead % cols - i % cols)


@jit
def _bilinear(table, highest, x0, y0, inv, x, y, out):
    rows, cols = table.shape
    for i in range(x.shape[0]):
        # Continuous coordinates with cell centres at whole numbers.
        u = (x[i] - x0) * inv - 0.5
        v = (y[i] - y0) * inv - 0.5
        if not (u >= -0.5 and v >= -0.5 and u <= cols - 0.5 and v <= rows - 0.5):  # off the grid, or NaN
            out[i] = highest
            continue
        # Within half a cell of the edge: the edge cell's value.
        out[i] = bilinear_at(table, min(max(u, 0.0), cols - 1.0), min(max(v, 0.0), rows - 1.0))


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


class RouteField:
    """Distance (m) from each cell of a grid to the global route, for the route critic. Built once per
    route on the route's own grid (not per cycle on the moving window); 0 off that grid."""

    def __init__(self, route: np.ndarray, geometry: GridGeometry):
        if geometry.origin_yaw != 0.0:
            raise ValueError("the route grid must be axis-aligned")
        self.geometry = geometry
        route = np.asarray(route, dtype=np.float64).reshape(-1, 2)
        # Densify the polyline to half a cell, so every cell it crosses is marked.
        seg = np.diff(route, axis=0)
        n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / (geometry.resolution / 2))).astype(int)
        which = np.repeat(np.arange(len(seg)), n)
        frac = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 1) / np.repeat(n, n)
        pts = np.vstack([route[:1], route[which] + frac[:, None] * seg[which]])
        col, row = geometry.world_to_cell(pts[:, 0], pts[:, 1])
        inside = geometry.contains_cell(col, row)
        on_route = np.zeros(geometry.shape, dtype=bool)
        on_route[row[inside], col[inside]] = True
        if on_route.any():
            dist = distance_transform_edt(~on_route) * geometry.resolution
        else:  # the route lies outside the grid: no guidance on it
            dist = np.zeros(geometry.shape)
        self.table = dist.astype(np.float32)

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distances at world points (2-D arrays); 0 off the grid."""
        x, y = _as_2d(x), _as_2d(y)
        g = self.geometry
        out = np.empty(x.shape, dtype=np.float32)
        _cell_values(self.table, np.float32(g.origin_x), np.float32(g.origin_y), np.float32(1.0 / g.resolution),
                     x, y, np.float32(0.0), out)
        return out


@jit
def _cell_values(table, x0, y0, inv, x, y, outside, out):
    height, width = table.shape
    rows, cols = x.shape
    for i in range(rows):
        for j in range(cols):
            u = (x[i, j] - x0) * inv
            v = (y[i, j] - y0) * inv
            # The comparisons are false for NaN too: off the grid.
            if u >= 0.0 and v >= 0.0 and u < width and v < height:
                out[i, j] = table[int(v), int(u)]
            else:
                out[i, j] = outside
