"""Plane geometry of the floor plans: where two areas overlap, where a wall runs beside a line."""

from __future__ import annotations

import math

import pytest
from hde_link.sitl.geometry import (
    alongside,
    distance_to_polygon_edge,
    distance_to_polyline,
    fillet,
    point_in_polygon,
    polygons_overlap_at,
)

SQUARE = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]


def _box(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


@pytest.mark.parametrize("other", [
    _box(4, 0, 8, 4),  # side by side: one wall
    _box(4, 1, 6, 2),  # a small room against the wall of a big one
    _box(4, 4, 6, 6),  # corner to corner
    _box(10, 0, 14, 4),  # apart
    _box(3.95, 0, 8, 4),  # 5 cm over: within the 0.1 m margin
    [(4, 4), (6, 4), (6, 6)],  # a triangle touching a corner
])
def test_areas_that_touch_or_barely_overlap_do_not_overlap(other):
    assert polygons_overlap_at(SQUARE, other, 0.1) is None
    assert polygons_overlap_at(other, SQUARE, 0.1) is None


@pytest.mark.parametrize("other", [
    _box(3, 0, 8, 4),  # 1 m over
    _box(2, 0, 6, 4),  # outlines meet only at corners and along walls
    _box(1, 1, 2, 2),  # inside
    _box(-1, -1, 5, 5),  # around
    _box(1, -1, 3, 5),  # across: no corner of either is inside the other
    SQUARE,  # the same twice
    SQUARE[::-1],  # the same, clockwise
    [(0, 0), (0, 0), (2, 0), (4, 0), (4, 4), (0, 4)],  # the same, a corner given twice
])
def test_areas_that_overlap_give_a_point_inside_both(other):
    """The point is in both areas (inside or on the outline) and more than the margin inside
    at least one: the documented search returns a corner or a piece of one outline that lies
    more than the margin inside the other polygon (measured: on one outline, 1 or 2 m inside
    the other), or, for the same floor twice, a point 0.2 m inside both."""
    def depth(pt, poly):  # > 0 inside, 0 on the outline, < 0 outside
        d = distance_to_polygon_edge(pt, poly)
        return d if point_in_polygon(pt, poly) or d < 1e-9 else -d

    for a, b in ((SQUARE, other), (other, SQUARE)):
        at = polygons_overlap_at(a, b, 0.1)
        assert at is not None
        depths = depth(at, a), depth(at, b)
        assert min(depths) > -1e-9 and max(depths) > 0.1, (at, depths)


def test_an_l_shaped_hall_and_the_room_in_its_notch():
    ell = [(0, 0), (6, 0), (6, 2), (2, 2), (2, 6), (0, 6)]
    assert polygons_overlap_at(ell, _box(2, 2, 6, 6), 0.1) is None
    assert polygons_overlap_at(ell, _box(1, 1, 5, 5), 0.1) is not None


def test_alongside_measures_the_part_of_a_wall_beside_a_line_along_it():
    a, b = (0.0, 0.0), (10.0, 0.0)
    length_m, middle = alongside(a, b, (-5, 0.2), (20, 0.2), 0.5)
    assert length_m == pytest.approx(10.0) and middle == pytest.approx((5.0, 0.2))
    assert alongside(a, b, (2, 0.6), (8, 0.6), 0.5) is None  # beside, but farther off
    assert alongside(a, b, (12, 0), (20, 0), 0.5) is None  # on the line, past its end
    assert alongside(a, b, (5, -3), (5, 3), 0.5)[0] == pytest.approx(0.0)  # across
    assert alongside(a, b, (4, -1), (6, 1), 0.5)[0] == pytest.approx(1.0)  # 45 deg across
    assert alongside(a, b, (5, 0.1), (5, 0.1), 0.5)[0] == 0.0  # a wall of no length


FILLET_ROUTES = {
    "u-turn round a 1 m leg": [(0.0, 0.0), (10.0, 0.0), (10.0, 1.0), (0.0, 1.0)],
    "zigzag of short legs": [(0.0, 0.0), (3.0, 0.0), (3.0, 0.8), (6.0, 0.8), (6.0, 0.0),
                             (9.0, 0.0)],
    "staircase": [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (3.0, 2.0)],
}


@pytest.mark.parametrize("name", FILLET_ROUTES)
@pytest.mark.parametrize("radius_m", [0.5, 2.0, 10.0])
def test_a_fillet_stays_by_the_route_and_never_goes_back(name: str, radius_m: float) -> None:
    pts = FILLET_ROUTES[name]
    out = fillet(pts, radius_m)
    assert out[0] == pts[0] and out[-1] == pts[-1]
    shortest = min(math.dist(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))
    # a corner is cut by at most 0.45 of its shorter leg: never further off than that
    assert max(distance_to_polyline(q, pts) for q in out) <= 0.45 * shortest + 1e-9
    steps = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(out[:-1], out[1:], strict=True)
             if math.dist(a, b) > 1e-12]
    for (ux, uy), (vx, vy) in zip(steps[:-1], steps[1:], strict=True):
        assert ux * vx + uy * vy > 0  # each step goes on, none turns back
    length = sum(math.dist(a, b) for a, b in zip(out[:-1], out[1:], strict=True))
    assert length <= sum(math.dist(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))
