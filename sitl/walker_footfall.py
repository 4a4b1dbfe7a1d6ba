"""A walker at footfall level: true footfalls of the instrumented foot from the legs of a
behaviour, and the virtual gyro (measured stride-heading change per footfall interval).

One footfall = two steps (only one foot carries the IMU): ~1.4 m and ~1.1 s when walking.
Footfall 0 is the standstill at the end of the initial `bias_time_s` of standing still.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hde_link.sitl.behaviour import Leg
from hde_link.sitl.errors import GyroErrors
from hde_link.sitl.geometry import fillet
from hde_link.sitl.presets import ImuParams


@dataclass(frozen=True)
class Gait:
    """Stride statistics (one stride = footfall to footfall of the instrumented foot)."""

    stride_m: float = 1.40
    stride_sd_m: float = 0.04
    stride_s: float = 1.10
    stride_sd_s: float = 0.03
    room_stride_m: tuple[float, float] = (0.3, 0.9)
    room_stride_s: tuple[float, float] = (0.9, 1.5)
    #: lateral sway of the foot per footfall, m (1-sigma)
    sway_m: float = 0.03
    #: random lateral wandering within the corridor, m per footfall (1-sigma of an AR(1))
    wander_m: float = 0.05
    #: keep this far from the corridor's edge, m
    edge_margin_m: float = 0.45
    #: effective rectified foot acceleration of a normal stride, g (scales g-sensitivity)
    gait_g: float = 0.3
    #: fillet radius used to cut corners, m
    corner_radius_m: float = 0.8


@dataclass
class Footfalls:
    """Ground truth per footfall (n+1 entries, 0 = standstill) and per interval (n)."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    walking_s: np.ndarray
    gait_g: np.ndarray
    kind: list[str]

    @property
    def heading_rad(self) -> np.ndarray:
        """True stride heading per interval, unwrapped, rad (n)."""
        return np.unwrap(np.arctan2(np.diff(self.y_m), np.diff(self.x_m)))

    @property
    def length_m(self) -> np.ndarray:
        return np.hypot(np.diff(self.x_m), np.diff(self.y_m))


def _resample(pts: list[tuple[float, float]], s: np.ndarray) -> tuple[np.ndarray, ...]:
    p = np.asarray(pts, float)
    seg = np.hypot(*np.diff(p, axis=0).T)
    keep = np.concatenate([[True], seg > 1e-9])
    p = p[keep]
    cum = np.concatenate([[0.0], np.cumsum(seg[seg > 1e-9])])
    x, y = np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(p) - 2)
    h = np.arctan2(p[i + 1, 1] - p[i, 1], p[i + 1, 0] - p[i, 0])
    return x, y, h, cum


def _half_width(cum: np.ndarray, widths: list[float], s: float) -> float:
    """Half the narrowest width within 1.5 m of arc length s along the original polyline."""
    lo = int(np.searchsorted(cum, s - 1.5, side="right")) - 1
    hi = int(np.searchsorted(cum, s + 1.5, side="left"))
    lo, hi = max(lo, 0), min(max(hi, lo + 1), len(widths))
    return min(widths[lo:hi]) / 2 if widths else 0.5


def footfalls_from_legs(legs: list[Leg], gait: Gait, rng: np.random.Generator,
                        bias_time_s: float) -> Footfalls:
    """True footfalls along the legs. Raises ValueError if there is no walking at all."""
    x, y, t = [legs[0].points_m[0][0]], [legs[0].points_m[0][1]], [bias_time_s]
    walking, ggs, kinds = [], [], []
    pending_stand, offset = 0.0, 0.0
    for leg in legs:
        if leg.kind == "stand":
            pending_stand += leg.duration_s
            continue
        room = leg.kind == "room"
        pts = fillet(leg.points_m, 0.3 if room else gait.corner_radius_m)
        total = float(np.sum(np.hypot(*np.diff(np.asarray(pts, float), axis=0).T)))
        if total < 1e-6:
            continue
        s_list, s = [], 0.0
        while True:
            step = rng.uniform(*gait.room_stride_m) if room else \
                rng.normal(gait.stride_m, gait.stride_sd_m)
            if s + step >= total - 0.3 * step:
                s_list.append(total)
                break
            s += step
            s_list.append(s)
        sx, sy, sh, _ = _resample(pts, np.asarray(s_list))
        orig = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(
            np.asarray(leg.points_m, float), axis=0).T))])
        for k in range(len(s_list)):
            if room:
                lat = 0.0
            else:
                half = _half_width(orig, leg.widths_m, s_list[k] * orig[-1] / total) \
                    - gait.edge_margin_m
                half = max(half, 0.0)
                offset = float(np.clip(0.9 * offset + rng.normal(0, gait.wander_m), -half, half))
                lat = offset if k < len(s_list) - 1 else offset * 0.5
            lat += rng.normal(0, gait.sway_m)
            x.append(sx[k] - lat * math.sin(sh[k]))
            y.append(sy[k] + lat * math.cos(sh[k]))
            dur = rng.uniform(*gait.room_stride_s) if room else \
                rng.normal(gait.stride_s, gait.stride_sd_s)
            t.append(t[-1] + dur + pending_stand)
            pending_stand = 0.0
            step_m = math.hypot(x[-1] - x[-2], y[-1] - y[-2])
            walking.append(dur)
            ggs.append(gait.gait_g * (step_m / gait.stride_m) ** 2 * (gait.stride_s / dur) ** 2)
            kinds.append(leg.kind)
    if not walking:
        raise ValueError("the behaviour produced no walking")
    return Footfalls(np.asarray(t), np.asarray(x), np.asarray(y), np.asarray(walking),
                     np.asarray(ggs), kinds)


@dataclass
class VirtualGyro:
    """Measured intervals: dpsi_rad (n), length_m (n), and the initial heading psi0_rad."""

    dpsi_rad: np.ndarray
    length_m: np.ndarray
    psi0_rad: float


def virtual_gyro(ff: Footfalls, params: ImuParams, errors: GyroErrors,
                 rng: np.random.Generator, bias_time_s: float) -> VirtualGyro:
    """The PDR's stride-heading changes with the gyro's errors integrated over each interval.

    psi0 is the true heading of the first stride (the paper's initial straight steps define
    the frame); dpsi of interval 1 is therefore 0 plus errors.
    """
    psi = ff.heading_rad
    dpsi_true = np.diff(psi, prepend=psi[0])
    err = errors.interval_error_rad(ff.t_s, dpsi_true, ff.walking_s, ff.gait_g, bias_time_s)
    noise = rng.standard_normal(len(psi) + 1) * math.radians(params.stride_heading_noise_deg)
    dpsi = dpsi_true + err + np.diff(noise)
    scale = 1.0 + rng.standard_normal() * params.stride_length_scale
    length = ff.length_m * scale + rng.standard_normal(len(psi)) * params.stride_length_noise_m
    return VirtualGyro(dpsi, np.maximum(length, 0.0), float(psi[0]))
