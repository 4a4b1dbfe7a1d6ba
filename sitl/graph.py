"""The walkable network of a plan: nodes at junctions and bends, edges along corridors.

Corridor centre lines are split where they meet (crossings, T-junctions within `SNAP_M`);
door links join rooms and halls; hall doors are joined pairwise by straight 'open' edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hde_link.sitl.building import Building
from hde_link.sitl.geometry import Point, intersection_params, project, segments_cross

#: Points closer than this are one node, and an end this close to a corridor joins it, m.
SNAP_M = 0.06


@dataclass(frozen=True)
class Edge:
    a: int
    b: int
    length_m: float
    element: str
    width_m: float
    kind: str  # corridor | walkway | door | open


@dataclass
class Graph:
    nodes: list[Point] = field(default_factory=list)
    edges: list[Edge] = field(default_factory=list)
    adj: dict[int, list[tuple[int, int]]] = field(default_factory=dict)
    room_doors: dict[int, list[str]] = field(default_factory=dict)  # corridor node -> rooms

    def node_near(self, p: Point) -> int:
        """The node nearest `p` that leads somewhere without entering a room (a room's door
        end leads only into its room: a route from there has nowhere to go)."""
        return min((i for i in range(len(self.nodes)) if self.neighbours(i)),
                   key=lambda i: math.dist(self.nodes[i], p))

    def neighbours(self, n: int, allow_rooms: bool = False) -> list[tuple[int, int]]:
        """(neighbour, edge id) pairs; the links into rooms only when `allow_rooms`."""
        return [(m, e) for m, e in self.adj.get(n, [])
                if allow_rooms or not self.edges[e].element.startswith("door:room ")]

    def edge_between(self, a: int, b: int) -> Edge:
        for m, e in self.adj[a]:
            if m == b:
                return self.edges[e]
        raise KeyError((a, b))


class _NodeIndex:
    def __init__(self, g: Graph) -> None:
        self.g = g
        self.cells: dict[tuple[int, int], list[int]] = {}

    def get(self, p: Point) -> int:
        cx, cy = math.floor(p[0] / SNAP_M), math.floor(p[1] / SNAP_M)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for i in self.cells.get((cx + dx, cy + dy), []):
                    if math.dist(self.g.nodes[i], p) <= SNAP_M:
                        return i
        self.g.nodes.append(p)
        self.cells.setdefault((cx, cy), []).append(len(self.g.nodes) - 1)
        return len(self.g.nodes) - 1


def build_graph(b: Building) -> Graph:
    """The network of a plan. Raises ValueError if the plan falls apart into pieces."""
    segs: list[tuple[Point, Point, str, float, str]] = []
    for c in b.corridors:
        name = c.name
        if c.kind == "door" and any(c.name == f"door:{r.name}" for r in b.rooms):
            name = "door:room " + c.name[5:]
        segs += [(p, q, name, c.width_m, c.kind)
                 for p, q in zip(c.points_m[:-1], c.points_m[1:], strict=True)]
    for h in b.halls:
        n = len(h.polygon_m)
        for i, p in enumerate(h.doors_m):
            for q in h.doors_m[i + 1:]:
                if not any(segments_cross(p, q, h.polygon_m[k], h.polygon_m[(k + 1) % n])
                           for k in range(n)):
                    segs.append((p, q, h.name, 1.0, "open"))
    cuts: list[set[float]] = [{0.0, 1.0} for _ in segs]
    for i, (p1, p2, *_) in enumerate(segs):
        for j in range(i + 1, len(segs)):
            q1, q2 = segs[j][0], segs[j][1]
            hit = intersection_params(p1, p2, q1, q2)
            if hit is not None:
                cuts[i].add(hit[0])
                cuts[j].add(hit[1])
            for end in (q1, q2):
                t, d = project(end, p1, p2)
                if d <= SNAP_M:
                    cuts[i].add(t)
            for end in (p1, p2):
                u, d = project(end, q1, q2)
                if d <= SNAP_M:
                    cuts[j].add(u)
    g = Graph()
    idx = _NodeIndex(g)
    seen: set[tuple[int, int]] = set()
    for (p1, p2, name, width, kind), ts in zip(segs, cuts, strict=True):
        ids = [idx.get((p1[0] + t * (p2[0] - p1[0]), p1[1] + t * (p2[1] - p1[1])))
               for t in sorted(ts)]
        for a, c in zip(ids[:-1], ids[1:], strict=True):
            if a == c or (min(a, c), max(a, c)) in seen:
                continue
            seen.add((min(a, c), max(a, c)))
            g.edges.append(Edge(a, c, math.dist(g.nodes[a], g.nodes[c]), name, width, kind))
            g.adj.setdefault(a, []).append((c, len(g.edges) - 1))
            g.adj.setdefault(c, []).append((a, len(g.edges) - 1))
            if name.startswith("door:room "):
                g.room_doors.setdefault(a, []).append(name[len("door:room "):])
    if not g.edges:
        raise ValueError(f"{b.source}: the plan has nowhere to go: its corridors are shorter "
                         f"than {2 * SNAP_M:g} m (their ends are one point) and it has no hall "
                         "with two doors")
    _check_connected(g, b.source)
    return g


def _check_connected(g: Graph, source: str) -> None:
    todo, seen = [0], {0}
    while todo:
        for m, _ in g.adj.get(todo.pop(), []):
            if m not in seen:
                seen.add(m)
                todo.append(m)
    if len(seen) != len(g.nodes):
        lost = next(i for i in range(len(g.nodes)) if i not in seen)
        x, y = g.nodes[lost]
        raise ValueError(f"{source}: the plan is not connected: nothing leads to ({x:.1f}, "
                         f"{y:.1f}) m")
