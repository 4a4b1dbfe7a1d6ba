"""Load and check floor plans: `load_building(name_or_path)` -> `Building`.

Three layers as in cantools: `load_building` (name or path) -> `load_building_file` (path) ->
`building_from_dict` (parsed TOML). Every table is checked for unknown keys and bad values,
and the geometry for impossible paths; errors are `ValueError`s naming the file and element.
"""

from __future__ import annotations

import math
import tomllib
from functools import lru_cache
from pathlib import Path
from typing import Any

from hde_link.sitl.building import Building, Corridor, Hall, Region, Room, Wall, merge, transformed
from hde_link.sitl.geometry import (
    Point,
    alongside,
    arc_points,
    distance_to_polygon_edge,
    intersection_params,
    point_in_polygon,
    polygon_area_m2,
    polygons_overlap_at,
    project,
    segment_enters_polygon,
    segments_cross,
)

from hde_link.core.types import real_number
from hde_link.io.text import is_file, read_text

BUILDINGS_DIR = Path(__file__).parent / "buildings"
#: Largest |x|, |y| of a plan, m: a campus fits in 10 km (a longer corridor would be walked
#: stride by stride, and coordinates of 1e300 overflow the lengths)
MAX_COORD_M = 1e4
#: Doors closer than this are one door given twice (each adds a link to the walking graph)
DOOR_APART_M = 0.01
#: Widest corridor, room or hall side of a plan, m; largest angle, deg (ten turns)
MAX_WIDTH_M, MAX_ANGLE_DEG = 1000.0, 3600.0
#: A room's or hall's door farther than this from its outline is not in its walls, m (a
#: round hall's outline is a polygon: its doors stand up to 0.2 m off it)
DOOR_ON_WALL_M = 0.5
#: Rooms and halls may overlap by this much, m: neighbours share a wall's line, and one drawn
#: to the far face of a wall (0.1 m thick) or rounded to the decimetre reaches this far over
OVERLAP_M = 0.1
#: A wall nearer a corridor's centre line than this part of its width, along more than
#: WALL_ALONG_CENTRE_M of it, stands in the movers' way: robots drive the centre line and
#: walkers wander about it (0.11 m 1-sigma, `wander_m` in walker_footfall), while a wall at
#: the corridor's side is 0.5 of its width off (0.25: halfway, sides drawn a little in are
#: fine). Shorter stretches are wall ends and corners at junctions.
WALL_OFF_CENTRE_OF_WIDTH, WALL_ALONG_CENTRE_M = 0.25, 0.5

_TOP = {"name", "description", "grid_spacing_deg", "grid_offset_deg", "footprint_m",
        "transform", "corridor", "walkway", "room", "room_row", "hall", "wall", "part"}
_KEYS = {
    "transform": {"origin_m", "rotation_deg"},
    "corridor": {"name", "width_m", "points_m", "arc"},
    "arc": {"center_m", "radius_m", "start_deg", "end_deg", "segments"},
    "room": {"name", "polygon_m", "door_m", "furniture_m"},
    "room_row": {"name", "x0_m", "y_m", "count", "width_m", "depth_m", "side"},
    "hall": {"name", "polygon_m", "doors_m"},
    "wall": {"name", "points_m"},
    "part": {"name", "building", "origin_m", "rotation_deg"},
}
#: A door farther than this from a corridor's edge is an error, m.
DOOR_REACH_M = 1.5
#: Most rooms in a room_row, and most segments of an arc.
MAX_COUNT = 1000
#: Most rooms and halls in a plan (the largest shipped plan, `uni`, has 96 rooms).
MAX_PLACES = 1000


def _finite(v: Any) -> bool:
    """Whether `v` is a finite real number (an int too large for a float is not)."""
    try:
        return math.isfinite(real_number("", v))
    except ValueError:
        return False


