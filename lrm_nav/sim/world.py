"""The simulated expeditionary field hospital: the fixed layout and, per trial, terrain patches, slope
patches and people drawn from a seed and a density rho. Same seed, same world.

The world knows its ground truth (surface class and elevation at any point) for the simulated cameras,
the fake base and the evaluation (``sim.truth``); the layers never see it. What a real deployment would
have on disk (a DEM, a PLY prior map, the fake base's scenario) is written from it by ``world_files``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lrm_nav.core.compiled import jit
from lrm_nav.core.geometry import bilinear_at, inside_polygon, points_in_polygon
from lrm_nav.sim.crowd import Person
from lrm_nav.sim.layout import (PATCH_TYPES, SURFACE_ADE, SURFACE_NAMES, SURFACES, TENT_HEIGHT, WALL_THICKNESS,
                                patch_counts, place_of, tents_of, walkway_polygons)
from lrm_nav.sim.scenario import TERRAIN_TYPES, Drop, Hill, Patch, Scenario, ground_at_point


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
    fence: list = field(default_factory=list)  # the perimeter fence's boxes (xmin, xmax, ymin, ymax)
    drops: list = field(default_factory=list)  # Drop: drainage ditches beside the walkways

    @property
    def extent(self) -> tuple:
        return tuple(self.layout["extent"])

    def place(self, name: str) -> tuple:
        """A named place: triage, discharge, staging, or a module (its inside) / <module>_door."""
        return place_of(self.layout, self.tents, name)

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
        for drop in self.drops:  # sheer-sided: the height steps down, no slope to tilt a chair by
            h[drop.contains(x, y)] -= drop.depth
        return h, gx, gy

    def ground_at(self, x: float, y: float) -> tuple[float, float, float]:
        """(height, dh/dx, dh/dy) of the ground at one point, as floats (the same hills as ``ground``)."""
        return ground_at_point(self.hills, self.drops, x, y)

    def height_grid(self):
        """(heights float32 (rows, cols), x0, y0, resolution): the ground on a 0.1 m grid reaching 12 m
        beyond the site (what the cameras can see), built once; without the drop-offs, whose edges a 0.1 m
        grid would round off (the cameras cast them as boxes, ``drop_array``)."""
        if getattr(self, "_height_grid", None) is None:
            xmin, ymin, xmax, ymax = self.extent
            pad, res = 12.0, 0.1  # cameras see up to 10 m beyond the site's edge
            gx = np.arange(xmin - pad, xmax + pad + res, res)
            gy = np.arange(ymin - pad, ymax + pad + res, res)
            X, Y = np.meshgrid(gx, gy)
            heights = self.ground(X, Y)[0]
            for drop in self.drops:  # the cameras cast the drop-offs' sheer sides themselves (drop_array)
                heights[drop.contains(X, Y)] += drop.depth
            self._height_grid = (heights.astype(np.float32), float(gx[0]), float(gy[0]), res)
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
        """Every standing structure as axis-aligned boxes: the tents' walls, then the perimeter fence."""
        return [box for tent in self.tents for box in tent.walls()] + list(self.fence)

    def drop_array(self) -> np.ndarray:
        """The drop-offs as one (n, 5) array (xmin, xmax, ymin, ymax, depth)."""
        return np.array([(*d.box, d.depth) for d in self.drops], dtype=np.float64).reshape(-1, 5)

    def wall_box_array(self) -> np.ndarray:
        """``wall_boxes`` as one (n, 4) array (xmin, xmax, ymin, ymax), built once."""
        if getattr(self, "_wall_box_array", None) is None:
            self._wall_box_array = np.array(self.wall_boxes(), dtype=np.float64).reshape(-1, 4)
        return self._wall_box_array

    def people_at(self, t: float) -> np.ndarray:
        return np.array([p.position(t) for p in self.people]).reshape(-1, 2)

    # What the layer nodes and the fake base read ----------------------------------------------------
    def scenario(self) -> Scenario:
        obstacles = [("polygon", np.array([[b[0], b[2]], [b[1], b[2]], [b[1], b[3]], [b[0], b[3]]]))
                     for b in self.wall_boxes()]
        patches = [Patch(TERRAIN_TYPES["gravel"], polygon=np.asarray(p)) for p in self.walkways]
        patches += [Patch(TERRAIN_TYPES[SURFACES[name][1]], circle=(x, y, r)) for name, x, y, r in self.patches]
        return Scenario(obstacles, patches, list(self.hills), drops=list(self.drops))

    def scenario_dict(self) -> dict:
        return {
            "obstacles": [{"polygon": [[b[0], b[2]], [b[1], b[2]], [b[1], b[3]], [b[0], b[3]]]}
                          for b in self.wall_boxes()],
            "terrain": ([{"type": "gravel", "polygon": np.asarray(p).tolist()} for p in self.walkways]
                        + [{"type": SURFACES[n][1], "circle": [x, y, r]} for n, x, y, r in self.patches]),
            "hills": [{"center": list(h.center), "radius": h.radius, "height": h.height} for h in self.hills],
            "drops": [{"box": list(d.box), "depth": d.depth} for d in self.drops],
        }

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


