"""Stance (zero-velocity) detection, the standstill at the start, and attitude from gravity;
`stance_runs` finds stance_mask's phases in a stream.

Windows are in seconds and thresholds in physical units, so one setting serves any sample
rate; see docs/foot-pdr.md for the detector's form.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

G_NOMINAL_M_S2 = 9.80665
#: The shortest step between a foot IMU's samples, s (10 kHz): samples closer than that (at
#: the median) are times in other units, or stamps a host gave a burst of samples at once.
MIN_STEP_S = 1e-4


def closer_than_any_foot_imu(step_s: float) -> bool:
    """Samples `step_s` apart (the median) come faster than any foot IMU's, MIN_STEP_S, by
    more than the times' decimals round off (a 10 kHz stream's steps are 1e-4 s give or take
    the last digit's rounding: it is still a 10 kHz stream)."""
    return step_s < MIN_STEP_S * (1.0 - 1e-6)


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
    """Number of samples a window of window_s seconds spans, step_s seconds a sample.

    Raises ValueError when step_s is below MIN_STEP_S (a window of more samples than a
    stream can hold, or than an int holds) or not finite."""
    if closer_than_any_foot_imu(step_s) or not step_s < math.inf:
        raise ValueError(f"the samples are {step_s:.3g} s apart (median), closer than any "
                         f"foot IMU's ({MIN_STEP_S:g} s, {1 / MIN_STEP_S:g} Hz): are the times "
                         "in other units (--time-unit s, ms or us), or stamped by a host "
                         "that took the samples in bursts?")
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
    statistic before its moving mean (`stance_term` of each row)."""
    return _stance_terms(np.asarray(gyro_rad_s, dtype=float), np.asarray(accel_m_s2, dtype=float),
                         gyro_rad_s_max**2, accel_m_s2_max**2)


@njit(cache=True)
def _stance_terms(gyro, accel, gyro_sq, accel_sq):
    out = np.empty(len(gyro))
    for i in range(len(gyro)):
        out[i] = stance_term(gyro[i, 0], gyro[i, 1], gyro[i, 2], accel[i, 0], accel[i, 1],
                             accel[i, 2], gyro_sq, accel_sq)
    return out


@njit(cache=True)
def stance_term(g0, g1, g2, a0, a1, a2, gyro_sq, accel_sq):
    """The stance statistic of one sample before its moving mean: gyro (g0, g1, g2) rad/s,
    specific force (a0, a1, a2) m/s^2, gyro_sq and accel_sq the squared scales."""
    da = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2) - G_NOMINAL_M_S2
    return (g0 * g0 + g1 * g1 + g2 * g2) / gyro_sq + da * da / accel_sq


def initial_standstill(t_s: np.ndarray, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
                       stance: np.ndarray, window_s: float, gyro_std_rad_s: float,
                       accel_std_m_s2: float, rate_rad_s: float, max_s: float, min_s: float,
                       step_s: float | None = None) -> np.ndarray:
    """Indices of the still samples at the start, for the gyro bias and gravity.

    Still = inside the first stance phase (which must begin with the recording), within max_s
    of the start, with the window_s moving standard deviation of the gyro below
    gyro_std_rad_s and of the accelerometer below accel_std_m_s2 (norm over axes), or below
    twice the quietest window's (within max_s) where the sensor's own noise is larger, so a
    foot settling on the floor is left out while a constant gyro bias is not mistaken for
    motion; and with the moving mean gyro rate within rate_rad_s of the quietest window's
    (`_steady_rate`), so a slow, smooth motion is left out too. step_s: the sample step the
    window is counted in, s (default: the median of t_s).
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
    still = (g_var < g_lim) & (a_var < a_lim)
    idx = _steady_rate(np.flatnonzero(still), moving_mean(gyro_rad_s[sl], n),
                       np.where(still, g_var, np.inf), n, rate_rad_s,
                       int(np.ceil(min_s / step_s)))
    span = len(idx) * step_s
    if span < min_s:
        raise ValueError(
            f"no standstill at the start: only {span:.2f} s of the first stance phase is still "
            f"(gyro std < {g_lim ** 0.5:.3g} rad/s, accel std < {a_lim ** 0.5:.3g} m/s^2); "
            f"at least {min_s} s are needed for the gyro bias")
    return idx