class _Ctx:
    """Where we are, for error messages; `chain`: the files being read, to refuse a part
    that includes itself."""

    def __init__(self, source: str, parents: tuple[Path, ...] = ()) -> None:
        self.source = source
        self.chain = (*parents, Path(source).resolve())

    def fail(self, where: str, msg: str) -> ValueError:
        return ValueError(f"{self.source}: {where}: {msg}")

    def keys(self, table: dict[str, Any], allowed: set[str], where: str) -> None:
        for k in table:
            if k not in allowed:
                raise self.fail(where, f"unknown key {k!r} (allowed: {', '.join(sorted(allowed))})")

    def num(self, table: dict[str, Any], key: str, where: str, default: float | None = None,
            positive: bool = False, nonneg: bool = False, most: float = MAX_COORD_M) -> float:
        """A finite number, |v| <= `most` (a length or coordinate within the plan's 10 km,
        an angle within ten turns)."""
        if key not in table:
            if default is None:
                raise self.fail(where, f"missing key {key!r}")
            return default
        v = table[key]
        if not _finite(v):
            raise self.fail(where, f"key {key!r} must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise self.fail(where, f"key {key!r} must be > 0, got {v!r}")
        if nonneg and v < 0:
            raise self.fail(where, f"key {key!r} must be >= 0, got {v!r}")
        if abs(v) > most:
            raise self.fail(where, f"key {key!r} must be at most {most:g} in size, got {v!r}")
        return float(v)

    def count(self, table: dict[str, Any], key: str, where: str, default: int | None = None,
              ) -> int:
        v = table.get(key, default)
        if v is None:
            raise self.fail(where, f"missing key {key!r}")
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_COUNT:
            raise self.fail(where, f"key {key!r} must be an integer from 1 to {MAX_COUNT}, "
                                   f"got {v!r}")
        return v

    def table(self, table: dict[str, Any], key: str, where: str) -> dict[str, Any]:
        v = table[key]
        if not isinstance(v, dict):
            raise self.fail(where, f"key {key!r} must be a table, got {v!r}")
        return v

    def tables(self, d: dict[str, Any], key: str) -> list[dict[str, Any]]:
        v = d.get(key, [])
        if not isinstance(v, list) or not all(isinstance(t, dict) for t in v):
            raise self.fail("top level", f"key {key!r} must be a list of tables ([[{key}]]), "
                                         f"got {v!r}")
        return v

    def points(self, table: dict[str, Any], key: str, where: str, minimum: int) -> list[Point]:
        v = table.get(key)
        if v is None:
            raise self.fail(where, f"missing key {key!r}")
        ok = isinstance(v, list) and len(v) >= minimum and all(
            isinstance(p, list) and len(p) == 2 and all(_coordinate(c) for c in p) for p in v)
        if not ok:
            raise self.fail(where, f"key {key!r} must be a list of at least {minimum} [x, y] "
                                   f"pairs, within +-{MAX_COORD_M:g} m")
        return [(float(p[0]), float(p[1])) for p in v]

    def point(self, table: dict[str, Any], key: str, where: str,
              default: Point | None = None) -> Point:
        if key not in table and default is not None:
            return default
        v = table.get(key)
        if not (isinstance(v, list) and len(v) == 2 and all(_coordinate(c) for c in v)):
            raise self.fail(where, f"key {key!r} must be an [x, y] pair within +-{MAX_COORD_M:g} "
                                   f"m, got {v!r}")
        return float(v[0]), float(v[1])

    def polygon(self, table: dict[str, Any], key: str, where: str) -> tuple[Point, ...]:
        pts = tuple(self.points(table, key, where, 3))
        if abs(polygon_area_m2(pts)) < 1e-6:
            raise self.fail(where, f"key {key!r} encloses no area (a degenerate polygon)")
        return pts


def _coordinate(c: Any) -> bool:
    return _finite(c) and abs(c) <= MAX_COORD_M


def _name(ctx: _Ctx, table: dict[str, Any], kind: str, i: int) -> str:
    name = table.get("name", f"{kind}[{i}]")
    if not isinstance(name, str) or not name:
        raise ctx.fail(f"{kind}[{i}]", f"key 'name' must be a non-empty string, got {name!r}")
    if name.startswith("door:"):
        raise ctx.fail(f"{kind}[{i}]", f"key 'name' must not start with 'door:' (the names of "
                                       f"the links the plan makes to rooms' doors), got {name!r}")
    return name


def _corridor(ctx: _Ctx, t: dict[str, Any], i: int, kind: str) -> Corridor:
    where = f"{kind} {_name(ctx, t, kind, i)!r}"
    ctx.keys(t, _KEYS["corridor"], where)
    width = ctx.num(t, "width_m", where, positive=True, most=MAX_WIDTH_M)
    if "arc" in t and "points_m" in t:
        raise ctx.fail(where, "give 'points_m' or 'arc', not both")
    if "arc" in t:
        a = ctx.table(t, "arc", where)
        ctx.keys(a, _KEYS["arc"], where + " arc")
        start, end = (ctx.num(a, k, where + " arc", most=MAX_ANGLE_DEG)
                      for k in ("start_deg", "end_deg"))
        if start == end:
            raise ctx.fail(where + " arc", "start_deg and end_deg are the same: no arc")
        pts = arc_points(ctx.point(a, "center_m", where + " arc"),
                         ctx.num(a, "radius_m", where + " arc", positive=True), start, end,
                         ctx.count(a, "segments", where, default=24))
    else:
        pts = ctx.points(t, "points_m", where, 2)
    if any(math.dist(p, q) < 1e-6 for p, q in zip(pts[:-1], pts[1:], strict=True)):
        raise ctx.fail(where, "two consecutive points are the same (a segment of no length)")
    return Corridor(_name(ctx, t, kind, i), width, tuple(pts), kind)


def _room_row(ctx: _Ctx, t: dict[str, Any], i: int) -> list[Room]:
    where = f"room_row {_name(ctx, t, 'room_row', i)!r}"
    ctx.keys(t, _KEYS["room_row"], where)
    x0, y = ctx.num(t, "x0_m", where), ctx.num(t, "y_m", where)
    w, d = (ctx.num(t, k, where, positive=True, most=MAX_WIDTH_M) for k in ("width_m", "depth_m"))
    count = ctx.count(t, "count", where)
    side = t.get("side", "+y")
    if side not in ("+y", "-y"):
        raise ctx.fail(where, f"key 'side' must be '+y' or '-y', got {side!r}")
    s = 1.0 if side == "+y" else -1.0
    rooms = []
    for k in range(count):
        xa, xb = x0 + k * w, x0 + (k + 1) * w
        poly = ((xa, y), (xb, y), (xb, y + s * d), (xa, y + s * d))
        # a desk at the back and a cabinet on one side, so searching means walking around them
        desk = ((xa + 0.3 * w, y + s * 0.55 * d), (xa + 0.7 * w, y + s * 0.55 * d),
                (xa + 0.7 * w, y + s * 0.75 * d), (xa + 0.3 * w, y + s * 0.75 * d))
        cab = ((xa + 0.05 * w, y + s * 0.25 * d), (xa + 0.2 * w, y + s * 0.25 * d),
               (xa + 0.2 * w, y + s * 0.45 * d), (xa + 0.05 * w, y + s * 0.45 * d))
        rooms.append(Room(f"{_name(ctx, t, 'room_row', i)}{k + 1}", poly, ((xa + xb) / 2, y),
                          (desk, cab)))
    return rooms


def _parse(ctx: _Ctx, d: dict[str, Any]) -> Building:
    ctx.keys(d, _TOP, "top level")
    for key in ("name", "description"):
        if key in d and not isinstance(d[key], str):
            raise ctx.fail("top level", f"key {key!r} must be a string, got {d[key]!r}")
    name = str(d.get("name", Path(ctx.source).stem))
    b = Building(name, ctx.source)
    for kind in ("corridor", "walkway"):
        b.corridors += [_corridor(ctx, t, i, kind) for i, t in enumerate(ctx.tables(d, kind))]
    for i, t in enumerate(ctx.tables(d, "room")):
        where = f"room {_name(ctx, t, 'room', i)!r}"
        ctx.keys(t, _KEYS["room"], where)
        furn = t.get("furniture_m", [])
        if not isinstance(furn, list):
            raise ctx.fail(where, f"key 'furniture_m' must be a list of polygons, got {furn!r}")
        b.rooms.append(Room(_name(ctx, t, "room", i), ctx.polygon(t, "polygon_m", where),
                            ctx.point(t, "door_m", where),
                            tuple(ctx.polygon({"furniture_m": f}, "furniture_m", where)
                                  for f in furn)))
    for i, t in enumerate(ctx.tables(d, "room_row")):
        b.rooms += _room_row(ctx, t, i)
    for i, t in enumerate(ctx.tables(d, "hall")):
        where = f"hall {_name(ctx, t, 'hall', i)!r}"
        ctx.keys(t, _KEYS["hall"], where)
        b.halls.append(Hall(_name(ctx, t, "hall", i), ctx.polygon(t, "polygon_m", where),
                            tuple(ctx.points(t, "doors_m", where, 2))))
    for i, t in enumerate(ctx.tables(d, "wall")):
        where = f"wall {_name(ctx, t, 'wall', i)!r}"
        ctx.keys(t, _KEYS["wall"], where)
        b.walls.append(Wall(_name(ctx, t, "wall", i), tuple(ctx.points(t, "points_m", where, 2))))
    if "footprint_m" in d:
        spacing = ctx.num(d, "grid_spacing_deg", "top level", default=90.0, nonneg=True,
                          most=360.0)
        if spacing and (spacing < 1 or abs(360.0 / spacing - round(360.0 / spacing)) > 1e-9):
            raise ctx.fail("top level", f"grid_spacing_deg must be 0 (no grid) or divide 360 "
                                        f"(at least 1 deg), got {spacing:g}")
        b.regions.append(Region(name, ctx.polygon(d, "footprint_m", "top level"),
                                spacing, ctx.num(d, "grid_offset_deg", "top level", default=0.0,
                                                 most=MAX_ANGLE_DEG)))
    for i, t in enumerate(ctx.tables(d, "part")):
        where = f"part {_name(ctx, t, 'part', i)!r}"
        ctx.keys(t, _KEYS["part"], where)
        if not isinstance(t.get("building"), str):
            raise ctx.fail(where, "key 'building' must be a plan name or path, got "
                                  f"{t.get('building')!r}")
        sub = _load_part(ctx, t["building"], where)
        merge(b, transformed(sub, ctx.point(t, "origin_m", where, (0.0, 0.0)),
                             ctx.num(t, "rotation_deg", where, default=0.0,
                                     most=MAX_ANGLE_DEG),
                             _name(ctx, t, "part", i) + "/"))
    if "transform" in d:
        t = ctx.table(d, "transform", "top level")
        ctx.keys(t, _KEYS["transform"], "transform")
        b = transformed(b, ctx.point(t, "origin_m", "transform", (0.0, 0.0)),
                        ctx.num(t, "rotation_deg", "transform", default=0.0,
                                most=MAX_ANGLE_DEG), "")
    return b


def _nearest_corridor(b: Building, p: Point) -> tuple[Corridor, Point, float]:
    best: tuple[Corridor, Point, float] | None = None
    for c in b.corridors:
        for a, q in zip(c.points_m[:-1], c.points_m[1:], strict=True):
            t, dist = project(p, a, q)
            if best is None or dist - c.width_m / 2 < best[2]:
                foot = (a[0] + t * (q[0] - a[0]), a[1] + t * (q[1] - a[1]))
                best = (c, foot, dist - c.width_m / 2)
    assert best is not None, "building_from_dict checks there is a corridor"
    return best


def _add_door_links(b: Building) -> None:
    """Join each room and hall door to the nearest corridor with a short 'door' corridor."""
    doors = [(r.name, r.door_m) for r in b.rooms]
    doors += [(f"{h.name} door {k + 1}", p) for h in b.halls for k, p in enumerate(h.doors_m)]
    for k, (name, door) in enumerate(doors):
        twin = next((n for n, p in doors[:k] if math.dist(p, door) < DOOR_APART_M), None)
        if twin is not None:
            raise ValueError(f"{b.source}: {name}: door is where {twin}'s is (doors must be "
                             f"{DOOR_APART_M} m apart or more)")
        corr, foot, gap = _nearest_corridor(b, door)
        if gap > DOOR_REACH_M:
            raise ValueError(f"{b.source}: {name}: door is {gap:.2f} m from the edge of the "
                             f"nearest corridor {corr.name!r} (at most {DOOR_REACH_M} m)")
        if math.dist(foot, door) > 1e-6:
            b.corridors.append(Corridor(f"door:{name}", 1.0, (foot, door), "door"))


def _check(b: Building) -> None:
    for c in b.corridors:
        segs = list(zip(c.points_m[:-1], c.points_m[1:], strict=True))
        for w in b.walls:
            for p, q in segs:
                for u, v in zip(w.points_m[:-1], w.points_m[1:], strict=True):
                    if segments_cross(p, q, u, v):
                        t, _ = intersection_params(p, q, u, v) or (0.5, 0.5)
                        raise ValueError(f"{b.source}: {c.kind} {c.name!r} goes through wall "
                                         f"{w.name!r} at ({p[0] + t * (q[0] - p[0]):.1f}, "
                                         f"{p[1] + t * (q[1] - p[1]):.1f}) m")
            band_m = WALL_OFF_CENTRE_OF_WIDTH * c.width_m
            parts = [part for p, q in segs
                     for u, v in zip(w.points_m[:-1], w.points_m[1:], strict=True)
                     if (part := alongside(p, q, u, v, band_m))]
            along_m = sum(length_m for length_m, _ in parts)
            if along_m > WALL_ALONG_CENTRE_M:
                x, y = max(parts)[1]
                raise ValueError(f"{b.source}: wall {w.name!r} runs along the centre line of "
                                 f"{c.kind} {c.name!r} at ({x:.1f}, {y:.1f}) m: within "
                                 f"{band_m:.2f} m of it for {along_m:.2f} m (at most "
                                 f"{WALL_ALONG_CENTRE_M} m)")
        if c.kind == "door":
            continue
        for r in b.rooms:
            if any(segment_enters_polygon(p, q, r.polygon_m) for p, q in segs):
                raise ValueError(f"{b.source}: {c.kind} {c.name!r} goes through the walls of "
                                 f"room {r.name!r}")
    for r in b.rooms:
        for f in r.furniture_m:
            if not all(point_in_polygon(p, r.polygon_m) for p in f):
                raise ValueError(f"{b.source}: room {r.name!r}: furniture is outside the room")
    places = [("room", r.name, r.polygon_m, (r.door_m,)) for r in b.rooms]
    places += [("hall", h.name, h.polygon_m, h.doors_m) for h in b.halls]
    for i, (kind, name, poly, doors) in enumerate(places):
        for door in doors:
            off = distance_to_polygon_edge(door, poly)
            if off > DOOR_ON_WALL_M:
                raise ValueError(f"{b.source}: {kind} {name!r}: door ({door[0]:g}, {door[1]:g}) "
                                 f"m is {off:.2f} m from its walls (at most {DOOR_ON_WALL_M} m)")
        for w in b.walls:  # movers cross halls and search rooms, as if no wall stood in them
            if any(segment_enters_polygon(p, q, poly)
                   for p, q in zip(w.points_m[:-1], w.points_m[1:], strict=True)):
                raise ValueError(f"{b.source}: wall {w.name!r} goes through {kind} {name!r}")
        for kind2, name2, poly2, _ in places[:i]:
            at = polygons_overlap_at(poly, poly2, OVERLAP_M)
            if at is not None:
                raise ValueError(f"{b.source}: {kind} {name!r} overlaps {kind2} {name2!r} at "
                                 f"({at[0]:.1f}, {at[1]:.1f}) m (they may share a wall, not floor)")
    for kind, names in (("corridor or walkway", [c.name for c in b.corridors
                                                 if c.kind != "door"]),
                        ("room", [r.name for r in b.rooms]), ("hall", [h.name for h in b.halls]),
                        ("wall", [w.name for w in b.walls])):
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"{b.source}: {kind} name(s) {', '.join(map(repr, twice))} given "
                             "twice (each names one element)")


