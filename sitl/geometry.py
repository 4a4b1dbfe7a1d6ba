"""Plane geometry for floor plans: segments, polygons, polylines (all in metres)."""

from __future__ import annotations

import math
from collections.abc import Sequence

Point = tuple[float, float]


def rotate(p: Point, angle_rad: float, origin_m: Point = (0.0, 0.0)) -> Point:
    """Rotate `p` counter-clockwise by `angle_rad`, then shift by `origin_m`."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return (origin_m[0] + c * p[0] - s * p[1], origin_m[1] + s * p[0] + c * p[1])


def _cross(o: Point, a: Point, b: Point) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def segments_cross(p1: Point, p2: Point, q1: Point, q2: Point) -> bool:
    """True when the two segments cross at a point strictly inside both."""
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    eps = 1e-9
    return ((d1 > eps and d2 < -eps) or (d1 < -eps and d2 > eps)) and (
        (d3 > eps and d4 < -eps) or (d3 < -eps and d4 > eps))


def intersection_params(p1: Point, p2: Point, q1: Point, q2: Point) -> tuple[float, float] | None:
    """Parameters (t, u) in [0, 1] where p1 + t (p2 - p1) meets q1 + u (q2 - q1), or None."""
    rx, ry = p2[0] - p1[0], p2[1] - p1[1]
    sx, sy = q2[0] - q1[0], q2[1] - q1[1]
    den = rx * sy - ry * sx
    if abs(den) < 1e-12:
        return None
    qpx, qpy = q1[0] - p1[0], q1[1] - p1[1]
    t = (qpx * sy - qpy * sx) / den
    u = (qpx * ry - qpy * rx) / den
    if -1e-9 <= t <= 1 + 1e-9 and -1e-9 <= u <= 1 + 1e-9:
        return min(max(t, 0.0), 1.0), min(max(u, 0.0), 1.0)
    return None


def project(p: Point, a: Point, b: Point) -> tuple[float, float]:
    """(t, distance_m): the closest point of segment a-b to p is a + t (b - a)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n2 = dx * dx + dy * dy
    t = 0.0 if n2 == 0 else min(max(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / n2, 0.0), 1.0)
    return t, math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def distance_to_polyline(p: Point, pts: Sequence[Point]) -> float:
    """Shortest distance from p to the polyline, m."""
    return min(project(p, a, b)[1] for a, b in zip(pts[:-1], pts[1:], strict=True))


def point_in_polygon(p: Point, poly: Sequence[Point]) -> bool:
    """Even-odd rule; points on the boundary may go either way."""
    inside = False
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if x > p[0]:
                inside = not inside
    return inside


def distance_to_polygon_edge(p: Point, poly: Sequence[Point]) -> float:
    """Shortest distance from p to the polygon's boundary, m."""
    return distance_to_polyline(p, [*poly, poly[0]])


def segment_enters_polygon(a: Point, b: Point, poly: Sequence[Point]) -> bool:
    """True when segment a-b crosses an edge of poly or has a point strictly inside it."""
    n = len(poly)
    if any(segments_cross(a, b, poly[i], poly[(i + 1) % n]) for i in range(n)):
        return True
    mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    return any(point_in_polygon(q, poly) and distance_to_polygon_edge(q, poly) > 1e-6
               for q in (a, b, mid))


def polygon_area_m2(poly: Sequence[Point]) -> float:
    """Signed area (positive counter-clockwise), m^2."""
    n = len(poly)
    return 0.5 * sum(poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1]
                     for i in range(n))


def arc_points(center_m: Point, radius_m: float, start_deg: float, end_deg: float,
               segments: int) -> list[Point]:
    """Points along a circular arc (counter-clockwise when end > start)."""
    out = []
    for k in range(segments + 1):
        a = math.radians(start_deg + (end_deg - start_deg) * k / segments)
        out.append((center_m[0] + radius_m * math.cos(a), center_m[1] + radius_m * math.sin(a)))
    return out


def fillet(pts: Sequence[Point], radius_m: float, per_arc: int = 4) -> list[Point]:
    """Round the corners of a polyline with arcs of at most `radius_m` (people cut corners)."""
    if len(pts) < 3 or radius_m <= 0:
        return list(pts)
    out = [pts[0]]
    for i in range(1, len(pts) - 1):
        a, b, c = out[-1], pts[i], pts[i + 1]
        l1, l2 = math.dist(a, b), math.dist(b, c)
        if l1 < 1e-9 or l2 < 1e-9:
            continue
        h1 = math.atan2(b[1] - a[1], b[0] - a[0])
        h2 = math.atan2(c[1] - b[1], c[0] - b[0])
        turn = math.remainder(h2 - h1, math.tau)
        if abs(turn) < math.radians(3) or abs(turn) > math.radians(170):
            out.append(b)
            continue
        d = min(radius_m * math.tan(abs(turn) / 2), 0.45 * l1, 0.45 * l2)
        p_in = (b[0] - d * math.cos(h1), b[1] - d * math.sin(h1))
        p_out = (b[0] + d * math.cos(h2), b[1] + d * math.sin(h2))
        for k in range(per_arc + 1):
            t = k / per_arc  # quadratic Bezier through the corner: tangent at both ends
            out.append(((1 - t) ** 2 * p_in[0] + 2 * t * (1 - t) * b[0] + t * t * p_out[0],
                        (1 - t) ** 2 * p_in[1] + 2 * t * (1 - t) * b[1] + t * t * p_out[1]))
    out.append(pts[-1])
    return out