@jit
def grid_height(grid, x0, y0, res, x, y):
    """Bilinear height of the ``height_grid`` at one point, clipped to the grid (the cameras' ray marcher
    calls it per sample)."""
    rows, cols = grid.shape
    return bilinear_at(grid, min(max((x - x0) / res, 0.0), cols - 1.0), min(max((y - y0) / res, 0.0), rows - 1.0))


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
            if inside_polygon(vertices, starts[p], starts[p + 1], px, py):
                k = _WALKWAY
        for p in range(patches.shape[0]):
            dx, dy, r = px - patches[p, 0], py - patches[p, 1], patches[p, 2]
            if dx * dx + dy * dy <= r * r:
                k = int(patches[p, 3])
        for t in range(tents.shape[0]):
            if abs(px - tents[t, 0]) <= tents[t, 2] and abs(py - tents[t, 1]) <= tents[t, 3]:
                k = _FLOOR
        kind[i] = k


def generate_world(seed: int, rho: float, layout: dict) -> World:
    """The world of trial ``seed`` at density ``rho`` on ``layout`` (config/field_hospital.yaml, parsed); the
    same arguments always give the same world."""
    rng = np.random.default_rng(seed)
    tents = tents_of(layout)
    xmin, ymin, xmax, ymax = layout["extent"]
    n_terrain, n_slope = patch_counts(layout, rho)

    # Where patients wait and are handed over (triage, staging, discharge): a field hospital levels them.
    zones = [(*z["center"], z["size"][0] / 2.0, z["size"][1] / 2.0) for z in layout.get("zones", {}).values()]

    def free_spot(radius, level=False):
        # Patches lie outside the tents (and a margin round them, so that doors stay reachable); a hill lies
        # off the zones too (seed 1 at rho 2.0 drew a 9.7 degree slope under triage, where every mission
        # starts: beyond the chair's 8 degrees, so it could never set off).
        for _ in range(1000):
            x, y = rng.uniform(xmin + radius, xmax - radius), rng.uniform(ymin + radius, ymax - radius)
            if any(t.contains(x, y, margin=radius + 1.0) for t in tents):
                continue
            if level and any(math.hypot(max(abs(x - cx) - hx, 0.0), max(abs(y - cy) - hy, 0.0)) < radius
                             for cx, cy, hx, hy in zones):  # a hill levels out at its rim
                continue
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
        x, y = free_spot(r, level=True)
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
    # People the layout places by name (a test's person crossing the chair's path): after the drawn ones,
    # so adding them changes nobody else.
    for walker in layout.get("walkers", []):
        people.append(Person(np.asarray(walker["waypoints"], dtype=np.float64), float(walker["speed"]),
                             float(walker.get("phase", 0.0)), walker.get("kind")))
    keepouts = [np.asarray(k, dtype=np.float64).tolist() for k in layout.get("keepout", [])]
    walkways = walkway_polygons(layout)
    # Last, so that the draws before them (and the worlds of earlier studies) are unchanged by them.
    drops = draw_ditches(rng, layout, rho, tents, walkways, zones)
    return World(layout, seed, rho, tents, walkways, patches, hills, people, keepouts, perimeter_fence(layout), drops)