def building_from_dict(d: dict[str, Any], source: str = "<dict>") -> Building:
    """Build and check a plan from parsed TOML. Raises ValueError naming key or element."""
    b = _parse(_Ctx(source), d)
    if not b.regions:
        raise ValueError(f"{source}: top level: missing key 'footprint_m' (or 'part')")
    if not b.corridors:
        raise ValueError(f"{source}: top level: no [[corridor]] or [[walkway]]: nothing to "
                         "walk along")
    places = len(b.rooms) + len(b.halls)
    if places > MAX_PLACES:
        raise ValueError(f"{source}: {places} rooms and halls: at most {MAX_PLACES} (each is "
                         "checked against every other: a plan of thousands took minutes)")
    _add_door_links(b)
    _check(b)
    return b


def load_building_file(path: str | Path) -> Building:
    """Load a plan from a TOML file. Raises ValueError (bad content), OSError (unreadable)."""
    return building_from_dict(_read_toml(Path(path)), str(path))


def _read_toml(p: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(read_text(p))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{p}: not valid TOML ({exc})") from None


def _raw_file(name: str, referrer: str, beside: Path | None = None) -> Path:
    """The plan file `name` stands for: a `.toml` path (relative: beside the file that names
    it, `beside`, else from the current folder) or a shipped plan's name."""
    p = Path(name)
    if p.suffix == ".toml":
        tried = [beside / p] if beside is not None and not p.is_absolute() else []
        tried.append(p)
        found = next((q for q in tried if is_file(q)), None)
        if found is None:
            raise ValueError(f"{referrer}: building file {name!r} not found (looked for "
                             f"{' and '.join(str(q) for q in dict.fromkeys(tried))})")
        return found
    cand = BUILDINGS_DIR / f"{name}.toml"
    if not is_file(cand):
        known = ", ".join(sorted(f.stem for f in BUILDINGS_DIR.glob("*.toml")))
        raise ValueError(f"{referrer}: unknown building {name!r} (known: {known})")
    return cand


def _load_part(ctx: _Ctx, name: str, where: str) -> Building:
    """A sub-building for a part, without door links (added once on the whole plan)."""
    p = _raw_file(name, ctx.source, Path(ctx.source).parent)
    if p.resolve() in ctx.chain:
        files = " -> ".join(str(f) for f in (*ctx.chain, p.resolve()))
        raise ctx.fail(where, f"building {name!r} includes itself ({files})")
    return _parse(_Ctx(str(p), ctx.chain), _read_toml(p))


def load_building(name_or_path: str, referrer: str = "load_building",
                  beside: Path | None = None) -> Building:
    """Load a plan by name (`sitl/buildings/NAME.toml`) or by path to a TOML file (a
    relative one looked for in `beside`, the folder of the file that names it, first).
    `referrer` (the scenario file and key that name it) starts the message of an unknown one.

    Raises:
        ValueError: unknown building or missing file, unknown key, bad value or impossible
            geometry.
    """
    return _load_path(_raw_file(name_or_path, referrer, beside))


@lru_cache(maxsize=32)
def _load_path(path: Path) -> Building:
    return load_building_file(path)


def building_names() -> list[str]:
    """Names of the packaged plans (files named `part_*` are only parts of other plans)."""
    return sorted(f.stem for f in BUILDINGS_DIR.glob("*.toml") if not f.stem.startswith("part_"))
