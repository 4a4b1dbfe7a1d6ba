"""Wheel odometry -> increments of travel -> HDE intervals (no I/O).

Three sources, one output: an `Increment` per record (time, heading change, displacement in
the odometry frame). `TravelIntervals` groups increments into intervals of travel, closed
after `interval_m` of distance or `interval_deg` of turn (../shared/paper/NOTES.md item 6:
odometry heading error grows with distance and rotation, not with time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hde_link.core.types import Interval


@dataclass(frozen=True, slots=True)
class Increment:
    """Motion over one source record, in the raw odometry frame.

    duration_s: time since the previous record, s (0 when unknown).
    dpsi_rad: heading change, rad, counter-clockwise positive.
    dx_m, dy_m: displacement in the raw odometry frame, m.
    """

    duration_s: float
    dpsi_rad: float
    dx_m: float
    dy_m: float

    @property
    def length_m(self) -> float:
        return math.hypot(self.dx_m, self.dy_m)


class PoseOdometry:
    """Consecutive odometry poses (x, y, theta), e.g. CARMEN ODOM lines."""

    def __init__(self) -> None:
        self._last: tuple[float, float, float] | None = None

    def push(self, x_m: float, y_m: float, theta_rad: float, dt_s: float = 0.0) -> Increment | None:
        """The increment since the previous pose; None for the first pose."""
        last, self._last = self._last, (x_m, y_m, theta_rad)
        if last is None:
            return None
        dpsi = math.remainder(theta_rad - last[2], math.tau)
        return Increment(dt_s, dpsi, x_m - last[0], y_m - last[1])


class WheelDistances:
    """Left and right wheel travel per record with a track width (differential drive)."""

    def __init__(self, track_width_m: float, psi0_rad: float = 0.0) -> None:
        if not (math.isfinite(track_width_m) and track_width_m > 0):
            raise ValueError(f"track_width_m: {track_width_m!r} must be a positive number")
        self.track_width_m = track_width_m
        self._psi_rad = psi0_rad

    def push(self, d_left_m: float, d_right_m: float, dt_s: float = 0.0) -> Increment:
        """The increment for wheel travels (m) since the previous record."""
        dpsi = (d_right_m - d_left_m) / self.track_width_m
        return _arc(self, 0.5 * (d_left_m + d_right_m), dpsi, dt_s)


class SpeedYawRate:
    """Forward speed and yaw rate over a time step (a Segway, a robot's /odom twist)."""

    def __init__(self, psi0_rad: float = 0.0) -> None:
        self._psi_rad = psi0_rad

    def push(self, speed_m_s: float, yaw_rate_rad_s: float, dt_s: float) -> Increment:
        """The increment for a speed (m/s) and yaw rate (rad/s) held over `dt_s` (s)."""
        return _arc(self, speed_m_s * dt_s, yaw_rate_rad_s * dt_s, dt_s)


def _arc(src: WheelDistances | SpeedYawRate, ds_m: float, dpsi_rad: float,
         dt_s: float) -> Increment:
    """Travel `ds_m` along the heading at mid-interval (second-order dead reckoning)."""
    mid = src._psi_rad + 0.5 * dpsi_rad
    src._psi_rad += dpsi_rad
    return Increment(dt_s, dpsi_rad, ds_m * math.cos(mid), ds_m * math.sin(mid))


class TravelIntervals:
    """Groups increments into intervals of travel (distance or turn, whichever first).

    interval_m: distance that closes an interval, m (0 = every increment is an interval).
    interval_deg: turn that closes an interval, deg.
    """

    def __init__(self, interval_m: float = 0.3, interval_deg: float = 15.0) -> None:
        if not (interval_m >= 0 and interval_deg > 0):
            raise ValueError("interval_m must be >= 0 and interval_deg > 0")
        self.interval_m = interval_m
        self.interval_rad = math.radians(interval_deg)
        self._t_s = self._dpsi = self._len_m = 0.0
        self._count = 0

    def push(self, inc: Increment, index: int) -> Interval | None:
        """Adds one increment (record `index`); returns an interval when one closes."""
        self._t_s += inc.duration_s
        self._dpsi += inc.dpsi_rad
        self._len_m += inc.length_m
        self._count += 1
        if self._len_m >= self.interval_m or abs(self._dpsi) >= self.interval_rad:
            return self._close(index)
        return None

    def flush(self, index: int) -> Interval | None:
        """Closes the interval in progress (end of a log), if any."""
        return self._close(index) if self._count else None

    def _close(self, index: int) -> Interval:
        out = Interval(index, self._t_s, self._dpsi, self._len_m)
        self._t_s = self._dpsi = self._len_m = 0.0
        self._count = 0
        return out