def _steady_rate(idx: np.ndarray, g_mean: np.ndarray, g_var: np.ndarray, n: int,
                 rate_rad_s: float, need: int) -> np.ndarray:
    """Of the still samples idx, those whose moving mean rate (g_mean, rad/s (N, 3), over
    n samples) is the quietest window's to within rate_rad_s, or within four times the rms
    difference of two means of n samples of that window's variance (g_var: sum over axes,
    inf where not still) where larger; and at least the `need` samples nearest it. A slow,
    smooth motion (a heel lifting, a foot settling) has a small spread but a rate of its
    own: in the mean it put up to 11 mrad/s into the bias of the recorded walks."""
    if not len(idx):
        return idx
    q = int(np.argmin(g_var))
    dev = np.linalg.norm(g_mean[idx] - g_mean[q], axis=1)
    tol = max(rate_rad_s, 4.0 * float(np.sqrt(2.0 * g_var[q] / n)))
    return idx[dev <= max(tol, float(np.sort(dev)[min(need, len(dev)) - 1]))]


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


# stance_runs' state, int64: in a stance phase; its first sample; its stillest so far; a
# sample below the update threshold seen; the stillest taken as its update (none below it
# for max_pending_s); the first sample whose update is undecided; its last update
_IN, _START, _ARGMIN, _BELOW, _COMMITTED, _FINAL, _LAST = range(7)
RUN_FINAL = _FINAL
# the state as record fields, zeros before the first sample: run (the ints above), run_f (the
# stance phase's smallest statistic and its first time, s)
RUN_STATE = [("run", np.int64, (7,)), ("run_f", np.float64, (2,))]


@njit(cache=True)
def stance_runs(k0, k1, base, stat, t_s, zupt, run, run_f, zupt_lim, min_s, max_pending_s,
                 at_end, events):
    """`stance_mask`'s stance phases and updates for a stream, samples k0..k1-1 on.

    stat: the moving-mean statistic, final for those samples; t_s: their times, s; zupt: the
    updates, written as soon as they are certain (those before run[RUN_FINAL]); all three
    indexed k - base. run, run_f: the state (`RUN_STATE`), carried from call to call.
    zupt_lim: zupt_fraction^2; min_s: the shortest stance, s. A phase with no sample below
    zupt_lim for max_pending_s after its stillest takes that one as its update (stance_mask
    takes the stillest of all; this bounds what a stream holds). Writes each kept phase's
    last update into events and returns how many; at_end: the samples end at k1.
    """
    m = 0
    for k in range(k0, k1):
        i = k - base
        if stat[i] < 1.0:
            if run[_IN] == 0:
                run[_IN], run[_START], run[_ARGMIN], run[_BELOW], run[_COMMITTED] = 1, k, k, 0, 0
                run_f[0], run_f[1] = stat[i], t_s[i]
            elif stat[i] < run_f[0]:
                run_f[0], run[_ARGMIN] = stat[i], k
            if stat[i] < zupt_lim:
                run[_BELOW] = 1
            if t_s[i] - run_f[1] >= min_s:  # long enough to be kept
                _settle(k, base, stat, t_s, zupt, run, zupt_lim, max_pending_s)
        else:
            if run[_IN]:
                m = _close(k, base, stat, t_s, zupt, run, run_f, zupt_lim, min_s, events, m)
            zupt[i] = False
            run[_FINAL] = k + 1
    if at_end and run[_IN]:
        m = _close(k1, base, stat, t_s, zupt, run, run_f, zupt_lim, min_s, events, m)
    return m


@njit(cache=True)
def _settle(k, base, stat, t_s, zupt, run, zupt_lim, max_pending_s):
    """Decide the updates of a stance phase that will be kept, up to sample k where they are
    certain: all of them once a sample passed the update test (the stillest then does too),
    else those before the stillest so far."""
    if run[_BELOW] == 0 and run[_COMMITTED] == 0:
        a = run[_ARGMIN]
        for j in range(run[_FINAL], a):
            zupt[j - base] = False
        run[_FINAL] = a
        if t_s[k - base] - t_s[a - base] <= max_pending_s:
            return
        zupt[a - base] = True  # waited max_pending_s for a stiller sample: this is the update
        run[_LAST], run[_FINAL], run[_COMMITTED] = a, a + 1, 1
    for j in range(run[_FINAL], k + 1):
        zupt[j - base] = stat[j - base] < zupt_lim
        if zupt[j - base]:
            run[_LAST] = j
    run[_FINAL] = k + 1


@njit(cache=True)
def _close(e, base, stat, t_s, zupt, run, run_f, zupt_lim, min_s, events, m):
    """End the stance phase before sample e: decide its remaining updates; its footfall."""
    kept = t_s[e - 1 - base] - run_f[1] >= min_s
    stillest_only = run[_BELOW] == 0 and run[_COMMITTED] == 0
    for j in range(run[_FINAL], e):
        z = kept and (j == run[_ARGMIN] if stillest_only else stat[j - base] < zupt_lim)
        zupt[j - base] = z
        if z:
            run[_LAST] = j
    if kept:
        events[m] = run[_LAST]
        m += 1
    run[_IN], run[_FINAL] = 0, e
    return m
