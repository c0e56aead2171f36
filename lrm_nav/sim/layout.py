"""The field hospital's fixed layout (``config/field_hospital.yaml``): tents and their doors, walkways,
zones, the surfaces and what the cameras and the chair make of each, and the patch counts by density."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# ADE20K ids of what the cameras see (the 150 SceneParse classes of config/ade20k_costs.yaml).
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
SURFACE_NAMES = list(SURFACES)
SURFACE_ADE = np.array([ADE[SURFACES[n][0]] for n in SURFACE_NAMES], dtype=np.uint8)
PATCH_TYPES = ("gravel", "mud", "grass", "rock")
# A tent's wall: canvas on its frame. Thin, as the prior map has it (one surface per wall, as RTAB-Map
# exports a canvas wall): a 0.15 m slab left the live depth 7.5 cm off the map's surface, and a
# registration free to match either face of it.
WALL_THICKNESS = 0.05
TENT_HEIGHT = 2.5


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


def walkway_polygons(layout) -> list:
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


def tents_of(layout: dict) -> list:
    """The site's tents, as ``layout`` (config/field_hospital.yaml, parsed) places them."""
    return [Tent(name, tuple(t["center"]), tuple(layout["tent_size"]), t["door"], float(layout["door_width"]))
            for name, t in layout["tents"].items()]


def place_of(layout: dict, tents: list, name: str) -> tuple:
    """A named place: triage, discharge, staging (a zone's centre), or a module (its inside) / <module>_door."""
    zones = layout["zones"]
    if name in zones:
        return tuple(zones[name]["center"])
    for tent in tents:
        if name == tent.name:
            return tent.inside
        if name == f"{tent.name}_door":
            return tent.doorstep
    raise KeyError(f"no place named {name!r}")
