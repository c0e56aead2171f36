"""The simulated expeditionary field hospital: a fixed layout (``config/field_hospital.yaml``) and, per trial,
terrain patches, slope patches and people drawn from a seed and a density rho. Same seed, same world.

The world writes what the layer nodes read on a real deployment: a DEM GeoTIFF of its elevation
(``slope_layer``), a PLY cloud of its static structures (``static_layer``) and a scenario file for the
fake base (obstacles, terrain, hills). It also knows its ground truth (surface class and elevation at any
point, the true risk map) for the simulated cameras and the evaluation; the layers never see it.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from lrm_nav.core.compiled import jit
from lrm_nav.core.fusion import noisy_or
from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.layers.slope import slope_tiers
from lrm_nav.sim.scenario import TERRAIN_TYPES, Hill, Patch, Scenario

# ADE20K ids of what the cameras see (../shared/data/ade20k_id2label.json).
ADE = {"wall": 0, "sky": 2, "floor": 3, "road": 6, "grass": 9, "person": 12, "earth": 13, "path": 52,
       "rock": 34, "dirt track": 91, "tent": 114}
# Surface kinds: (ADE class the cameras see, terrain the fake base rolls on).
SURFACES = {
    "ground": ("road", "hard"),  # the site's compacted ground
    "walkway": ("path", "gravel"),
    "floor": ("floor", "hard"),  # tent floors
    "gravel": ("dirt track", "gravel"),
    "mud": ("earth", "mud"),
    "grass": ("grass", "grass"),
    "rock": ("rock", "rock"),
}
PATCH_TYPES = ("gravel", "mud", "grass", "rock")
WALL_THICKNESS = 0.15
TENT_HEIGHT = 2.5
PERSON_RADIUS = 0.25
PERSON_HEIGHT = 1.75
# The DEM's projected CRS and the easting/northing of world (0, 0): UTM 36N, as for a site in Uganda.
DEM_CRS = "EPSG:32636"
DEM_ORIGIN = (500000.0, 100000.0)


def load_layout(path=None) -> dict:
    from lrm_nav.io.paths import read_config

    return yaml.safe_load(Path(path).read_text()) if path else read_config("field_hospital.yaml")


@dataclass
class Tent:
    name: str
    center: tuple
    size: tuple  # (x, y) extent
    door: str  # side facing the staging area: north or south
    door_width: float

    @property
    def inside(self) -> tuple:
        """A point in the module, 2 m in from the door: where a patient is taken."""
        sign = 1.0 if self.door == "north" else -1.0
        return self.center[0], self.center[1] + sign * (self.size[1] / 2.0 - 2.0)

    @property
    def doorstep(self) -> tuple:
        """A point 1.5 m outside the door."""
        sign = 1.0 if self.door == "north" else -1.0
        return self.center[0], self.center[1] + sign * (self.size[1] / 2.0 + 1.5)

    def walls(self) -> list:
        """Axis-aligned wall boxes (xmin, xmax, ymin, ymax), the door side split by the door gap."""
        cx, cy = self.center
        hx, hy, t = self.size[0] / 2.0, self.size[1] / 2.0, WALL_THICKNESS
        boxes = [(cx - hx, cx - hx + t, cy - hy, cy + hy), (cx + hx - t, cx + hx, cy - hy, cy + hy)]
        door_y = cy + hy - t if self.door == "north" else cy - hy
        other_y = cy - hy if self.door == "north" else cy + hy - t
        boxes.append((cx - hx, cx + hx, other_y, other_y + t))
        half_door = self.door_width / 2.0
        boxes.append((cx - hx, cx - half_door, door_y, door_y + t))
        boxes.append((cx + half_door, cx + hx, door_y, door_y + t))
        return boxes

    def contains(self, x, y, margin: float = 0.0) -> np.ndarray:
        return ((np.abs(np.asarray(x) - self.center[0]) <= self.size[0] / 2.0 + margin)
                & (np.abs(np.asarray(y) - self.center[1]) <= self.size[1] / 2.0 + margin))


@dataclass
class Person:
    """Walks a closed route of waypoints at a constant speed; position(t) is exact and repeatable."""

    waypoints: np.ndarray  # (n, 2), closed (last joins first)
    speed: float
    phase: float  # m along the route at t = 0

    def __post_init__(self):
        pts = np.vstack([self.waypoints, self.waypoints[:1]]).astype(float)
        seg = np.hypot(*np.diff(pts, axis=0).T)
        # Plain floats: position() runs for every person at every physics step.
        self._pts = pts.tolist()
        self._seg = seg.tolist()
        self._ends = np.cumsum(seg).tolist()

    def position(self, t: float) -> tuple:
        total = self._ends[-1] if self._ends else 0.0
        if total <= 0.0:  # a person standing still
            return self._pts[0][0], self._pts[0][1]
        s = (self.phase + self.speed * t) % total
        i = min(bisect.bisect_right(self._ends, s), len(self._seg) - 1)
        a = (s - (self._ends[i] - self._seg[i])) / self._seg[i] if self._seg[i] > 0 else 0.0
        (x0, y0), (x1, y1) = self._pts[i], self._pts[i + 1]
        return x0 + a * (x1 - x0), y0 + a * (y1 - y0)


class Crowd:
    """The world's people on their routes, giving way to the chair as people in a field hospital do.

    A person whose way the chair is in (its centre within ``yield_distance`` m ahead) waits, for at most
    ``max_wait`` s; then they step ``sidestep`` m aside (away from the chair, at walking pace) and walk
    on past it, and step back once the chair is well behind. Each person keeps their own clock, which
    stops while they wait. Nobody walks on within ``keep_clear`` m of the chair's drive axle (the chair
    reaches 0.8 m ahead of it; ``touch``: a person there would touch it): they step aside or stand
    instead. A chair that drives into a person is still a contact."""

    def __init__(self, people: list, yield_distance: float = 1.5, max_wait: float = 4.0, sidestep: float = 1.2,
                 step_speed: float = 0.8, clear_distance: float = 3.0, keep_clear: float = 1.1,
                 touch: float = 0.9):
        self.people = list(people)
        self.keep_clear, self.touch = keep_clear, touch
        self.yield_distance, self.max_wait, self.sidestep = yield_distance, max_wait, sidestep
        self.step_speed, self.clear_distance = step_speed, clear_distance
        n = len(self.people)
        self.clock = [0.0] * n  # s along each person's own route
        self.waited = [0.0] * n
        self.side = [0.0] * n  # -1, 0 or +1: which way the person has stepped
        self.offset = [0.0] * n  # m to the left of their route
        self._positions = None

    def _frame(self, i: int, clock: float):
        """(x, y on the route, unit heading (hx, hy)) of person ``i`` at ``clock``; left is (-hy, hx)."""
        x, y = self.people[i].position(clock)
        ax, ay = self.people[i].position(clock + 0.5)
        norm = math.hypot(ax - x, ay - y)
        return (x, y, (ax - x) / norm, (ay - y) / norm) if norm > 1e-9 else (x, y, 1.0, 0.0)

    def _at(self, i: int, clock: float, offset: float) -> tuple:
        x, y, hx, hy = self._frame(i, clock)
        return x - offset * hy, y + offset * hx

    def positions(self) -> np.ndarray:
        if self._positions is None:
            self._positions = [self._at(i, self.clock[i], self.offset[i]) for i in range(len(self.people))]
        return np.array(self._positions, dtype=float).reshape(-1, 2)

    def advance(self, dt: float, chair_xy) -> np.ndarray:
        """Step every person by ``dt`` s with the chair at ``chair_xy``; returns the new positions."""
        cx, cy = float(chair_xy[0]), float(chair_xy[1])
        self.positions()
        for i in range(len(self.people)):
            _, _, hx, hy = self._frame(i, self.clock[i])
            px, py = self._positions[i]
            dx, dy = cx - px, cy - py
            distance = math.hypot(dx, dy)
            in_way = distance < self.yield_distance and hx * dx + hy * dy > 0.0
            if distance > self.clear_distance:
                self.waited[i], self.side[i] = 0.0, 0.0
            if in_way and self.side[i] == 0.0 and self.waited[i] < self.max_wait:
                self.waited[i] += dt  # wait for the chair to pass
                continue
            if in_way and self.side[i] == 0.0:  # waited long enough: step aside, away from the chair
                self.side[i] = -1.0 if -hy * dx + hx * dy > 0.0 else 1.0
            target = self.side[i] * self.sidestep
            step = self.step_speed * dt
            offset = self.offset[i] + min(max(target - self.offset[i], -step), step)
            # Walk on (and step aside) unless that closes in on the chair within keep_clear; else only step
            # aside, unless that touches it; else stand.
            for clock, clear in ((self.clock[i] + dt, self.keep_clear), (self.clock[i], self.touch)):
                there = self._at(i, clock, offset)
                gap = math.hypot(cx - there[0], cy - there[1])
                if gap >= clear or gap >= distance:
                    self.clock[i], self.offset[i], self._positions[i] = clock, offset, there
                    break
        return self.positions()


@dataclass
class World:
    layout: dict
    seed: int
    rho: float
    tents: list
    walkways: list  # polygons (n, 2)
    patches: list  # (type, x, y, r)
    hills: list  # Hill
    people: list  # Person
    keepouts: list = field(default_factory=list)

    @property
    def extent(self) -> tuple:
        return tuple(self.layout["extent"])

    def place(self, name: str) -> tuple:
        """A named place: triage, discharge, staging, or a module (its inside) / <module>_door."""
        zones = self.layout["zones"]
        if name in zones:
            return tuple(zones[name]["center"])
        for tent in self.tents:
            if name == tent.name:
                return tent.inside
            if name == f"{tent.name}_door":
                return tent.doorstep
        raise KeyError(f"no place named {name!r}")

    # Ground truth ------------------------------------------------------------------------------------
    def ground(self, x, y):
        """(height, dh/dx, dh/dy) of the ground at points (x, y) (arrays): the hills summed."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        h, gx, gy = np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)
        for hill in self.hills:
            dx, dy = x - hill.center[0], y - hill.center[1]
            d = np.hypot(dx, dy)
            near = d < hill.radius
            if not near.any():
                continue
            phase = math.pi * d[near] / hill.radius
            h[near] += hill.height * 0.5 * (1.0 + np.cos(phase))
            dh = -hill.height * 0.5 * math.pi / hill.radius * np.sin(phase)
            with np.errstate(invalid="ignore", divide="ignore"):
                gx[near] += np.where(d[near] > 1e-9, dh * dx[near] / d[near], 0.0)
                gy[near] += np.where(d[near] > 1e-9, dh * dy[near] / d[near], 0.0)
        return h, gx, gy

    def ground_at(self, x: float, y: float) -> tuple[float, float, float]:
        """(height, dh/dx, dh/dy) of the ground at one point, as floats (the same hills as ``ground``)."""
        h = gx = gy = 0.0
        for hill in self.hills:
            a, b, c = hill.height_and_gradient(float(x), float(y))
            h, gx, gy = h + a, gx + b, gy + c
        return h, gx, gy

    def height_grid(self):
        """(heights float32 (rows, cols), x0, y0, resolution): the ground on a 0.1 m grid reaching 12 m
        beyond the site (what the cameras can see), built once."""
        if getattr(self, "_height_grid", None) is None:
            xmin, ymin, xmax, ymax = self.extent
            pad, res = 12.0, 0.1  # cameras see up to 10 m beyond the site's edge
            gx = np.arange(xmin - pad, xmax + pad + res, res)
            gy = np.arange(ymin - pad, ymax + pad + res, res)
            X, Y = np.meshgrid(gx, gy)
            self._height_grid = (self.ground(X, Y)[0].astype(np.float32), float(gx[0]), float(gy[0]), res)
        return self._height_grid

    def highest_ground(self) -> float:
        """The highest point of the camera height grid (m)."""
        if getattr(self, "_highest", None) is None:
            self._highest = float(self.height_grid()[0].max())
        return self._highest

    def height_at(self, x, y) -> np.ndarray:
        """Ground height at points (x, y) from the 0.1 m grid of it, bilinear: fast, for the cameras."""
        x = np.asarray(x, dtype=np.float64)
        y = np.broadcast_to(np.asarray(y, dtype=np.float64), x.shape)
        out = np.empty(x.size)
        _grid_heights(*self.height_grid(), np.ascontiguousarray(x).reshape(-1), np.ascontiguousarray(y).reshape(-1),
                      out)
        return out.reshape(x.shape)

    def surface(self, x, y) -> np.ndarray:
        """The surface kind index (into SURFACE_NAMES) at points (x, y): tent floors over patches over
        walkways over plain ground."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if getattr(self, "_surface_shapes", None) is None:
            polygons = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in self.walkways]
            starts = np.cumsum([0] + [len(p) for p in polygons])
            vertices = np.vstack(polygons) if polygons else np.zeros((0, 2))
            patches = np.array([[px, py, r, SURFACE_NAMES.index(name)] for name, px, py, r in self.patches],
                               dtype=np.float64).reshape(-1, 4)
            tents = np.array([[t.center[0], t.center[1], t.size[0] / 2.0, t.size[1] / 2.0] for t in self.tents],
                             dtype=np.float64).reshape(-1, 4)
            self._surface_shapes = (vertices, starts, patches, tents)
        kind = np.empty(x.size, dtype=np.int8)
        _surface_kinds(x.reshape(-1), y.reshape(-1), *self._surface_shapes, kind)
        return kind.reshape(x.shape)

    def ground_class(self, x, y) -> np.ndarray:
        """ADE20K class id of the ground at points (x, y)."""
        return SURFACE_ADE[self.surface(x, y)]

    def wall_boxes(self) -> list:
        return [box for tent in self.tents for box in tent.walls()]

    def wall_box_array(self) -> np.ndarray:
        """``wall_boxes`` as one (n, 4) array (xmin, xmax, ymin, ymax), built once."""
        if getattr(self, "_wall_box_array", None) is None:
            self._wall_box_array = np.array(self.wall_boxes(), dtype=np.float64).reshape(-1, 4)
        return self._wall_box_array

    def people_at(self, t: float) -> np.ndarray:
        return np.array([p.position(t) for p in self.people]).reshape(-1, 2)

    def true_risk(self, geometry: GridGeometry, cost_table=None) -> np.ndarray:
        """The ground-truth risk map 0..100 on ``geometry``: the true slope's tier and the surface's cost
        combined by Noisy-OR, tent walls and keep-outs 100. One map for every method under evaluation."""
        x, y = geometry.cell_centers()
        _, gx, gy = self.ground(x, y)
        slope = slope_tiers(np.degrees(np.arctan(np.hypot(gx, gy)))) / 100.0
        costs = surface_costs(cost_table)
        terrain = costs[self.surface(x, y)] / 100.0
        risk = noisy_or(np.stack([slope, terrain]).astype(np.float32)) * 100.0
        from lrm_nav.core.layers.static import polygon_mask

        for box in self.wall_boxes():
            inside = (x >= box[0] - 0.15) & (x <= box[1] + 0.15) & (y >= box[2] - 0.15) & (y <= box[3] + 0.15)
            risk[inside] = 100.0
        for polygon in self.keepouts:
            risk[polygon_mask(geometry, polygon)] = 100.0
        return risk.astype(np.float32)

    # What the layer nodes and the fake base read ----------------------------------------------------
    def scenario(self) -> Scenario:
        obstacles = [("polygon", np.array([[b[0], b[2]], [b[1], b[2]], [b[1], b[3]], [b[0], b[3]]]))
                     for b in self.wall_boxes()]
        patches = [Patch(TERRAIN_TYPES["gravel"], polygon=np.asarray(p)) for p in self.walkways]
        patches += [Patch(TERRAIN_TYPES[SURFACES[name][1]], circle=(x, y, r)) for name, x, y, r in self.patches]
        return Scenario(obstacles, patches, list(self.hills))

    def scenario_dict(self) -> dict:
        return {
            "obstacles": [{"polygon": [[b[0], b[2]], [b[1], b[2]], [b[1], b[3]], [b[0], b[3]]]}
                          for b in self.wall_boxes()],
            "terrain": ([{"type": "gravel", "polygon": np.asarray(p).tolist()} for p in self.walkways]
                        + [{"type": SURFACES[n][1], "circle": [x, y, r]} for n, x, y, r in self.patches]),
            "hills": [{"center": list(h.center), "radius": h.radius, "height": h.height} for h in self.hills],
        }

    def write(self, folder, dem_resolution: float = 0.5) -> dict:
        """Write dem.tif, static_map.ply and scenario.yaml into ``folder``; returns their paths."""
        import rasterio
        from rasterio.transform import Affine

        from lrm_nav.io.ply import write_ply_points

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        xmin, ymin, xmax, ymax = self.extent
        pad = 2.0
        cols = int(math.ceil((xmax - xmin + 2 * pad) / dem_resolution))
        rows = int(math.ceil((ymax - ymin + 2 * pad) / dem_resolution))
        east0, north_top = DEM_ORIGIN[0] + xmin - pad, DEM_ORIGIN[1] + ymax + pad
        cx = xmin - pad + (np.arange(cols) + 0.5) * dem_resolution
        cy = ymax + pad - (np.arange(rows) + 0.5) * dem_resolution
        gx, gy = np.meshgrid(cx, cy)
        height = self.ground(gx, gy)[0].astype(np.float32)
        dem = folder / "dem.tif"
        with rasterio.open(dem, "w", driver="GTiff", height=rows, width=cols, count=1, dtype="float32",
                           crs=DEM_CRS, transform=Affine(dem_resolution, 0.0, east0, 0.0, -dem_resolution, north_top),
                           nodata=-9999.0) as ds:
            ds.write(height, 1)
        ply = write_ply_points(folder / "static_map.ply", self.structure_points())
        scenario = folder / "scenario.yaml"
        scenario.write_text(yaml.safe_dump(self.scenario_dict(), sort_keys=False))
        return {"dem": str(dem), "ply": str(ply), "scenario": str(scenario), "dem_origin": list(DEM_ORIGIN)}

    def structure_points(self, spacing: float = 0.1) -> np.ndarray:
        """The tents' walls as a point cloud (an RTAB-Map export of the site, without the ground)."""
        points = []
        heights = np.arange(0.1, TENT_HEIGHT, 0.25)
        for x0, x1, y0, y1 in self.wall_boxes():
            long_x = (x1 - x0) >= (y1 - y0)
            n = max(2, int(math.ceil(max(x1 - x0, y1 - y0) / spacing)) + 1)
            s = np.linspace(0.0, 1.0, n)
            xs = x0 + s * (x1 - x0) if long_x else np.full(n, (x0 + x1) / 2)
            ys = np.full(n, (y0 + y1) / 2) if long_x else y0 + s * (y1 - y0)
            for z in heights:
                points.append(np.stack([xs, ys, np.full(n, z)], axis=1))
        return np.vstack(points)


