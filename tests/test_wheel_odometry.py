"""Wheel odometry sources become the same increments and intervals of travel."""

from __future__ import annotations

import math

import pytest
from hde_link.adapters.wheel_odometry import (
    Increment,
    PoseOdometry,
    SpeedYawRate,
    TravelIntervals,
    WheelDistances,
)


def test_poses_give_increments_in_the_odometry_frame():
    odo = PoseOdometry()
    assert odo.push(1.0, 2.0, 3.1) is None
    inc = odo.push(1.5, 2.0, -3.1, 0.1)  # across the +-pi seam: a small left turn
    assert inc is not None
    assert inc.dpsi_rad == pytest.approx(2 * math.pi - 6.2)
    assert (inc.dx_m, inc.dy_m, inc.length_m, inc.duration_s) == pytest.approx((0.5, 0, 0.5, 0.1))


def test_right_wheel_further_turns_left_and_equal_wheels_go_straight():
    wheels = WheelDistances(track_width_m=0.5)
    straight = wheels.push(0.2, 0.2)
    assert straight.dpsi_rad == 0.0 and straight.dx_m == pytest.approx(0.2)
    left = wheels.push(0.1, 0.2)
    assert left.dpsi_rad == pytest.approx(0.2)  # (0.2 - 0.1) / 0.5 rad, counter-clockwise
    assert left.length_m == pytest.approx(0.15)
    with pytest.raises(ValueError, match="track_width_m"):
        WheelDistances(track_width_m=0.0)


def test_speed_and_yaw_rate_integrate_an_arc():
    src = SpeedYawRate()
    incs = [src.push(1.0, math.pi / 2, 0.01) for _ in range(100)]  # a quarter circle in 1 s
    x, y = sum(i.dx_m for i in incs), sum(i.dy_m for i in incs)
    r = 1.0 / (math.pi / 2)
    assert (x, y) == pytest.approx((r, r), rel=1e-4)
    assert sum(i.dpsi_rad for i in incs) == pytest.approx(math.pi / 2)


def test_intervals_close_after_a_distance_or_a_turn_and_sum_what_they_hold():
    iv = TravelIntervals(interval_m=0.3, interval_deg=15.0)
    step = Increment(0.1, 0.0, 0.1, 0.0)
    assert iv.push(step, 1) is None and iv.push(step, 2) is None
    out = iv.push(step, 3)
    assert out is not None and out.index == 3 and out.length_m == pytest.approx(0.3)
    assert out.duration_s == pytest.approx(0.3)
    spin = Increment(0.0, math.radians(8.0), 0.0, 0.0)  # turning in place
    assert iv.push(spin, 4) is None
    out = iv.push(spin, 5)
    assert out is not None and out.length_m == 0.0 and math.degrees(out.dpsi_rad) == 16.0
    assert iv.flush(6) is None
    iv.push(step, 7)
    tail = iv.flush(7)
    assert tail is not None and tail.length_m == pytest.approx(0.1)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "0.1", None, 1e12])
def test_a_bad_record_is_refused_and_the_sources_go_on_as_if_it_never_came(bad):
    clean_w, w = WheelDistances(0.5), WheelDistances(0.5)
    clean_s, sy = SpeedYawRate(), SpeedYawRate()
    clean_p, po = PoseOdometry(), PoseOdometry()
    for src in (clean_p, po):
        src.push(0.0, 0.0, 0.0)
    for k in range(20):
        if k == 10:
            for call in (lambda: w.push(bad, 0.2), lambda: w.push(0.2, 0.2, bad),
                         lambda: sy.push(1.0, bad, 0.1), lambda: sy.push(bad, 0.1, 0.1),
                         lambda: po.push(bad, 0.0, 0.0), lambda: po.push(0.5, 0.0, bad)):
                with pytest.raises(ValueError, match="refused|not a real number"):
                    call()
        assert w.push(0.1, 0.12) == clean_w.push(0.1, 0.12)
        assert sy.push(1.0, 0.1, 0.1) == clean_s.push(1.0, 0.1, 0.1)
        assert po.push(0.1 * k + 0.1, 0.0, 0.01 * k) == clean_p.push(0.1 * k + 0.1, 0.0, 0.01 * k)


def test_the_tracker_counts_an_impossible_increment_and_keeps_its_pose():
    from hde_link.core import settings_for
    from hde_link.tracker import Tracker

    tr = Tracker(settings_for("robot"), TravelIntervals())
    for k in range(10):
        tr.push(Increment(0.1, 0.0, 0.05, 0.0), k)
    pose = tr.pose
    for k, bad in enumerate([Increment(0.05, 1e9, 0.05, 0.0), Increment(0.05, 0.0, 1e12, 0.0),
                             Increment(-1.0, 0.0, 0.05, 0.0), Increment(None, 0.0, 0.05, 0.0),
                             Increment(0.05, "x", 0.05, 0.0), Increment(0.05, math.nan, 0, 0)]):
        assert tr.push(bad, 10 + k) == pose
    assert tr.health.rejected == 6 and tr.health.records == 10
    assert tr.push(Increment(0.1, 0.0, 0.05, 0.0), 20).raw_x_m == pytest.approx(0.55)
