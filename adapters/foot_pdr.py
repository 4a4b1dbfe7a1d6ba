"""Foot-mounted IMU pedestrian dead reckoning: IMU samples -> footfalls -> HDE intervals.

`run_pdr` estimates the static gyro bias and the initial tilt from the standstill at the start,
integrates the strapdown equations at the IMU rate with zero-velocity updates in an error-state
Kalman filter during stance, and reports one footfall per stance phase (its last update, when
all of that stance's updates are in). `footfalls_to_intervals` is the paper's virtual gyro
(section 2.4.1); `rebuild_trajectory` chains the (corrected) stride headings back into a path.
Theory and defaults: docs/foot-pdr.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from hde_link.angles import wrap_rad_array
from hde_link.core.types import Interval, real_number
from hde_link.io.imu_csv import ImuRecording

from .stance import (
    attitude_from_gravity,
    closer_than_any_foot_imu,
    initial_standstill,
    runs,
    stance_mask,
)
from .zupt_kernel import zupt_filter

#: The sample step that `PdrSettings.zupt_velocity_std_m_s` is given for (200 Hz), s.
ZUPT_STEP_S = 0.005


@dataclass(frozen=True, slots=True)
class PdrSettings:
    """Settings of the foot PDR; physical units, chosen from gait and sensor physics."""

    bias_max_s: float = 25.0
    """Longest start standstill used for the gyro bias and gravity, s (the paper's T_bias)."""
    still_min_s: float = 0.3
    """Shortest usable standstill at the start, s; less raises ValueError."""
    still_window_s: float = 0.25
    """Window of the standstill's moving standard deviations, s."""
    still_gyro_std_rad_s: float = 0.02
    """Largest gyro standard deviation (norm over axes) that counts as still, rad/s (or twice
    the quietest window's, for a gyro noisier than that, up to three times this)."""
    still_accel_std_m_s2: float = 0.15
    """Largest accelerometer standard deviation (norm over axes) that counts as still, m/s^2
    (or twice the quietest window's, up to three times this)."""
    still_rate_rad_s: float = 0.005
    """Largest difference of a still sample's moving mean gyro rate from the quietest
    window's (norm over axes), rad/s, or four times that window's noise where larger: a
    foot standing on the floor turns less (its mean rate is the gyro bias), a heel lifting
    or a foot settling turns at 0.01-0.1 rad/s with a small spread."""
    stance_window_s: float = 0.1
    """Window of the stance detector, s."""
    stance_gyro_rad_s: float = 1.0
    """Angular rate scale of the stance detector, rad/s (RMS rate tolerated in stance)."""
    stance_accel_m_s2: float = 3.0
    """Specific-force magnitude deviation from g tolerated in stance, m/s^2."""
    stance_min_s: float = 0.05
    """Shortest stance phase, s; shorter ones are neither updated nor footfalls."""
    zupt_fraction: float = 0.5
    """Zero-velocity updates only where the stance test passes with both scales times this
    (0..1]: the stillest part of stance, not heel strike or toe roll."""
    gyro_noise_rad_s_sqrt_hz: float = 0.005
    """Gyro white noise density in the filter, rad/s/sqrt(Hz) (inflated for foot dynamics)."""
    accel_noise_m_s2_sqrt_hz: float = 0.05
    """Accelerometer white noise density in the filter, m/s^2/sqrt(Hz)."""
    zupt_velocity_std_m_s: float = 0.02
    """Standard deviation of the zero-velocity measurement of a sample at 200 Hz, m/s (the
    foot is not quite still); a sample dt apart is updated with the variance times
    ZUPT_STEP_S / dt, so stance weighs the same per second at any sample rate."""
    initial_tilt_std_rad: float = 0.01
    """Initial roll/pitch uncertainty, rad (yaw starts exact: it defines the frame)."""
    min_stride_m: float = 0.1
    """Strides shorter than this keep the previous stride heading (atan2 of ~0 is noise), m."""

    def __post_init__(self) -> None:
        """Every setting a real number of at least _LEAST, except stance_min_s and
        min_stride_m (>= 0) and zupt_fraction (in [_LEAST, 1]), and at most its bound in
        `_MAX` (beyond any gait or sensor; larger numbers overflow the filter). Raises
        ValueError naming the setting."""
        for f in fields(self):
            value, top = real_number(f.name, getattr(self, f.name)), _MAX[f.name]
            if f.name in ("stance_min_s", "min_stride_m"):
                ok, rule = value >= 0, f"a number >= 0 and at most {top:g}"
            elif f.name == "zupt_fraction":
                ok, rule = value >= _LEAST, f"in [{_LEAST:g}, 1]"
            else:
                ok, rule = value >= _LEAST, f"a number >= {_LEAST:g} and at most {top:g}"
            if not (ok and value <= top):
                raise ValueError(f"{f.name}: {getattr(self, f.name)!r} must be {rule}")


#: Smallest value of a PdrSettings field that must be > 0: smaller is no threshold, noise
#: or time a sensor has, and its square (the stance detector's scales) would round to 0.
_LEAST = 1e-9
#: Largest value of each PdrSettings field: times in s (a standstill of ten minutes, a
#: stance of two seconds), rates rad/s, forces m/s^2 (beyond any sensor), lengths m.
_MAX = {"bias_max_s": 600.0, "still_min_s": 60.0, "still_window_s": 10.0,
        "still_gyro_std_rad_s": 10.0, "still_accel_std_m_s2": 50.0, "still_rate_rad_s": 10.0,
        "stance_window_s": 2.0,
        "stance_gyro_rad_s": 100.0, "stance_accel_m_s2": 100.0, "stance_min_s": 2.0,
        "zupt_fraction": 1.0, "gyro_noise_rad_s_sqrt_hz": 10.0,
        "accel_noise_m_s2_sqrt_hz": 100.0, "zupt_velocity_std_m_s": 10.0,
        "initial_tilt_std_rad": math.pi, "min_stride_m": 10.0}
#: Slowest foot IMU the PDR is meant for, Hz (a swing lasts about 0.4 s, the stance
#: window is 0.1 s): a slower recording is replayed with a note.
MIN_FOOT_IMU_HZ = 100.0


DEFAULTS = PdrSettings()
FilterFn = Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class Footfalls:
    """One row per footfall; footfall 0 is the standstill before the first stride.

    stride: stride number (0, 1, ...). sample: IMU sample index of the footfall (the last
    zero-velocity update of its stance phase). t_s: its time, s. x_m, y_m, z_m: foot
    position in the navigation frame (z up, origin at the start), m. yaw_rad: foot
    rotation about the vertical since the start, rad (unwrapped, counter-clockwise
    positive). saturated: IMU samples at clipping since the previous footfall (that stride
    may be wrong). tc_s: its time with the gaps before it closed up (each one ordinary
    step: the time the PDR integrated), s; the strides' durations are taken from it, so a
    gap of an hour is no hour of drift (t_s when not given).
    """

    stride: np.ndarray
    sample: np.ndarray
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    yaw_rad: np.ndarray
    saturated: np.ndarray | None = None
    tc_s: np.ndarray | None = None

    def __post_init__(self) -> None:
        """Checks what the strides are made from: 1-D arrays of one length, strides
        increasing whole numbers, times increasing, positions and yaw finite (saturated:
        zeros when not given). Raises ValueError naming the field."""
        n = len(np.atleast_1d(self.stride))
        if self.saturated is None:
            self.saturated = np.zeros(n, dtype=int)
        if self.tc_s is None:
            self.tc_s = self.t_s
        for name in ("stride", "sample", "t_s", "x_m", "y_m", "z_m", "yaw_rad", "saturated",
                     "tc_s"):
            a = np.asarray(getattr(self, name))
            if a.ndim != 1 or len(a) != n or a.dtype.kind not in "fiub":
                raise ValueError(f"{name}: {a.ndim}-D {a.dtype} of {a.size}: must be {n} real "
                                 "numbers, one per footfall")
            if not np.isfinite(a).all():
                raise ValueError(f"{name}: not finite at footfall {int(np.argmin(np.isfinite(a)))}")
            setattr(self, name, a)
        for name in ("stride", "t_s", "tc_s"):
            if not (np.diff(getattr(self, name)) > 0).all():
                raise ValueError(f"{name}: must increase from footfall to footfall")
        if self.stride.dtype.kind not in "iu":
            raise ValueError(f"stride: whole numbers, got {self.stride.dtype}")

    def __len__(self) -> int:
        return len(self.stride)


@dataclass
class PdrResult:
    """Footfalls plus the per-sample track and what the start standstill gave."""

    footfalls: Footfalls
    pos_m: np.ndarray
    yaw_rad: np.ndarray
    stance: np.ndarray
    zupt: np.ndarray
    gyro_bias_rad_s: np.ndarray
    g_m_s2: float
    still_samples: int
    gaps_closed: int = 0
    """Steps longer than the recording's max_gap_s, each integrated as one ordinary step."""
    gap_time_lost_s: float = 0.0
    """The time those gaps held beyond one ordinary step each, s (motion in it is lost)."""


def run_pdr(rec: ImuRecording, settings: PdrSettings = DEFAULTS,
            filter_fn: FilterFn = zupt_filter) -> PdrResult:
    """Dead-reckon a foot IMU recording into footfalls.

    filter_fn: the per-sample filter (the compiled kernel; the NumPy twin for benchmarks).
    Raises ValueError when the recording has no standstill at the start.
    """
    s = settings
    t_read = rec.t_s
    t, gaps, lost_s = _closed_up(t_read, rec.max_gap_s)
    stance, zupt = stance_mask(t, rec.gyro_rad_s, rec.accel_m_s2, s.stance_window_s,
                               s.stance_gyro_rad_s, s.stance_accel_m_s2, s.stance_min_s,
                               s.zupt_fraction)
    try:
        still = initial_standstill(t, rec.gyro_rad_s, rec.accel_m_s2, stance, s.still_window_s,
                                   s.still_gyro_std_rad_s, s.still_accel_std_m_s2,
                                   s.still_rate_rad_s, s.bias_max_s, s.still_min_s)
    except ValueError as exc:
        raise ValueError(f"{exc}{unit_hint(t_read, rec.gyro_rad_s, rec.accel_m_s2)}") from None
    bias, g, q0, p0 = start_state(s, rec.gyro_rad_s, rec.accel_m_s2, still)
    pos, _vel, yaw = filter_fn(
        t, np.ascontiguousarray(rec.gyro_rad_s - bias), np.ascontiguousarray(rec.accel_m_s2),
        zupt, q0, g, p0, *noise_variances(s))
    yaw = np.unwrap(yaw)
    ends = _last_zupt_per_stance(stance, zupt)
    sat = np.add.reduceat(rec.saturated.astype(int), np.r_[0, ends[:-1] + 1]) if len(ends) else \
        np.zeros(0, dtype=int)
    ff = Footfalls(stride=np.arange(len(ends)), sample=ends, t_s=t_read[ends],
                   x_m=pos[ends, 0], y_m=pos[ends, 1], z_m=pos[ends, 2], yaw_rad=yaw[ends],
                   saturated=sat, tc_s=t[ends])
    return PdrResult(ff, pos, yaw, stance, zupt, bias, g, len(still), gaps, lost_s)


def start_state(s: PdrSettings, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
                still: np.ndarray) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """What the still samples at the start give the filter: (gyro bias rad/s (3,), g m/s^2,
    attitude quaternion q0, diagonal of the initial error covariance (9,))."""
    f0 = accel_m_s2[still].mean(axis=0)
    p0 = np.array([s.initial_tilt_std_rad**2] * 2 + [0.0] + [1e-6] * 3 + [0.0] * 3)
    return (gyro_rad_s[still].mean(axis=0), float(np.linalg.norm(f0)),
            attitude_from_gravity(f0), p0)


def noise_variances(s: PdrSettings) -> tuple[float, float, float]:
    """The filter's gyro and accelerometer noise densities squared (rad^2/s, m^2/s^3) and
    zero-velocity measurement variance times the sample step it is set for (m^2/s)."""
    return (s.gyro_noise_rad_s_sqrt_hz**2, s.accel_noise_m_s2_sqrt_hz**2,
            s.zupt_velocity_std_m_s**2 * ZUPT_STEP_S)


def unit_hint(t_s: np.ndarray, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray) -> str:
    """A likely unit mistake, read from the first half second, for the no-standstill error
    (a foot standing still reads about 9.8 m/s^2 and well under 0.5 rad/s); "" if none."""
    step_s = float(np.median(np.diff(t_s)))
    if closer_than_any_foot_imu(step_s) or step_s > 0.1:
        return (f"; the samples are {step_s:.3g} s apart: are the times in other units "
                "(--time-unit s, ms or us)?")
    first = t_s - t_s[0] <= 0.5
    force = float(np.median(np.linalg.norm(accel_m_s2[first], axis=1)))
    rate = float(np.median(np.linalg.norm(gyro_rad_s[first], axis=1)))
    if 0.7 < force < 1.3:
        return (f"; the accelerometer reads {force:.2f} at the start: in g "
                "(--accel-unit g)?")
    if 70.0 < force < 130.0:
        return (f"; the accelerometer reads {force:.0f} m/s^2 at the start: already in m/s^2 "
                "(--accel-unit m/s2)?")
    if 7.0 < force < 13.0 and rate > 0.2:  # a still foot: a bias of 0.001-0.05 rad/s
        return (f"; the gyro reads {rate:.2f} rad/s while the accelerometer stands still: in "
                "deg/s (--gyro-unit deg/s)?")
    if not 7.0 < force < 13.0:
        return (f"; the accelerometer reads {force:.3g} m/s^2 at the start, where a foot "
                "standing still reads about 9.8: are its columns the accelerometer's "
                "(--column-map)?")
    return ""


def _closed_up(t_s: np.ndarray, max_gap_s: float) -> tuple[np.ndarray, int, float]:
    """Sample times with every step longer than `max_gap_s` (a gap) made one median step,
    for the filter and the detectors (integrating over a gap would invent motion from the
    samples at its ends); also the number of gaps and the time they lost, s."""
    dt = np.diff(t_s)
    gap = dt > max_gap_s
    if not gap.any():
        return t_s, 0, 0.0
    step = float(np.median(dt[~gap])) if not gap.all() else max_gap_s
    lost_s = float((dt[gap] - step).sum())
    return t_s[0] + np.r_[0.0, np.cumsum(np.where(gap, step, dt))], int(gap.sum()), lost_s


def _last_zupt_per_stance(stance: np.ndarray, zupt: np.ndarray) -> np.ndarray:
    """Index of the last zero-velocity update in every stance phase."""
    starts, ends = runs(stance)
    return np.array([s + int(np.flatnonzero(zupt[s:e])[-1]) for s, e in
                     zip(starts, ends, strict=True)], dtype=int)


def stride_geometry(footfalls: Footfalls, min_stride_m: float = DEFAULTS.min_stride_m
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per stride i = 1..n: (heading psi_i rad unwrapped, length L_i m, duration T_i s, from
    the closed-up times `tc_s`).

    psi_i = atan2 of the horizontal displacement from footfall i-1 to i; a stride shorter than
    min_stride_m keeps the previous heading (short strides before the first long one take
    its heading).
    """
    dx, dy = np.diff(footfalls.x_m), np.diff(footfalls.y_m)
    length = np.hypot(dx, dy)
    raw = np.arctan2(dy, dx)
    psi = np.empty_like(raw)
    long = np.flatnonzero(length >= min_stride_m)
    prev = raw[long[0]] if len(long) else 0.0
    for i, (h, L) in enumerate(zip(raw, length, strict=True)):
        prev = h if min_stride_m <= L else prev
        psi[i] = prev
    return np.unwrap(psi), length, np.diff(footfalls.tc_s)


def footfalls_to_intervals(footfalls: Footfalls, min_stride_m: float = DEFAULTS.min_stride_m
                           ) -> tuple[list[Interval], float]:
    """The virtual gyro: one Interval per stride, and the starting heading psi_0, rad.

    psi_0 is the heading of stride 1; interval i (index = stride i, i = 1..n) has
    dpsi_rad = wrap(psi_i - psi_{i-1}) (0 for stride 1), duration_s = T_i and
    length_m = L_i, so psi_0 + cumsum(dpsi) gives back psi_i. Fewer than 2 footfalls give
    ([], 0.0).
    """
    if len(footfalls) < 2:
        return [], 0.0
    psi, length, dur = stride_geometry(footfalls, min_stride_m)
    dpsi = np.diff(psi, prepend=psi[0])
    dpsi = wrap_rad_array(dpsi)
    return [Interval(int(footfalls.stride[i + 1]), float(dur[i]), float(dpsi[i]),
                     float(length[i])) for i in range(len(psi))], float(psi[0])


def rebuild_trajectory(footfalls: Footfalls, stride_headings_rad: np.ndarray | list[float]
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Footfall positions (x_m, y_m) from stride lengths and headings (paper eq. 15).

    x_i = x_{i-1} + L_i cos psi_i, y_i = y_{i-1} + L_i sin psi_i, from footfall 0's position;
    stride_headings_rad holds psi_1..psi_n (one per interval). Raises ValueError on a length
    mismatch.
    """
    length = np.hypot(np.diff(footfalls.x_m), np.diff(footfalls.y_m))
    return dead_reckon(length, stride_headings_rad, footfalls.x_m[0], footfalls.y_m[0])


def dead_reckon(length_m: np.ndarray, heading_rad: np.ndarray | list[float], x0_m: float = 0.0,
                y0_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Positions (x_m, y_m) at the start and after each step of length L_i along heading
    psi_i (eq. 15): one more than the steps. Raises ValueError on a length mismatch."""
    h = np.asarray(heading_rad, dtype=float)
    if h.ndim != 1 or np.shape(length_m) != h.shape:
        raise ValueError(f"{h.size} headings for {np.size(length_m)} strides (one per "
                         f"stride, 1-D; shapes {h.shape} and {np.shape(length_m)})")
    x = x0_m + np.concatenate([[0.0], np.cumsum(length_m * np.cos(h))])
    y = y0_m + np.concatenate([[0.0], np.cumsum(length_m * np.sin(h))])
    return x, y