SURFACE_NAMES = list(SURFACES)
SURFACE_ADE = np.array([ADE[SURFACES[n][0]] for n in SURFACE_NAMES], dtype=np.uint8)


def surface_costs(cost_table=None) -> np.ndarray:
    """Traversability cost 0..100 of each surface kind, from the ADE20K cost table."""
    if cost_table is None:
        from lrm_nav.io.paths import read_config

        classes = read_config("ade20k_costs.yaml")["classes"]
        cost_table = {int(k): v[1] for k, v in classes.items()}
    return np.array([float(cost_table[int(i)] or 0.0) for i in SURFACE_ADE], dtype=np.float32)


@jit
def grid_height(grid, x0, y0, res, x, y):
    """Bilinear height of the ``height_grid`` at one point, clipped to the grid (the cameras' ray marcher
    calls it per sample)."""
    rows, cols = grid.shape
    u = min(max((x - x0) / res, 0.0), cols - 1.001)
    v = min(max((y - y0) / res, 0.0), rows - 1.001)
    c, r = int(u), int(v)
    fu, fv = u - c, v - r
    top = grid[r, c] * (1 - fu) + grid[r, c + 1] * fu
    bottom = grid[r + 1, c] * (1 - fu) + grid[r + 1, c + 1] * fu
    return top * (1 - fv) + bottom * fv


