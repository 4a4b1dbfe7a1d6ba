"""Samples as they would arrive from the device, in time order, for live links.

`stream(scenario)` yields typed, timestamped samples: `ImuSample` (foot IMU), `FootfallSample`
(a PDR that reports strides), `WheelSample` (encoders and z gyro of a wheeled base) and
`YawRateSample` (speed and yaw rate, Segway-like). Time is the simulated time, s; nothing
here sleeps or opens sockets (a link paces the samples itself if it wants real time).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from hde_link.sitl.scenario import Scenario
from hde_link.sitl.simulation import Recording, simulate


@dataclass(frozen=True, slots=True)
class ImuSample:
    t_s: float
    gyro_rad_s: tuple[float, float, float]
    accel_m_s2: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class FootfallSample:
    """One stride of a footfall-level PDR: heading change and length since the last one."""

    t_s: float
    index: int
    duration_s: float
    dpsi_rad: float
    length_m: float


@dataclass(frozen=True, slots=True)
class WheelSample:
    """Wheel travel since the previous sample (m), the z gyro (rad/s), and the raw pose."""

    t_s: float
    left_m: float
    right_m: float
    gyro_z_rad_s: float
    x_m: float
    y_m: float
    theta_rad: float


@dataclass(frozen=True, slots=True)
class YawRateSample:
    """Speed and yaw rate as a Segway-like base reports them: the rates its own heading (the
    ODOM log's) is integrated from, its gyro's bias seen while standing at the start
    removed."""

    t_s: float
    speed_m_s: float
    yaw_rate_rad_s: float


Sample = ImuSample | FootfallSample | WheelSample | YawRateSample


def wheel_columns(rec: Recording) -> tuple[str, np.ndarray, np.ndarray]:
    """What a wheeled base reports at each ODOM line, as the replay's wheel-odometry CSV
    layouts have it: ("wheels", left_m, right_m: each wheel's travel since the line before,
    from the encoders, at the base's nominal track width) or, for a base whose heading
    comes from its gyro (a Segway-like one; `heading = "gyro"`), ("speed-yaw", speed_m_s,
    yaw_rate_rad_s: the rates its heading is integrated from)."""
    od = rec.odometry
    assert od is not None
    if rec.scenario.heading == "gyro":
        return "speed-yaw", od.tv_m_s, od.rv_rad_s
    dt = float(od.t_s[1] - od.t_s[0]) if len(od.t_s) > 1 else 0.0
    b = rec.scenario.odometry.track_width_m
    ds, dth = od.tv_m_s * dt, od.rv_rad_s * dt
    return "wheels", ds - dth * b / 2, ds + dth * b / 2


def _wheels(rec: Recording) -> Iterator[Sample]:
    od = rec.odometry
    assert od is not None
    layout, first, second = wheel_columns(rec)
    for i in range(len(od.t_s)):
        t = float(od.t_s[i])
        if layout == "speed-yaw":
            yield YawRateSample(t, float(first[i]), float(second[i]))
        else:
            yield WheelSample(t, float(first[i]), float(second[i]), float(od.gyro_z_rad_s[i]),
                              float(od.x_m[i]), float(od.y_m[i]), float(od.theta_rad[i]))


def samples(rec: Recording) -> Iterator[Sample]:
    """The samples of a recording, in arrival order."""
    if rec.imu is not None:
        imu = rec.imu
        for t, g, a in zip(imu.t_s, imu.gyro_rad_s, imu.accel_m_s2, strict=True):
            yield ImuSample(float(t), (float(g[0]), float(g[1]), float(g[2])),
                            (float(a[0]), float(a[1]), float(a[2])))
    elif rec.virtual is not None:
        ff, vg = rec.footfalls, rec.virtual
        assert ff is not None
        dur = np.diff(ff.t_s)
        for i in range(len(vg.dpsi_rad)):
            yield FootfallSample(float(ff.t_s[i + 1]), i + 1, float(dur[i]),
                                 float(vg.dpsi_rad[i]), float(vg.length_m[i]))
    else:
        yield from _wheels(rec)


def stream(scenario: Scenario | str | Path) -> Iterator[Sample]:
    """Simulate `scenario` (object, name or path) and yield its samples in time order.

    Raises:
        ValueError: a bad scenario (raised on the first `next()`).
    """
    yield from samples(simulate(scenario))
