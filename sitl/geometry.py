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


def _deep_inside(p: Point, poly: Sequence[Point], margin_m: float) -> bool:
    return point_in_polygon(p, poly) and distance_to_polygon_edge(p, poly) > margin_m


def polygons_overlap_at(pa: Sequence[Point], pb: Sequence[Point],
                        margin_m: float) -> Point | None:
    """A point where the areas of pa and pb overlap by more than `margin_m`, or None.

    Polygons that share an edge, touch, or overlap by at most `margin_m` give None. Each
    outline is cut where it meets the other's; a corner or the middle of a piece that lies
    inside the other polygon, more than `margin_m` from its outline, is an overlap. When
    neither outline enters the other, the floors are apart or the same: a point just inside
    pa's longest edge tells which.
    """
    if any(min(c[k] for c in pa) >= max(c[k] for c in pb) - margin_m or
           min(c[k] for c in pb) >= max(c[k] for c in pa) - margin_m for k in (0, 1)):
        return None  # the bounding boxes overlap by at most the margin
    for p, q in ((pa, pb), (pb, pa)):
        n, m = len(p), len(q)
        for i in range(n):
            a, b = p[i], p[(i + 1) % n]
            ts = {0.0, 1.0}
            for k in range(m):
                hit = intersection_params(a, b, q[k], q[(k + 1) % m])
                if hit is not None:
                    ts.add(hit[0])
            cuts = sorted(ts)
            for t in cuts + [(t0 + t1) / 2 for t0, t1 in zip(cuts[:-1], cuts[1:], strict=True)]:
                pt = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
                if _deep_inside(pt, q, margin_m):
                    return pt
    i = max(range(len(pa)), key=lambda k: math.dist(pa[k], pa[(k + 1) % len(pa)]))
    (ax, ay), (bx, by) = pa[i], pa[(i + 1) % len(pa)]
    length_m = math.hypot(bx - ax, by - ay)
    inward = 2 * margin_m / length_m * (1.0 if polygon_area_m2(pa) > 0 else -1.0)
    pt = ((ax + bx) / 2 - inward * (by - ay), (ay + by) / 2 + inward * (bx - ax))
    return pt if _deep_inside(pt, pa, margin_m) and _deep_inside(pt, pb, margin_m) else None


def alongside(a: Point, b: Point, u: Point, v: Point,
              within_m: float) -> tuple[float, Point] | None:
    """(length_m, middle) of the part of segment u-v within `within_m` of segment a-b and
    beside it (between the perpendiculars at a and b); length_m is measured along a-b, so a
    part across a-b counts little and one along it counts in full. None: no part is there."""
    length_ab = math.dist(a, b)
    ex, ey = (b[0] - a[0]) / length_ab, (b[1] - a[1]) / length_ab

    def along_across(p: Point) -> tuple[float, float]:
        dx, dy = p[0] - a[0], p[1] - a[1]
        return dx * ex + dy * ey, dy * ex - dx * ey

    (s0, y0), (s1, y1) = along_across(u), along_across(v)
    lo, hi = 0.0, 1.0  # the part is u + k (v - u) for k in [lo, hi]
    for f0, f1, low, high in ((s0, s1, 0.0, length_ab), (y0, y1, -within_m, within_m)):
        if f0 == f1:
            if not low <= f0 <= high:
                return None
            continue
        k0, k1 = sorted(((low - f0) / (f1 - f0), (high - f0) / (f1 - f0)))
        lo, hi = max(lo, k0), min(hi, k1)
    if lo > hi:
        return None
    k = (lo + hi) / 2
    return abs(s1 - s0) * (hi - lo), (u[0] + k * (v[0] - u[0]), u[1] + k * (v[1] - u[1]))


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