@jit
def _grid_heights(grid, x0, y0, res, x, y, out):
    for i in range(x.shape[0]):
        out[i] = grid_height(grid, x0, y0, res, x[i], y[i])


_GROUND, _WALKWAY, _FLOOR = (SURFACE_NAMES.index(n) for n in ("ground", "walkway", "floor"))


@jit
def _surface_kinds(x, y, vertices, starts, patches, tents, kind):
    for i in range(x.shape[0]):
        px, py = x[i], y[i]
        k = _GROUND
        for p in range(starts.shape[0] - 1):
            inside = False  # even-odd rule over the polygon's edges
            first, last = starts[p], starts[p + 1]
            for e in range(first, last):
                x1, y1 = vertices[e, 0], vertices[e, 1]
                n = e + 1 if e + 1 < last else first
                x2, y2 = vertices[n, 0], vertices[n, 1]
                if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
                    inside = not inside
            if inside:
                k = _WALKWAY
        for p in range(patches.shape[0]):
            dx, dy, r = px - patches[p, 0], py - patches[p, 1], patches[p, 2]
            if dx * dx + dy * dy <= r * r:
                k = int(patches[p, 3])
        for t in range(tents.shape[0]):
            if abs(px - tents[t, 0]) <= tents[t, 2] and abs(py - tents[t, 1]) <= tents[t, 3]:
                k = _FLOOR
        kind[i] = k


