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
