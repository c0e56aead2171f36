"""The world file the fake base drives in: static obstacles, terrain patches, and ground elevation.

YAML, all in ``world_frame`` metres::

    obstacles:                 # solid: the chair collides with them (contact events are counted)
      - {polygon: [[x, y], ...]}
      - {circle: [x, y, r]}
    terrain_types:             # optional overrides of TERRAIN_TYPES below
      mud: {rolling_resistance: 0.15, friction: 0.35, slip: 0.25}
    terrain:                   # patches of a type; later patches lie on top of earlier ones
      - {type: gravel, polygon: [[x, y], ...]}
      - {type: mud, circle: [x, y, r]}
    hills:                     # cosine bumps of ground: raised (height > 0) or sunken (< 0)
      - {center: [x, y], radius: r, height: h}
    drops:                     # drop-offs: the ground inside the box lies depth m lower, sheer-sided
      - {box: [xmin, xmax, ymin, ymax], depth: d}

Anywhere else the ground is ``default_terrain`` (hard packed ground) and flat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from lrm_nav.core.geometry import points_in_polygon


@dataclass(frozen=True)
class Terrain:
    """How a surface treats the chair: rolling resistance coefficient C_rr, friction mu, wheel slip (0..1)."""

    rolling_resistance: float
    friction: float
    slip: float


# Typical values for a 250 kg powered wheelchair on these surfaces (Wong, Theory of Ground Vehicles).
TERRAIN_TYPES = {
    "hard": Terrain(0.015, 0.8, 0.0),
    "gravel": Terrain(0.04, 0.6, 0.05),
    "grass": Terrain(0.06, 0.5, 0.08),
    "mud": Terrain(0.15, 0.35, 0.25),
    "rock": Terrain(0.08, 0.55, 0.15),
}


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the text says why."""


@dataclass
class Patch:
    terrain: Terrain
    polygon: np.ndarray | None = None
    circle: tuple | None = None

    def contains(self, x, y) -> np.ndarray:
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        if self.circle is not None:
            cx, cy, r = self.circle
            return (x - cx) ** 2 + (y - cy) ** 2 <= r * r
        return points_in_polygon(self.polygon, x, y)


@dataclass
class Hill:
    center: tuple
    radius: float
    height: float

    def height_and_gradient(self, x: float, y: float):
        dx, dy = x - self.center[0], y - self.center[1]
        d = math.hypot(dx, dy)
        if d >= self.radius:
            return 0.0, 0.0, 0.0
        # h(d) = height * (1 + cos(pi d / R)) / 2: steepest at d = R / 2, slope = height * pi / (2 R).
        h = self.height * 0.5 * (1.0 + math.cos(math.pi * d / self.radius))
        dh = -self.height * 0.5 * math.pi / self.radius * math.sin(math.pi * d / self.radius)
        return (h, dh * dx / d, dh * dy / d) if d > 1e-9 else (h, 0.0, 0.0)


@dataclass
class Drop:
    """A drop-off: the ground inside the box (xmin, xmax, ymin, ymax) lies ``depth`` m lower, with sheer
    sides (a drainage ditch; a kerb is one whose far side is off the site)."""

    box: tuple
    depth: float

    def contains(self, x, y):
        x0, x1, y0, y1 = self.box
        return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)


