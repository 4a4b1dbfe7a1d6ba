"""The compiled part of `foot_stream.FootPdrStream`: a sample's screening, the buffers it
is written into and the stance detector over them, in one call per sample or chunk
(`push_one`, `push_chunk`), with the stream's state in a numpy record (`STATE`)."""

from __future__ import annotations

import numpy as np
from numba import njit

from .stance import RUN_FINAL, RUN_STATE, stance_runs, stance_term

# Samples whose updates are decided wait for the filter until a footfall is due or this many
# are in: one kernel call per footfall rather than per sample when pushed one at a time.
FILTER_BATCH = 256
COUNTERS = ("invalid", "time_not_increasing", "duplicates", "time_outliers", "gaps",
            "clock_resets")
#: Samples behind the last one taken, in order among themselves, for this long (s; the
#: stance window) are a clock set back (a device restarted, or the time taken last was
#: corrupt): the stream goes on on their clock, shifted onto its own.
CLOCK_RESET_S = 0.1
# The screening state: the last sample taken and the one held (the sample after a gap, until
# the next confirms its time), each t s, gyro, accel, saturated; counters; bounds.
SCREEN = np.dtype([
    ("has_last", np.bool_), ("last", np.float64, (8,)),
    ("has_held", np.bool_), ("held", np.float64, (8,)),
    ("samples", np.int64), *((name, np.int64) for name in COUNTERS),
    ("gap_time_s", np.float64),
    ("behind_first", np.float64), ("behind_last", np.float64), ("clock_offset_s", np.float64),
    ("max_gap_s", np.float64), ("time_max_s", np.float64), ("gyro_max_rad_s", np.float64),
    ("accel_max_m_s2", np.float64)])
# A start attempt (then the track): sample indices count from its first sample. rows: taken;
# off: the sample in the buffers' row 0; base: the first held (the filter's row 0); summed:
# read by the detector (times closed up, running sums); k_stat: statistic final; first_out:
# the first out of stance (-1: none yet); events: footfalls decided; k_filt: the next to
# filter; t_last, lost_s: the last time read and the time gaps closed up, s; n: the stance
# window, samples (0 until the step is known); then the settings the kernels read (gyro_sq,
# accel_sq: the stance scales squared; zupt_lim: zupt_fraction squared)
ATTEMPT = np.dtype([
    ("rows", np.int64), ("off", np.int64), ("base", np.int64), ("summed", np.int64),
    ("k_stat", np.int64), ("first_out", np.int64), ("events", np.int64),
    ("started", np.bool_), ("k_filt", np.int64), ("t_last", np.float64),
    ("lost_s", np.float64), *RUN_STATE, ("n", np.int64), ("step_s", np.float64),
    ("max_gap_s", np.float64), ("gyro_sq", np.float64), ("accel_sq", np.float64),
    ("zupt_lim", np.float64), ("stance_min_s", np.float64), ("bias_max_s", np.float64),
    ("still_min_s", np.float64)])
STATE = np.dtype([("screen", SCREEN), ("attempt", ATTEMPT)])


@njit(cache=True)
def push_one(t_s, gyro, accel, saturated, state, cols, vecs, flags, events):
    """Screen one sample, take it into the buffers, run the detector over it; whether the
    Python side has something to do (`_due`)."""
    row = np.empty(8)
    row[0], row[1:4], row[4:7], row[7] = t_s, gyro, accel, saturated
    _screen(row, state[0].screen, state[0].attempt, cols[0], vecs, flags[0])
    return _detected(state, cols, vecs, flags, events, False)


@njit(cache=True)
def push_chunk(t_s, gyro, accel, saturated, at_end, state, cols, vecs, flags, events):
    """`push_one` for N samples; at_end: the held sample is taken too, every statistic
    decided."""
    sc, a = state[0].screen, state[0].attempt
    row = np.empty(8)
    for i in range(len(t_s)):
        row[0], row[1:4], row[4:7], row[7] = t_s[i], gyro[i], accel[i], saturated[i]
        _screen(row, sc, a, cols[0], vecs, flags[0])
    if at_end and sc.has_held:
        sc.has_held = False
        _take(sc.held.copy(), sc, a, cols[0], vecs, flags[0])
    return _detected(state, cols, vecs, flags, events, at_end)


@njit(cache=True)
def _screen(row, sc, a, t, vecs, sat):
    """Check a sample (t, gyro, accel, saturated) against the last one taken: take it, hold
    it (after a gap, until the next confirms its time) or drop it and count why."""
    ok = abs(row[0]) <= sc.time_max_s
    row[0] += sc.clock_offset_s
    for j in range(1, 7):
        ok = ok and abs(row[j]) <= (sc.gyro_max_rad_s if j < 4 else sc.accel_max_m_s2)
    if not ok:
        sc.invalid += 1
        return
    latest = sc.held if sc.has_held else sc.last
    if (sc.has_held or sc.has_last) and row[0] == latest[0] \
            and (row[1:7] == latest[1:7]).all():
        sc.duplicates += 1
        return
    # behind the last taken: dropped, unless it ends a clock set back (then shifted on)
    if sc.has_last and row[0] <= sc.last[0] and not _clock_reset(row, sc):
        sc.time_not_increasing += 1
        return
    if sc.has_held:
        sc.has_held = False
        if row[0] <= sc.held[0]:
            sc.time_outliers += 1
        else:
            _take(sc.held.copy(), sc, a, t, vecs, sat)
    if sc.has_last and row[0] - sc.last[0] > sc.max_gap_s:
        sc.has_held = True
        sc.held[:] = row
        return
    _take(row, sc, a, t, vecs, sat)


