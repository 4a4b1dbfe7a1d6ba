"""Wheeled movers: a differential-drive robot (turns in place at corners) and a Segway-like
vehicle (faster, rounds corners), with wheel encoders and a z gyro.

`drive(legs, ...)` gives the true motion at the odometry rate; `wheel_odometry(...)` what the
encoders and gyro report and the raw odometry pose integrated from them (starting at 0 0 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hde_link.sitl.behaviour import Leg
from hde_link.sitl.errors import G_M_S2, GyroErrors
from hde_link.sitl.geometry import fillet
from hde_link.sitl.presets import OdometryParams


@dataclass(frozen=True)
class Drive:
    """How a wheeled mover moves: speeds in m/s and rad/s, lateral acceleration in m/s^2."""

    speed_m_s: float = 0.5
    turn_rate_rad_s: float = 0.6
    #: turn in place at corners (robot) or round them (Segway-like, with this radius, m)
    corner_radius_m: float = 0.0
    max_lateral_m_s2: float = 1.0
    #: sideways wander within the lane on a straight stretch, m (1 sigma): a base follows
    #: its corridor, not the plan's line. With the correlation length below, the office
    #: robots' straight windows of 2, 4 and 12 m run 3.3, 2.4 and 1.3 deg off the corridor
    #: (robust spread), as the aces robot's reference does (3.1, 2.3, 1.4; intel's 5.4, 4.3,
    #: 1.9: docs/sitl.md, "The robot's lane"); 0: on the plan's line
    wander_m: float = 0.25
    #: distance over which the wander stays correlated, m
    wander_length_m: float = 12.0


@dataclass
class Motion:
    """True motion sampled at the odometry rate (world frame)."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray  # unwrapped
    v_m_s: np.ndarray  # speed over the step ending at each sample
    w_rad_s: np.ndarray  # yaw rate over the step ending at each sample


#: The largest turn a Segway-like mover makes while moving, rad: the steps of a rounded
#: corner (`fillet`: a quarter turn in 8) are far below it; a larger turn (a U-turn, a
#: corner at the start of a leg, which is not rounded) is made on the spot.
MAX_MOVING_TURN_RAD = math.radians(45.0)


#: spacing of the wander's knots along a straight stretch, m: the path between them is a
#: smooth curve (a base steers, it does not jitter)
WANDER_KNOT_M = 2.0
#: the wander keeps the base this far from the corridor's walls, m (half a base's width)
WANDER_MARGIN_M = 0.45