@dataclass
class Scenario:
    obstacles: list = field(default_factory=list)  # ("polygon", (n, 2) array) or ("circle", (x, y, r))
    patches: list = field(default_factory=list)
    hills: list = field(default_factory=list)
    default_terrain: Terrain = TERRAIN_TYPES["hard"]
    drops: list = field(default_factory=list)  # Drop

    def drop_at(self, x: float, y: float) -> bool:
        """Whether (x, y) lies over a drop-off (a wheel there has gone over its edge)."""
        return any(bool(d.contains(x, y)) for d in self.drops)

    def terrain_at(self, x: float, y: float) -> Terrain:
        """The terrain under (x, y): looked up in a 0.1 m raster of the patches, built on first use."""
        if getattr(self, "_raster", None) is None:
            self._raster = self._rasterise(0.1)
        index, x0, y0, res = self._raster
        col, row = int((x - x0) // res), int((y - y0) // res)
        if 0 <= row < index.shape[0] and 0 <= col < index.shape[1]:
            k = index[row, col]
            return self.patches[k - 1].terrain if k else self.default_terrain
        return self.default_terrain

    def _rasterise(self, res: float):
        boxes = []
        for patch in self.patches:
            if patch.circle is not None:
                cx, cy, r = patch.circle
                boxes.append((cx - r, cy - r, cx + r, cy + r))
            else:
                boxes.append((*patch.polygon.min(axis=0), *patch.polygon.max(axis=0)))
        if not boxes:
            return np.zeros((0, 0), np.int16), 0.0, 0.0, res
        x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
        x1, y1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
        xs = x0 + (np.arange(int(math.ceil((x1 - x0) / res)) + 1) + 0.5) * res
        ys = y0 + (np.arange(int(math.ceil((y1 - y0) / res)) + 1) + 0.5) * res
        X, Y = np.meshgrid(xs, ys)
        index = np.zeros(X.shape, np.int16)
        for k, patch in enumerate(self.patches, start=1):  # later patches lie on top
            index[patch.contains(X, Y)] = k
        return index, x0, y0, res

    def ground(self, x: float, y: float):
        """(height m, dh/dx, dh/dy) of the ground at (x, y): the hills summed, less the drop-offs' depth."""
        return ground_at_point(self.hills, self.drops, x, y)


def ground_at_point(hills, drops, x: float, y: float) -> tuple[float, float, float]:
    """(height m, dh/dx, dh/dy) at one point, as floats: ``hills`` summed, less the depth of each of
    ``drops`` it lies in (sheer-sided: a step down, no slope to tilt a chair by)."""
    x, y = float(x), float(y)
    h = gx = gy = 0.0
    for hill in hills:
        a, b, c = hill.height_and_gradient(x, y)
        h, gx, gy = h + a, gx + b, gy + c
    for drop in drops:
        if drop.contains(x, y):
            h -= drop.depth
    return h, gx, gy


def _shape(entry: dict, where: str):
    if "polygon" in entry:
        polygon = np.asarray(entry["polygon"], dtype=np.float64)
        if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
            raise ScenarioError(f"{where}: a polygon needs at least 3 [x, y] points")
        return "polygon", polygon
    if "circle" in entry:
        circle = tuple(float(v) for v in entry["circle"])
        if len(circle) != 3 or circle[2] <= 0:
            raise ScenarioError(f"{where}: a circle is [x, y, r] with r > 0")
        return "circle", circle
    raise ScenarioError(f"{where}: give a polygon or a circle")


def parse_scenario(data: dict) -> Scenario:
    """A Scenario from the YAML mapping described above."""
    if data is None:
        return Scenario()
    if not isinstance(data, dict):
        raise ScenarioError("a scenario is a mapping with obstacles, terrain and hills")
    types = dict(TERRAIN_TYPES)
    for name, values in (data.get("terrain_types") or {}).items():
        try:
            types[name] = Terrain(float(values["rolling_resistance"]), float(values["friction"]),
                                  float(values.get("slip", 0.0)))
        except (KeyError, TypeError, ValueError):
            raise ScenarioError(f"terrain type {name}: needs rolling_resistance, friction and slip") from None
    obstacles = [_shape(o, f"obstacle {i}") for i, o in enumerate(data.get("obstacles") or [])]
    patches = []
    for i, entry in enumerate(data.get("terrain") or []):
        name = entry.get("type")
        if name not in types:
            raise ScenarioError(f"terrain patch {i}: unknown type {name!r}; types are {', '.join(types)}")
        kind, shape = _shape(entry, f"terrain patch {i}")
        patches.append(Patch(types[name], polygon=shape if kind == "polygon" else None,
                             circle=shape if kind == "circle" else None))
    hills = []
    for i, entry in enumerate(data.get("hills") or []):
        try:
            hills.append(Hill(tuple(float(v) for v in entry["center"]), float(entry["radius"]),
                              float(entry["height"])))
        except (KeyError, TypeError, ValueError):
            raise ScenarioError(f"hill {i}: needs center [x, y], radius and height") from None
    drops = []
    for i, entry in enumerate(data.get("drops") or []):
        try:
            box, depth = tuple(float(v) for v in entry["box"]), float(entry["depth"])
        except (KeyError, TypeError, ValueError):
            raise ScenarioError(f"drop {i}: needs box [xmin, xmax, ymin, ymax] and depth") from None
        if len(box) != 4 or not (box[0] < box[1] and box[2] < box[3]) or not 0.0 < depth < 10.0:
            raise ScenarioError(f"drop {i}: box must be [xmin, xmax, ymin, ymax] with min < max, depth in (0, 10) m")
        drops.append(Drop(box, depth))
    default = types.get(data.get("default_terrain", "hard"))
    if default is None:
        raise ScenarioError(f"default_terrain {data.get('default_terrain')!r} is not a terrain type")
    return Scenario(obstacles, patches, hills, default, drops)


def load_scenario(path) -> Scenario:
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    try:
        return parse_scenario(yaml.safe_load(path.read_text()))
    except yaml.YAMLError as err:
        raise ScenarioError(f"scenario {path} is not valid YAML: {err}") from None
