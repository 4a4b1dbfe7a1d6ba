"""Make a good recording look like a poor gyro: add a wandering bias about the vertical."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hde_link.io.imu_csv import ImuRecording

DEFAULT_CORRELATION_S = 300.0
VERTICAL_WINDOW_S = 1.0
MOVE_RAD_S = 1.0
# 10 deg/s: a gyro whose bias wanders more is broken, not poor (MEMS: 1 to 100 deg/h).
MAX_DRIFT_DEG_H = 36000.0


def inject_gyro_drift(rec: ImuRecording, drift_deg_h: float, seed: int | None = 0,
                      correlation_s: float = DEFAULT_CORRELATION_S) -> ImuRecording:
    """A copy of rec with a MEMS-like bias drift added to the gyro.

    Model: b(t) = b_on + s sigma [t >= t_move] + x(t), along a fixed sensor axis u (the
    direction of gravity in the sensor frame averaged over the first VERTICAL_WINDOW_S s:
    the axis that is vertical while the foot stands, so the bias mainly turns the heading; it
    stays fixed to the sensor during the swing, as a real gyro's bias does). sigma =
    drift_deg_h deg/h.
    - b_on ~ N(0, sigma): turn-on bias, constant, so the PDR's static bias estimate removes it.
    - s sigma, s = +-1 at random, from t_move (the first sample with |w| > MOVE_RAD_S): the
      bias shift that the walk's accelerations cause (g-sensitivity), which no standstill
      sees; it makes the heading drift at drift_deg_h deg/h on average.
    - x: first-order Gauss-Markov wander, standard deviation sigma, correlation time
      correlation_s, x(0) ~ N(0, sigma), sampled exactly at the recording's time steps:
      x_k = a x_{k-1} + sigma sqrt(1 - a^2) n_k, a = exp(-dt / correlation_s).
    seed: seed of the numpy Generator (same seed, same drift), None = fresh entropy.
    drift_deg_h = 0 returns an unchanged copy. Raises ValueError unless 0 <= drift_deg_h <=
    MAX_DRIFT_DEG_H, correlation_s is finite and > 0, and seed is None or >= 0.
    """
    if not 0 <= drift_deg_h <= MAX_DRIFT_DEG_H:
        raise ValueError(f"drift_deg_h: {drift_deg_h!r} must be between 0 and "
                         f"{MAX_DRIFT_DEG_H:g} deg/h")
    if not (math.isfinite(correlation_s) and correlation_s > 0):
        raise ValueError(f"correlation_s: {correlation_s!r} must be a finite number > 0")
    if seed is not None and seed < 0:
        raise ValueError(f"seed: {seed!r} must be a whole number >= 0")
    sigma = np.radians(drift_deg_h) / 3600.0
    rng = np.random.default_rng(seed)
    t = rec.t_s
    a = np.exp(-np.diff(t) / correlation_s)
    x = np.empty(len(t))
    x[0] = rng.normal(0.0, sigma)
    noise = rng.normal(0.0, 1.0, len(t) - 1) * sigma * np.sqrt(1.0 - a * a)
    for k in range(1, len(t)):
        x[k] = a[k - 1] * x[k - 1] + noise[k - 1]
    moving = np.flatnonzero(np.linalg.norm(rec.gyro_rad_s, axis=1) > MOVE_RAD_S)
    shift = np.zeros(len(t))
    shift[moving[0] if len(moving) else len(t):] = sigma * rng.choice([-1.0, 1.0])
    bias = rng.normal(0.0, sigma) + shift + x
    u = rec.accel_m_s2[t - t[0] <= VERTICAL_WINDOW_S].mean(axis=0)
    u = u / np.linalg.norm(u)
    repairs = dict(rec.repairs)
    return dataclasses.replace(rec, gyro_rad_s=rec.gyro_rad_s + bias[:, None] * u,
                               repairs=repairs, saturated=rec.saturated.copy(),
                               source=f"{rec.source} + gyro drift {drift_deg_h} deg/h "
                                      f"(seed {seed})")