def lane_steps(length_m: float, n: int, drv: Drive, width_m: float,
               rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
    """(distance, rotation) of the n steps along a straight stretch of `length_m` in a
    corridor `width_m` wide: on its line without `rng` or wander, else wandering sideways
    (drv.wander_m, an AR(1) at knots WANDER_KNOT_M apart, joined smoothly) and back onto
    the line at both ends, heading along it there."""
    if rng is None or drv.wander_m <= 0.0 or length_m < 2.0 * WANDER_KNOT_M:
        return np.full(n, length_m / n), np.zeros(n)
    knots = max(2, round(length_m / WANDER_KNOT_M))
    phi = math.exp(-length_m / knots / drv.wander_length_m)
    half_m = max(0.5 * width_m - WANDER_MARGIN_M, 0.0)
    lat = np.zeros(knots + 1)
    for k in range(1, knots):
        lat[k] = np.clip(phi * lat[k - 1] + rng.normal(0.0, drv.wander_m * math.sqrt(
            1.0 - phi * phi)), -half_m, half_m)
    # Catmull-Rom: each knot's slope from its neighbours', none at the ends
    slope = np.zeros(knots + 1)
    slope[1:-1] = 0.5 * (lat[2:] - lat[:-2])
    u = np.linspace(0.0, knots, n + 1)
    k = np.minimum(u.astype(int), knots - 1)
    f = u - k
    y = ((2 * f**3 - 3 * f**2 + 1) * lat[k] + (f**3 - 2 * f**2 + f) * slope[k]
         + (-2 * f**3 + 3 * f**2) * lat[k + 1] + (f**3 - f**2) * slope[k + 1])
    dy, dx = np.diff(y), length_m / n
    heading = np.arctan2(dy, dx)
    # each step turns to its chord; the last one back onto the line
    turn = np.diff(heading, prepend=0.0)
    turn[-1] -= heading[-1]
    return np.hypot(dx, dy), turn


def _profile(legs: list[Leg], drv: Drive, dt: float,
             rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Per-step (distance, rotation) arrays and the start heading; with `rng`, a wander
    within the lane on each straight stretch of a corridor (`lane_steps`)."""
    ds, dth = [np.zeros(1)], [np.zeros(1)]
    heading: float | None = None
    first: float | None = None
    for leg in legs:
        if leg.kind == "stand":
            n = max(1, round(leg.duration_s / dt))
            ds.append(np.zeros(n))
            dth.append(np.zeros(n))
            continue
        pts = fillet(leg.points_m, drv.corner_radius_m, per_arc=8) if drv.corner_radius_m \
            else leg.points_m
        # the width of each segment (a room's legs have none); a rounded path's segments
        # are not the plan's: the leg's narrowest width for all of them
        widths = leg.widths_m if len(leg.widths_m) == len(pts) - 1 else \
            [min(leg.widths_m, default=0.0)] * (len(pts) - 1)
        segs = []  # (length, turn before it, width)
        for a, b, width_m in zip(pts[:-1], pts[1:], widths, strict=True):
            length = math.dist(a, b)
            if length < 1e-6:
                continue
            h = math.atan2(b[1] - a[1], b[0] - a[0])
            if heading is None:
                heading = first = h
            turn = math.remainder(h - heading, math.tau)
            heading += turn
            if segs and abs(turn) <= 1e-6:  # on along the same line: one straight stretch
                segs[-1] = (segs[-1][0] + length, segs[-1][1], min(segs[-1][2], width_m))
            else:
                segs.append((length, turn, width_m))
        if drv.corner_radius_m:
            _rounded(segs, drv, dt, ds, dth, rng)
            continue
        for length, turn, width_m in segs:  # turn in place first
            if abs(turn) > 1e-6:
                _on_the_spot(turn, drv, dt, ds, dth)
            n = max(1, math.ceil(length / (drv.speed_m_s * dt)))
            step_m, step_rad = lane_steps(length, n, drv, width_m, rng)
            ds.append(step_m)
            dth.append(step_rad)
    if first is None:
        raise ValueError("the behaviour produced no driving")
    return np.concatenate(ds), np.concatenate(dth), first


def _on_the_spot(turn: float, drv: Drive, dt: float, ds: list[np.ndarray],
                 dth: list[np.ndarray]) -> None:
    """A turn of `turn` rad on the spot, at drv.turn_rate_rad_s."""
    n = max(1, math.ceil(abs(turn) / (drv.turn_rate_rad_s * dt)))
    ds.append(np.zeros(n))
    dth.append(np.full(n, turn / n))


def _rounded(segs: list[tuple[float, float, float]], drv: Drive, dt: float,
             ds: list[np.ndarray], dth: list[np.ndarray],
             rng: np.random.Generator | None) -> None:
    """A Segway-like mover along one leg's segments (length, turn before it, width): a turn up to
    MAX_MOVING_TURN_RAD is made while moving, over the last half of the segment before it
    and the first half of the one after it (at most), half on each, so that the path keeps
    to the segments' line; at the start of the leg, or larger, on the spot. Slower where
    it turns: lateral acceleration at most max_lateral_m_s2. Between the turns it wanders
    within the lane as `lane_steps`."""
    moving = [k > 0 and abs(t) <= MAX_MOVING_TURN_RAD for k, (_, t, _) in enumerate(segs)]
    half = [0.5 * min(segs[k - 1][0], segs[k][0]) if moving[k] else 0.0
            for k in range(len(segs))] + [0.0]
    for k, (length, turn, width_m) in enumerate(segs):
        if not moving[k] and abs(turn) > 1e-6:
            _on_the_spot(turn, drv, dt, ds, dth)
        after = 0.5 * segs[k + 1][1] if k + 1 < len(segs) and moving[k + 1] else 0.0
        for part_m, part_rad in ((half[k], 0.5 * turn if moving[k] else 0.0),
                                 (length - half[k] - half[k + 1], 0.0),
                                 (half[k + 1], after)):
            if part_m < 1e-9:
                continue
            v = drv.speed_m_s
            if abs(part_rad) > 1e-9:
                v = min(v, math.sqrt(drv.max_lateral_m_s2 * part_m / abs(part_rad)))
            n = max(1, math.ceil(part_m / (v * dt)))
            if part_rad == 0.0:
                step_m, step_rad = lane_steps(part_m, n, drv, width_m, rng)
                ds.append(step_m)
                dth.append(step_rad)
            else:
                ds.append(np.full(n, part_m / n))
                dth.append(np.full(n, part_rad / n))


def drive(legs: list[Leg], drv: Drive, rate_hz: float, t0_s: float = 0.0,
          hold_s: float = 0.0, rng: np.random.Generator | None = None) -> Motion:
    """True motion along the legs, after `hold_s` of standing still at the start; with
    `rng`, wandering within the lane on straight stretches (Drive.wander_m)."""
    dt = 1.0 / rate_hz
    ds, dth, h_first = _profile(legs, drv, dt, rng)
    hold = np.zeros(max(0, round(hold_s / dt)))
    ds, dth = np.concatenate([hold, ds]), np.concatenate([hold, dth])
    first = legs[0].points_m[0]
    th = h_first + np.cumsum(dth)
    mid = th - dth / 2
    x = first[0] + np.cumsum(ds * np.cos(mid))
    y = first[1] + np.cumsum(ds * np.sin(mid))
    t = t0_s + dt * np.arange(len(ds))
    return Motion(t, x, y, th, ds / dt, dth / dt)


@dataclass
class OdometryLog:
    """What a wheeled base reports: raw pose (from 0 0 0), speeds, and the z gyro."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray
    tv_m_s: np.ndarray
    rv_rad_s: np.ndarray
    gyro_z_rad_s: np.ndarray


def _quantise(d: np.ndarray, ticks_per_m: float) -> np.ndarray:
    if ticks_per_m <= 0:
        return d
    return np.diff(np.floor(np.cumsum(d) * ticks_per_m), prepend=0.0) / ticks_per_m


def wheel_odometry(m: Motion, p: OdometryParams, gyro: GyroErrors, rng: np.random.Generator,
                   heading_from_gyro: bool = False) -> OdometryLog:
    """Encoders with radius, track-width and slip errors; the pose integrated with the
    nominal geometry (or, for a Segway-like base, heading from the gyro)."""
    dt = float(m.t_s[1] - m.t_s[0])
    ds, dth = m.v_m_s * dt, m.w_rad_s * dt
    b_true = p.track_width_m * (1 + rng.standard_normal() * p.track_width_err)
    r_l, r_r = 1 + rng.standard_normal(2) * p.wheel_radius_err
    turn_gain = 1 + abs(rng.standard_normal()) * p.turn_slip  # scrub: wheels report more turn
    half = dth * b_true / 2 * turn_gain
    dl, dr = ds - half, ds + half

    def wheel(d: np.ndarray, r: float) -> np.ndarray:
        slip = rng.standard_normal(len(d)) * p.slip_noise * np.sqrt(np.abs(d) * 1.0)
        return _quantise(d / r + slip * np.sign(d), p.ticks_per_m)

    ml, mr = wheel(dl, r_l), wheel(dr, r_r)
    d_meas = (ml + mr) / 2
    spec = np.zeros((len(ds), 3))
    spec[:, 2] = G_M_S2
    rates = np.zeros((len(ds), 3))
    rates[:, 2] = m.w_rad_s
    gz = m.w_rad_s + gyro.rate_error_rad_s(m.t_s, rates, spec)[:, 2]
    if heading_from_gyro:  # the base removes the bias it saw while standing at the start
        moving = np.flatnonzero((ds != 0) | (dth != 0))
        still = int(moving[0]) if len(moving) else len(ds)
        bias = float(np.mean(gz[:still])) if still >= 10 else 0.0
        dth_meas = (gz - bias) * dt
    else:
        dth_meas = (mr - ml) / p.track_width_m
    th = np.cumsum(dth_meas) - dth_meas[0]
    mid = th - dth_meas / 2
    x = np.cumsum(d_meas * np.cos(mid))
    y = np.cumsum(d_meas * np.sin(mid))
    return OdometryLog(m.t_s, x - x[0], y - y[0], th, d_meas / dt, dth_meas / dt, gz)