def draw_ditches(rng, layout: dict, rho: float, tents: list, walkways: list, zones: list) -> list:
    """Drainage ditches beside the walkways (``ditches`` in the layout; absent: none): round(per_rho * rho)
    of them, each along a straight walkway, ``gap`` m off its edge, clear of the other walkways, the tents
    (and their doors) by a metre, the zones and each other, so that every door and zone stays reachable."""
    spec = layout.get("ditches")
    if not spec:
        return []
    lines = [(a, b) for line in layout.get("walkways", []) for a, b in zip(line[:-1], line[1:])]
    half = float(layout.get("walkway_width", 2.0)) / 2.0
    xmin, ymin, xmax, ymax = layout["extent"]
    inset = float(layout.get("perimeter_fence") or 0.0) + 1.0
    polygons = [np.asarray(p, dtype=np.float64) for p in walkways]
    drops: list = []
    for _ in range(int(round(float(spec["per_rho"]) * rho))):
        for _ in range(200):
            (x1, y1), (x2, y2) = lines[int(rng.integers(len(lines)))]
            length, width = rng.uniform(*spec["length"]), rng.uniform(*spec["width"])
            depth, gap = rng.uniform(*spec["depth"]), rng.uniform(*spec["gap"])
            side = 1.0 if rng.random() < 0.5 else -1.0
            along = rng.uniform(0.0, 1.0)
            if abs(y2 - y1) < 1e-9:  # an east-west walkway: the ditch north or south of it
                cx = x1 + along * (x2 - x1)
                near = y1 + side * (half + gap)
                box = (cx - length / 2, cx + length / 2, *sorted((near, near + side * width)))
            elif abs(x2 - x1) < 1e-9:
                cy = y1 + along * (y2 - y1)
                near = x1 + side * (half + gap)
                box = (*sorted((near, near + side * width)), cy - length / 2, cy + length / 2)
            else:
                continue  # only straight walkways have ditches
            if _ditch_fits(box, min(gap, 0.2), tents, polygons, zones, drops, (xmin + inset, ymin + inset,
                                                                                xmax - inset, ymax - inset)):
                drops.append(Drop(tuple(float(v) for v in box), float(depth)))
                break
    return drops


def _ditch_fits(box, gap, tents, walkways, zones, drops, inner) -> bool:
    x0, x1, y0, y1 = box
    if x0 < inner[0] or x1 > inner[2] or y0 < inner[1] or y1 > inner[3]:
        return False
    # The box grown by a margin, sampled every 0.1 m: no walkway, tent (1 m round it), zone or ditch there.
    margin = 0.5
    xs = np.arange(x0 - margin, x1 + margin + 1e-9, 0.1)
    ys = np.arange(y0 - margin, y1 + margin + 1e-9, 0.1)
    X, Y = (a.ravel() for a in np.meshgrid(xs, ys))
    grown = Drop((x0 - gap, x1 + gap, y0 - gap, y1 + gap), 1.0)
    close = grown.contains(X, Y)  # within the gap the walkway itself keeps from the ditch
    if any(points_in_polygon(p, X[close], Y[close]).any() for p in walkways):
        return False
    if any(np.asarray(t.contains(X, Y, margin=1.0)).any() for t in tents):
        return False
    for cx, cy, hx, hy in zones:
        if ((np.abs(X - cx) <= hx) & (np.abs(Y - cy) <= hy)).any():
            return False
    return not any(Drop((d.box[0] - 1.0, d.box[1] + 1.0, d.box[2] - 1.0, d.box[3] + 1.0), 1.0).contains(X, Y).any()
                   for d in drops)


def perimeter_fence(layout: dict) -> list:
    """The site's perimeter fence (``perimeter_fence``: its inset from the extent, m; absent: none) as four
    wall boxes: an outbreak unit's fence, screened, that the cameras see and the prior map holds."""
    inset = layout.get("perimeter_fence")
    if inset is None:
        return []
    xmin, ymin, xmax, ymax = layout["extent"]
    x0, y0, x1, y1, t = xmin + inset, ymin + inset, xmax - inset, ymax - inset, WALL_THICKNESS
    return [(x0, x1, y0, y0 + t), (x0, x1, y1 - t, y1), (x0, x0 + t, y0, y1), (x1 - t, x1, y0, y1)]