@njit(cache=True)
def _clock_reset(row, sc):
    """Whether a sample behind the last one taken ends a run of such samples, each after the
    one before, that spans CLOCK_RESET_S: a clock set back. Then the stream takes it on its
    clock shifted onto the stream's (one ordinary step after the last taken: the samples of
    the run before it are dropped, no time passes)."""
    t_s, before = row[0], sc.behind_last
    if not before <= t_s <= before + sc.max_gap_s:  # a repeated stamp (coarse) goes on
        sc.behind_first = t_s  # a new run (the first behind, or not after the one before)
    sc.behind_last = t_s
    if t_s - sc.behind_first < CLOCK_RESET_S:
        return False
    shift = sc.last[0] + (t_s - before) - t_s  # the run's own step after the last taken
    sc.clock_offset_s += shift
    row[0] += shift
    sc.behind_first = sc.behind_last = -np.inf
    sc.clock_resets += 1
    return True


@njit(cache=True)
def _take(row, sc, a, t, vecs, sat):
    """Take a sample into the buffers' next row; it is the last taken; a gap before it is
    counted."""
    if sc.has_last and row[0] - sc.last[0] > sc.max_gap_s:
        sc.gaps += 1
        sc.gap_time_s += row[0] - sc.last[0]
    sc.behind_first = sc.behind_last = -np.inf  # a sample taken ends a run behind
    sc.has_last = True
    sc.last[:] = row
    sc.samples += 1
    i = a.rows - a.off
    t[i], vecs[0, i], vecs[1, i], sat[i] = row[0], row[1:4], row[4:7], row[7] > 0
    a.rows += 1


@njit(cache=True)
def _detected(state, cols, vecs, flags, events, at_end):
    """Run the detector over the samples taken (once the window is known); `_due`."""
    if state[0].attempt.n > 0:
        detect(state, cols, vecs, flags, events, at_end)
    return _due(state, cols)


@njit(cache=True)
def detect(state, cols, vecs, flags, events, at_end):
    """The stance detector over the samples taken since the last call: times with gaps closed
    up (a step over max_gap_s counts as one of step_s), the statistic's running sums, its
    centred moving mean (`stance_mask`'s) where the window is in (everywhere at the end),
    and `stance_runs`' phases, updates and footfalls."""
    a = state[0].attempt
    t, tc, stat, csum = cols[0], cols[1], cols[2], cols[3]
    g, acc, zupt = vecs[0], vecs[1], flags[1]
    off, n, half = a.off, a.n, a.n // 2
    for k in range(a.summed, a.rows):
        i = k - off
        if k == 0:
            a.t_last, csum[i] = t[i], 0.0
        if t[i] - a.t_last > a.max_gap_s:
            a.lost_s += t[i] - a.t_last - a.step_s
        a.t_last, tc[i], stat[i], zupt[i] = t[i], t[i] - a.lost_s, np.nan, False
        csum[i + 1] = csum[i] + stance_term(g[i, 0], g[i, 1], g[i, 2], acc[i, 0], acc[i, 1],
                                            acc[i, 2], a.gyro_sq, a.accel_sq)
    a.summed = a.rows
    k1 = a.summed if at_end else max(a.k_stat, a.summed + half - n + 1)
    for k in range(a.k_stat, k1):
        lo, hi = max(k - half, 0), min(k - half + n, a.summed)
        stat[k - off] = (csum[hi - off] - csum[lo - off]) / (hi - lo)
        if a.first_out < 0 and not stat[k - off] < 1.0:
            a.first_out = k
    a.events += stance_runs(a.k_stat, k1, off, stat, tc, zupt, a.run, a.run_f, a.zupt_lim,
                            a.stance_min_s, a.bias_max_s, at_end, events[a.events:])
    a.k_stat = k1


@njit(cache=True)
def _due(state, cols):
    """Whether the Python side has something to do: the buffers are full, the attempt's first
    still_min_s is in (its step counts the window), its start standstill may be decided
    (its first stance ended or outlasted bias_max_s), the filter is due."""
    a, t, tc = state[0].attempt, cols[0], cols[1]
    if len(t) - 1 - (a.rows - a.off) < 2:
        return True
    if a.n == 0:  # row 0 is the attempt's first sample until the start
        return a.rows >= 2 and t[a.rows - 1] - t[0] >= a.still_min_s
    if not a.started:
        return a.first_out >= 0 or tc[a.summed - 1] - tc[0] > a.bias_max_s
    return filter_due(state)


@njit(cache=True)
def filter_due(state):
    """A footfall is decided, or FILTER_BATCH samples wait for the filter."""
    a = state[0].attempt
    return a.events > 0 or a.run[RUN_FINAL] - a.k_filt >= FILTER_BATCH
