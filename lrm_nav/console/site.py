"""The site as the console shows it and routes through it: the named places a nurse picks from, the tents,
walkways and keep-outs of the map, and the goals a transport is driven through (a tent is entered and left
by its door). From the site's layout file (config/field_hospital.yaml); no ROS here."""

from __future__ import annotations

import math
from dataclasses import dataclass

from lrm_nav.sim.layout import place_of, tents_of, walkway_polygons


@dataclass(frozen=True)
class Place:
    name: str
    x: float
    y: float
    kind: str  # "zone" or "module"
    label: str


class Site:
    """The places and the map of a field hospital layout (the parsed YAML)."""

    def __init__(self, layout: dict):
        self.layout = layout
        self.tents = tents_of(layout)
        self._tent = {t.name: t for t in self.tents}
        self.places: dict[str, Place] = {}
        for name in layout["zones"]:
            self.places[name] = Place(name, *map(float, place_of(layout, self.tents, name)), "zone",
                                      name.replace("_", " ").capitalize())
        for tent in self.tents:
            self.places[tent.name] = Place(tent.name, *map(float, tent.inside), "module",
                                           tent.name.replace("_", " ").title())

    def point(self, name: str) -> tuple:
        """Where a goal name (a place or ``<module>_door``) lies (x, y)."""
        return tuple(map(float, place_of(self.layout, self.tents, name)))

    def tent_at(self, x: float, y: float):
        """The tent the point is in (within its walls), or None."""
        for tent in self.tents:
            if bool(tent.contains(x, y)):
                return tent
        return None

    def goals_to(self, place: str) -> list:
        """The goals that reach ``place`` from outside: a module through its doorstep."""
        return [f"{place}_door", place] if place in self._tent else [place]

    def goals_out_of(self, x: float, y: float) -> list:
        """The goals that take the chair out of the tent it is in (its doorstep), or none."""
        tent = self.tent_at(x, y)
        return [f"{tent.name}_door"] if tent is not None else []

    def leg(self, here: tuple | None, place: str, arrived: float = 1.0) -> list:
        """The goals from ``here`` (x, y; None: unknown) to ``place``: out of a tent, then in; none when the
        chair is already within ``arrived`` m of it."""
        px, py = self.point(place)
        if here is not None and math.hypot(here[0] - px, here[1] - py) <= arrived:
            return []
        out = self.goals_out_of(*here) if here is not None else []
        into = self.goals_to(place)
        if out and out[0] == into[0]:  # leaving by the door it goes back in by
            out = []
        return out + into

    def length(self, here: tuple | None, goals: list) -> float:
        """The straight-line length through ``goals`` from ``here`` (m): the route's length, near enough."""
        points = ([tuple(here)] if here is not None else []) + [self.point(g) for g in goals]
        return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(points[:-1], points[1:]))

    def map_json(self) -> dict:
        """What the page draws: the extent, tent walls, walkways, keep-outs, zones and the places."""
        zones = {name: {"center": list(map(float, z["center"])), "size": list(map(float, z["size"]))}
                 for name, z in self.layout["zones"].items()}
        return {
            "extent": list(map(float, self.layout["extent"])),
            "tents": [{"name": t.name, "walls": [list(map(float, w)) for w in t.walls()],
                       "door": self.point(f"{t.name}_door")} for t in self.tents],
            "walkways": walkway_polygons(self.layout),
            "keepout": [[list(map(float, p)) for p in poly] for poly in self.layout.get("keepout", [])],
            "zones": zones,
            "places": [place_json(p) for p in self.places.values()],
        }


def place_json(place: Place) -> dict:
    return {"name": place.name, "label": place.label, "kind": place.kind, "x": place.x, "y": place.y}
