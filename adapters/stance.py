"""Stance (zero-velocity) detection, the standstill at the start, and attitude from gravity.

Windows are in seconds and thresholds in physical units, so one setting serves any sample
rate; see docs/foot-pdr.md for the detector's form.
"""

from __future__ import annotations

import numpy as np

G_NOMINAL_M_S2 = 9.80665


def moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving mean over n samples along axis 0 (shrinking at the ends)."""
    n = max(1, int(n))
    c = np.cumsum(np.concatenate([np.zeros((1,) + x.shape[1:]), x]), axis=0)
    k = np.arange(len(x))
    lo = np.clip(k - n // 2, 0, len(x))
    hi = np.clip(k - n // 2 + n, 0, len(x))
    shape = (-1,) + (1,) * (x.ndim - 1)
    return (c[hi] - c[lo]) / (hi - lo).reshape(shape)


def window_samples(t_s: np.ndarray, window_s: float) -> int:
    """Number of samples a window of window_s seconds spans at the median rate."""
    return window_length(window_s, float(np.median(np.diff(t_s))))


def window_length(window_s: float, step_s: float) -> int:
    """Number of samples a window of window_s seconds spans, step_s seconds a sample."""
    return max(1, int(round(window_s / step_s)))


def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) of the runs of True in mask; ends are exclusive."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def stance_mask(t_s: np.ndarray, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
                window_s: float, gyro_rad_s_max: float, accel_m_s2_max: float,
                min_s: float, zupt_fraction: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(stance, zupt): True for samples where the foot stands on the ground / is stillest.

    The statistic is the mean over window_s of
    (|w| / gyro_rad_s_max)^2 + ((|a| - g) / accel_m_s2_max)^2 (an angular-rate energy and
    accelerometer-magnitude detector, like SHOE with the noise variances replaced by tolerated
    rates). Stance: statistic below 1, runs shorter than min_s dropped. Zupt: inside stance,
    statistic below zupt_fraction^2 (the same test with both scales times zupt_fraction), and
    at least the stillest sample of every stance phase.
    """
    stat = moving_mean(stance_terms(gyro_rad_s, accel_m_s2, gyro_rad_s_max, accel_m_s2_max),
                       window_samples(t_s, window_s))
    mask = stat < 1.0
    zupt = stat < zupt_fraction**2
    for s, e in zip(*runs(mask), strict=True):
        if t_s[e - 1] - t_s[s] < min_s:
            mask[s:e] = False
        zupt[s + int(np.argmin(stat[s:e]))] = True
    return mask, zupt & mask


def stance_terms(gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray, gyro_rad_s_max: float,
                 accel_m_s2_max: float) -> np.ndarray:
    """Per sample, (|w| / gyro_rad_s_max)^2 + ((|a| - g) / accel_m_s2_max)^2: the stance
    statistic before its moving mean."""
    w2 = np.einsum("ij,ij->i", gyro_rad_s, gyro_rad_s)
    da = np.sqrt(np.einsum("ij,ij->i", accel_m_s2, accel_m_s2)) - G_NOMINAL_M_S2
    return w2 / gyro_rad_s_max**2 + da**2 / accel_m_s2_max**2


def initial_standstill(t_s: np.ndarray, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
                       stance: np.ndarray, window_s: float, gyro_std_rad_s: float,
                       accel_std_m_s2: float, max_s: float, min_s: float,
                       step_s: float | None = None) -> np.ndarray:
    """Indices of the still samples at the start, for the gyro bias and gravity.

    Still = inside the first stance phase (which must begin with the recording), within max_s
    of the start, and with the window_s moving standard deviation of the gyro below
    gyro_std_rad_s and of the accelerometer below accel_std_m_s2 (norm over axes), or below
    twice the quietest window's (within max_s) where the sensor's own noise is larger, so a
    foot settling on the floor is left out while a constant gyro bias is not mistaken for
    motion. step_s: the sample step the window is counted in, s (default: the median of t_s).
    The moving windows read only the samples within max_s of the start (a stream keeps no more).

    Raises ValueError when the recording does not start standing still for at least min_s.
    """
    step_s = float(np.median(np.diff(t_s))) if step_s is None else step_s
    n = window_length(window_s, step_s)
    end = int(np.argmin(stance)) if not stance.all() else len(stance)
    if end == 0 or t_s[end - 1] - t_s[0] < min_s:
        raise ValueError(
            f"no standstill at the start: the first {min_s} s must be still (the walk starts "
            f"moving at t = {t_s[end] - t_s[0] if end < len(t_s) else 0.0:.2f} s); stand still "
            "for a few seconds before walking")
    sl = slice(0, min(end, int(np.searchsorted(t_s - t_s[0], max_s, side="right"))))
    g_var = _moving_var(gyro_rad_s[sl], n)
    a_var = _moving_var(accel_m_s2[sl], n)
    # a noisy sensor (the nIMU's 4.4 deg/sqrt(h) is 0.027 rad/s over three axes at 150 Hz)
    # is still where its moving spread stays within twice its quietest window's, up to three
    # times the limits (beyond that the quietest window is not a standstill either)
    g_lim = min(max(gyro_std_rad_s**2, 4.0 * float(g_var.min())), 9.0 * gyro_std_rad_s**2)
    a_lim = min(max(accel_std_m_s2**2, 4.0 * float(a_var.min())), 9.0 * accel_std_m_s2**2)
    idx = np.flatnonzero((g_var < g_lim) & (a_var < a_lim))
    span = len(idx) * step_s
    if span < min_s:
        raise ValueError(
            f"no standstill at the start: only {span:.2f} s of the first stance phase is still "
            f"(gyro std < {g_lim ** 0.5:.3g} rad/s, accel std < {a_lim ** 0.5:.3g} m/s^2); "
            f"at least {min_s} s are needed for the gyro bias")
    return idx


def _moving_var(x: np.ndarray, n: int) -> np.ndarray:
    """Sum over axes of the centred moving variance over n samples."""
    m = moving_mean(x, n)
    m2 = moving_mean(x * x, n)
    return np.maximum(m2 - m * m, 0.0).sum(axis=1)


def attitude_from_gravity(accel_mean_m_s2: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z), sensor to navigation frame (z up), yaw 0, from mean gravity.

    It is the smallest rotation that takes the measured specific force onto +z, so any
    mounting on the shoe works.
    """
    f = accel_mean_m_s2 / np.linalg.norm(accel_mean_m_s2)
    axis = np.cross(f, [0.0, 0.0, 1.0])
    s = np.linalg.norm(axis)
    c = f[2]
    if s < 1e-12:
        return np.array([1.0, 0, 0, 0]) if c > 0 else np.array([0.0, 1.0, 0, 0])
    angle = np.arctan2(s, c)
    axis = axis / s
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])

