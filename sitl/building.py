"""Floor plans as data: corridors, rooms, halls, walls and the regions (buildings) they are in.

All coordinates are in one world frame, metres, x east, y north, angles counter-clockwise.
A plan is loaded from TOML by `hde_link.sitl.building_load.load_building`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hde_link.sitl.geometry import (
    Point,
    distance_to_polygon_edge,
    distance_to_polyline,
    point_in_polygon,
    rotate,
)


@dataclass(frozen=True)
class Corridor:
    """A walkable strip: centre line `points_m` and full width `width_m`."""

    name: str
    width_m: float
    points_m: tuple[Point, ...]
    kind: str = "corridor"  # corridor | walkway | door (the short link to a room or hall)


@dataclass(frozen=True)
class Room:
    """A room entered through one door; furniture polygons are obstacles inside it."""

    name: str
    polygon_m: tuple[Point, ...]
    door_m: Point
    furniture_m: tuple[tuple[Point, ...], ...] = ()


@dataclass(frozen=True)
class Hall:
    """An open space crossed in straight lines between its doors (at whatever angle)."""

    name: str
    polygon_m: tuple[Point, ...]
    doors_m: tuple[Point, ...]


@dataclass(frozen=True)
class Wall:
    """A wall as a polyline; nothing may walk through it."""

    name: str
    points_m: tuple[Point, ...]


@dataclass(frozen=True)
class Region:
    """One building of a plan: its footprint and its ground-truth dominant directions.

    grid_spacing_deg: angle between dominant directions (90 or 45), deg; 0 = no grid.
    grid_offset_deg: direction of one dominant direction in the world frame, deg.
    """

    name: str
    footprint_m: tuple[Point, ...]
    grid_spacing_deg: float
    grid_offset_deg: float

    @property
    def has_grid(self) -> bool:
        return self.grid_spacing_deg > 0

    def dominant_directions_rad(self) -> list[float]:
        """The dominant directions in [0, 2 pi), rad; empty when the region has no grid."""
        if not self.has_grid:
            return []
        n = round(360.0 / self.grid_spacing_deg)
        return sorted(math.radians((self.grid_offset_deg + k * self.grid_spacing_deg) % 360.0)
                      for k in range(n))


@dataclass
class Building:
    """A loaded floor plan (one building, or a campus of several)."""

    name: str
    source: str
    corridors: list[Corridor] = field(default_factory=list)
    rooms: list[Room] = field(default_factory=list)
    halls: list[Hall] = field(default_factory=list)
    walls: list[Wall] = field(default_factory=list)
    regions: list[Region] = field(default_factory=list)

    def region_at(self, p: Point) -> Region | None:
        """The region whose footprint holds p (None: outdoors, e.g. on a walkway)."""
        for r in self.regions:
            if point_in_polygon(p, r.footprint_m):
                return r
        return None

    def element_at(self, p: Point, margin_m: float = 0.05) -> str | None:
        """Name of a walkable element holding p (corridor, room or hall), or None."""
        for c in self.corridors:
            if distance_to_polyline(p, c.points_m) <= c.width_m / 2 + margin_m:
                return c.name
        for poly_name, poly in [(r.name, r.polygon_m) for r in self.rooms] + [
                (h.name, h.polygon_m) for h in self.halls]:
            if point_in_polygon(p, poly) or distance_to_polygon_edge(p, poly) <= margin_m:
                return poly_name
        return None

    def corridor(self, name: str) -> Corridor:
        for c in self.corridors:
            if c.name == name:
                return c
        raise KeyError(f"{self.source}: no corridor named {name!r}")

    def room(self, name: str) -> Room:
        for r in self.rooms:
            if r.name == name:
                return r
        raise KeyError(f"{self.source}: no room named {name!r}")

    def dominant_directions_deg(self) -> dict[str, list[float]]:
        """Ground truth per region: {region name: dominant directions in deg}."""
        return {r.name: [round(math.degrees(a), 6) for a in r.dominant_directions_rad()]
                for r in self.regions}


def transformed(b: Building, origin_m: Point, rotation_deg: float, prefix: str) -> Building:
    """A copy of `b` turned by `rotation_deg` about the origin, then moved to `origin_m`;
    element names get `prefix` (a one-region part's region is named after the part)."""
    a = math.radians(rotation_deg)

    def tp(pts: tuple[Point, ...]) -> tuple[Point, ...]:
        return tuple(rotate(p, a, origin_m) for p in pts)

    out = Building(b.name, b.source)
    out.corridors = [Corridor(prefix + c.name, c.width_m, tp(c.points_m), c.kind)
                     for c in b.corridors]
    out.rooms = [Room(prefix + r.name, tp(r.polygon_m), rotate(r.door_m, a, origin_m),
                      tuple(tp(f) for f in r.furniture_m)) for r in b.rooms]
    out.halls = [Hall(prefix + h.name, tp(h.polygon_m), tp(h.doors_m)) for h in b.halls]
    out.walls = [Wall(prefix + w.name, tp(w.points_m)) for w in b.walls]
    def rname(r: Region) -> str:
        return (prefix[:-1] if len(b.regions) == 1 else prefix + r.name) if prefix else r.name

    out.regions = [Region(rname(r), tp(r.footprint_m),
                          r.grid_spacing_deg, (r.grid_offset_deg + rotation_deg) % 360.0)
                   for r in b.regions]
    return out


def merge(into: Building, part: Building) -> None:
    """Add the elements and regions of `part` to `into`."""
    into.corridors += part.corridors
    into.rooms += part.rooms
    into.halls += part.halls
    into.walls += part.walls
    into.regions += part.regions