def _walkway_polygons(layout) -> list:
    width = float(layout.get("walkway_width", 2.0)) / 2.0
    polygons = []
    for line in layout.get("walkways", []):
        for (x1, y1), (x2, y2) in zip(line[:-1], line[1:]):
            length = math.hypot(x2 - x1, y2 - y1)
            nx, ny = -(y2 - y1) / length * width, (x2 - x1) / length * width
            polygons.append([[x1 + nx, y1 + ny], [x2 + nx, y2 + ny], [x2 - nx, y2 - ny], [x1 - nx, y1 - ny]])
    return polygons


def patch_counts(layout: dict, rho: float) -> tuple[int, int]:
    """(terrain patches, slope patches) at density ``rho``: the paper's table, linear between its rows."""
    table = sorted((float(k), v) for k, v in layout["patch_counts"].items())
    rhos = [r for r, _ in table]
    terrain = np.interp(rho, rhos, [v[0] for _, v in table])
    slope = np.interp(rho, rhos, [v[1] for _, v in table])
    if rho > rhos[-1] or rho < rhos[0]:  # beyond the table: scale with rho
        ref = table[-1] if rho > rhos[-1] else table[0]
        terrain, slope = ref[1][0] * rho / ref[0], ref[1][1] * rho / ref[0]
    return int(round(terrain)), int(round(slope))


