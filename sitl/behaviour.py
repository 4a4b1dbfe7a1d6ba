"""Behaviours: where a mover goes, as a list of legs (walk along a polyline, search a room,
stand still). Routes follow the plan's network; movers return to where they started."""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np
from hde_link.sitl.building import Building, Room
from hde_link.sitl.geometry import (
    Point,
    distance_to_polygon_edge,
    point_in_polygon,
    segment_enters_polygon,
    segments_cross,
)
from hde_link.sitl.graph import Graph


@dataclass(frozen=True)
class Behaviour:
    """How a mover chooses its way (probabilities per junction passed, times in s)."""

    #: chance to search a room when passing its door (the paper's challenge walk: ~0.3)
    room_visit_prob: float = 0.0
    #: time spent searching one room, s (uniform in the range)
    room_search_s: tuple[float, float] = (30.0, 90.0)
    #: chance to stop at a junction, and for how long, s
    stand_prob: float = 0.02
    stand_s: tuple[float, float] = (5.0, 30.0)
    #: speed used to plan the time budget along corridors and in rooms, m/s
    speed_m_s: float = 1.25
    room_speed_m_s: float = 0.5
    #: weight of going straight on at a junction, relative to 1 for each other way
    straight_weight: float = 2.0
    #: where to start, m, and the preferred first direction, deg
    start_m: Point = (0.0, 5.0)
    start_heading_deg: float = 0.0
    #: come back to the start at the end (needed for a return position error)
    return_to_start: bool = True


@dataclass
class Leg:
    """kind: walk | room | stand; points_m: the polyline (stand: one point);
    widths_m: walkable width per segment (walk legs), m; duration_s: stand time, s."""

    kind: str
    points_m: list[Point] = field(default_factory=list)
    widths_m: list[float] = field(default_factory=list)
    duration_s: float = 0.0


def _tree(g: Graph, root: int) -> tuple[dict[int, float], dict[int, int]]:
    dist, prev = {root: 0.0}, {}
    heap = [(0.0, root)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, e in g.neighbours(u):
            nd = d + g.edges[e].length_m
            if nd < dist.get(v, math.inf):
                dist[v], prev[v] = nd, u
                heapq.heappush(heap, (nd, v))
    return dist, prev


def _heading(a: Point, b: Point) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


def _choose(g: Graph, u: int, prev: int | None, beh: Behaviour, rng: np.random.Generator,
            ) -> int:
    options = [m for m, _ in g.neighbours(u) if m != prev]
    if not options:
        return prev if prev is not None else g.neighbours(u)[0][0]
    if prev is None:
        want = math.radians(beh.start_heading_deg)
        return min(options, key=lambda m: abs(math.remainder(
            _heading(g.nodes[u], g.nodes[m]) - want, math.tau)))
    h_in = _heading(g.nodes[prev], g.nodes[u])
    w = np.array([beh.straight_weight if abs(math.remainder(
        _heading(g.nodes[u], g.nodes[m]) - h_in, math.tau)) < math.radians(10) else 1.0
        for m in options])
    return options[int(rng.choice(len(options), p=w / w.sum()))]


def room_search_points(room: Room, n: int, rng: np.random.Generator) -> list[Point]:
    """Door, a point inside, then n places around the furniture (no segment through it)."""
    door, poly = room.door_m, room.polygon_m
    cx = sum(p[0] for p in poly) / len(poly)
    cy = sum(p[1] for p in poly) / len(poly)
    d = math.dist(door, (cx, cy))
    # a metre in, towards the middle; half way to it in a room less than 2 m deep
    step = min(1.0, 0.5 * d) / d if d > 0 else 0.0
    inside = (door[0] + (cx - door[0]) * step, door[1] + (cy - door[1]) * step)
    pts = [door, inside]
    xs, ys = [p[0] for p in poly], [p[1] for p in poly]
    edges = list(zip(poly, poly[1:] + poly[:1], strict=True))
    for _ in range(n):
        for _try in range(60):
            q = (rng.uniform(min(xs), max(xs)), rng.uniform(min(ys), max(ys)))
            if not point_in_polygon(q, poly) or distance_to_polygon_edge(q, poly) < 0.5:
                continue
            if any(segments_cross(pts[-1], q, a, b) for a, b in edges):  # a room's corner
                continue
            if any(point_in_polygon(q, f) or distance_to_polygon_edge(q, f) < 0.4
                   for f in room.furniture_m):
                continue
            if any(segment_enters_polygon(pts[-1], q, f) for f in room.furniture_m):
                continue
            pts.append(q)
            break
    k = len(pts) - 1  # retrace the way in until the entry point is in plain view
    while k > 2 and any(segment_enters_polygon(pts[k], inside, f) for f in room.furniture_m):
        k -= 1
        pts.append(pts[k])
    return pts + [inside, door]


def plan(b: Building, g: Graph, beh: Behaviour, duration_s: float, rng: np.random.Generator,
         ) -> list[Leg]:
    """Legs covering about `duration_s` of moving (and standing), ending at the start."""
    start = g.node_near(beh.start_m)
    home_dist, home_prev = _tree(g, start)
    legs: list[Leg] = []
    walk = Leg("walk", [g.nodes[start]])
    elapsed, u, prev = 0.0, start, None

    def flush() -> None:
        nonlocal walk
        if len(walk.points_m) > 1:
            legs.append(walk)
        walk = Leg("walk", [walk.points_m[-1]])

    while True:
        v = _choose(g, u, prev, beh, rng)
        e = g.edge_between(u, v)
        walk.points_m.append(g.nodes[v])
        walk.widths_m.append(e.width_m)
        elapsed += e.length_m / beh.speed_m_s
        prev, u = u, v
        for name in g.room_doors.get(u, []) if beh.room_visit_prob > 0 else []:
            if rng.random() < beh.room_visit_prob:
                flush()
                search_s = rng.uniform(*beh.room_search_s)
                pts = [g.nodes[u], *room_search_points(b.room(name), max(2, round(search_s / 6)),
                                                       rng), g.nodes[u]]
                legs.append(Leg("room", pts))
                elapsed += sum(math.dist(p, q) for p, q in zip(pts[:-1], pts[1:], strict=True)) \
                    / beh.room_speed_m_s
                walk = Leg("walk", [g.nodes[u]])
                if rng.random() < 0.5:
                    prev = u  # free to carry on either way
        if len(g.adj.get(u, [])) >= 3 and rng.random() < beh.stand_prob:
            flush()
            legs.append(Leg("stand", [g.nodes[u]], duration_s=rng.uniform(*beh.stand_s)))
            elapsed += legs[-1].duration_s
            walk = Leg("walk", [g.nodes[u]])
        if elapsed + home_dist[u] / beh.speed_m_s >= duration_s:
            break
    if beh.return_to_start:
        while u != start:
            nxt = home_prev[u]
            walk.points_m.append(g.nodes[nxt])
            walk.widths_m.append(g.edge_between(u, nxt).width_m)
            u = nxt
    flush()
    return legs