def generate_world(seed: int, rho: float = 1.0, layout: dict | None = None) -> World:
    """The world of trial ``seed`` at density ``rho``; the same arguments always give the same world."""
    layout = layout or load_layout()
    rng = np.random.default_rng(seed)
    tents = [Tent(name, tuple(t["center"]), tuple(layout["tent_size"]), t["door"], float(layout["door_width"]))
             for name, t in layout["tents"].items()]
    xmin, ymin, xmax, ymax = layout["extent"]
    n_terrain, n_slope = patch_counts(layout, rho)

    def free_spot(radius):
        # Patches lie outside the tents (and a margin round them, so that doors stay reachable).
        for _ in range(1000):
            x, y = rng.uniform(xmin + radius, xmax - radius), rng.uniform(ymin + radius, ymax - radius)
            if not any(t.contains(x, y, margin=radius + 1.0) for t in tents):
                return x, y
        raise RuntimeError("no room for a patch")

    patches = []
    for _ in range(n_terrain):
        r = rng.uniform(*layout["terrain_patch_radius"])
        x, y = free_spot(r)
        patches.append((PATCH_TYPES[int(rng.integers(len(PATCH_TYPES)))], float(x), float(y), float(r)))
    hills = []
    for _ in range(n_slope):
        r = rng.uniform(*layout["slope_patch_radius"])
        x, y = free_spot(r)
        steepest = math.radians(rng.uniform(*layout["slope_patch_max_deg"]))
        height = math.tan(steepest) * 2.0 * r / math.pi * (1.0 if rng.random() < 0.5 else -1.0)
        hills.append(Hill((float(x), float(y)), float(r), float(height)))
    stops = [t.doorstep for t in tents]
    staging = tuple(layout["zones"]["staging"]["center"])
    people = []
    for _ in range(int(layout.get("people", 4))):
        route = []
        for _ in range(3):
            route += [stops[int(rng.integers(len(stops)))], staging]
        waypoints = np.array(route, dtype=np.float64)
        people.append(Person(waypoints, float(rng.uniform(*layout["people_speed"])), float(rng.uniform(0, 50))))
    keepouts = [np.asarray(k, dtype=np.float64).tolist() for k in layout.get("keepout", [])]
    return World(layout, seed, rho, tents, _walkway_polygons(layout), patches, hills, people, keepouts)
