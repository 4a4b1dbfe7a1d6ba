"""Foot PDR for a live stream: IMU samples pushed one at a time or in chunks -> footfalls as
they happen.

`FootPdrStream` gives the footfalls `run_pdr` gives for the same samples when its window is the
batch's, and keeps only what is undecided: the start attempt until its standstill is found (at
most bias_max_s of samples), then the stance detector's half window and the stance phase in
progress. Latency, the window rule and bad input: docs/foot-pdr.md, "Live stream".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numba import njit

from hde_link.core.types import real_number
from hde_link.io.imu_csv import MAX_ACCEL_M_S2, MAX_GYRO_RAD_S

from .foot_pdr import DEFAULTS, Footfalls, PdrSettings, noise_variances, start_state, unit_hint
from .stance import (
    RUN_FINAL,
    initial_standstill,
    new_run_state,
    stance_runs,
    stance_terms,
    window_length,
)
from .zupt_kernel import zupt_filter_resume

WAITING = "waiting for a standstill"
TRACKING = "tracking"
FINISHED = "finished"


@dataclass(frozen=True, slots=True)
class Footfall:
    """One footfall, as a row of `Footfalls`: stride (0 = the start standstill), sample (its
    index among the samples the stream took), t_s (its time as pushed, s), x_m, y_m, z_m
    (position, m, origin at the start standstill, z up), yaw_rad (foot rotation about the
    vertical since the start, unwrapped, counter-clockwise positive), saturated (samples
    pushed as saturated after the footfall before, up to this one)."""

    stride: int
    sample: int
    t_s: float
    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float
    saturated: int


@dataclass
class StreamHealth:
    """The stream's state and what it did with its input."""

    state: str = WAITING
    """`waiting for a standstill`, `tracking` or `finished`."""
    samples: int = 0
    """Samples taken (the next one taken gets this sample index)."""
    invalid: int = 0
    """Dropped: a value not finite or beyond any sensor (|gyro| > 1000 rad/s,
    |accel| > 10000 m/s^2, the CSV reader's bounds)."""
    time_not_increasing: int = 0
    """Dropped: a time at or before the last taken sample's, with other values."""
    duplicates: int = 0
    """Dropped: exact copies of the sample before."""
    time_outliers: int = 0
    """Dropped: a time ahead of the sample after it (a gap that sample did not confirm)."""
    gaps: int = 0
    """Steps longer than max_gap_s, each closed up to one ordinary step."""
    gap_time_s: float = 0.0
    """The time those steps spanned, s (the motion in it is lost)."""
    standstill_failures: int = 0
    """Start attempts that found no standstill; the stream then tries from the next sample."""
    after_finish: int = 0
    """Dropped: samples pushed after finish()."""
    error: str = ""
    """Why the last start attempt failed, in run_pdr's words."""
    start_sample: int | None = None
    """Index of the start standstill's first sample (stride 0's origin), once found."""
    still_samples: int = 0
    """Samples the gyro bias and gravity were taken from."""
    step_s: float | None = None
    """The step the windows are counted in, s: the median of the attempt's first still_min_s."""
    window_samples: int | None = None
    """The stance detector's window, samples."""
    held_samples: int = 0
    """Samples held: the start attempt's (at most bias_max_s of them and the half window),
    then the half window, the stance phase in progress and up to 256 waiting for the filter."""


class FootPdrStream:
    """Foot PDR of a live IMU stream: push samples, get footfalls as their stances end.

    A footfall is emitted once its stance phase is over and the stance detector's half window
    after it has arrived: at the (n - n // 2)-th sample after the stance's last one, n the
    window in samples (0.05 s after it with the default 0.1 s window), plus the toe roll
    between the footfall's update and the stance's end; one sample more after a gap (its
    sample waits for the next one to confirm its time). The stream starts at a standstill, as
    run_pdr does: samples wait (at most bias_max_s of them, plus that half window) until the
    first stance phase ends or bias_max_s has passed; then the footfalls so far come at once.
    With no standstill there, the attempt is counted (`health().standstill_failures`, `error`
    in run_pdr's words) and the next starts at the sample after the one that decided it: a
    wearer who starts walking gets footfalls from where they first stand still long enough
    (stride 0 there, the origin and yaw 0 there too).

    The window is counted in the median step of the attempt's first still_min_s, not of the
    whole recording as run_pdr counts it; where the two give the same window the footfalls
    equal run_pdr's (a stance phase with no sample below the update threshold for longer than
    bias_max_s takes its stillest sample so far as its update: the batch would wait for the
    stillest of all). Bad samples never raise: see `StreamHealth`.
    """

    def __init__(self, settings: PdrSettings = DEFAULTS, max_gap_s: float = 0.05) -> None:
        """max_gap_s: longest step integrated as it is, s (the CSV reader's default); a longer
        one is a gap, closed up to one ordinary step. Raises ValueError unless finite > 0."""
        if not 0 < real_number("max_gap_s", max_gap_s) < math.inf:
            raise ValueError(f"max_gap_s: {max_gap_s!r} must be a finite number > 0")
        self.settings, self.max_gap_s = settings, float(max_gap_s)
        self._health = StreamHealth()
        self._screen = np.zeros(_SCREEN_STATE)
        self._counts = np.zeros(len(_COUNTS), dtype=np.int64)
        self._gap_s = np.zeros(1)
        self._first = 0  # sample index where the current start attempt began
        self._waiting = _Rows.empty()  # its samples until its step is known
        self._track: _Track | None = None
        self._scanned = 0  # stance statistics searched for the end of the first stance

    def push(self, t_s: float, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
             saturated: bool = False) -> list[Footfall]:
        """Take one sample: time s, gyro (3,) rad/s, specific force (3,) m/s^2, whether it
        sits at clipping. Returns the footfalls it completed (usually none)."""
        return self.push_many(np.array([t_s], dtype=float),
                              np.array(gyro_rad_s, dtype=float).reshape(1, -1),
                              np.array(accel_m_s2, dtype=float).reshape(1, -1),
                              np.array([saturated], dtype=float))

    def push_many(self, t_s: np.ndarray, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
                  saturated: np.ndarray | None = None) -> list[Footfall]:
        """Take N samples in order: t_s (N,), gyro (N, 3), accel (N, 3), saturated (N,) or
        None. Returns the footfalls they completed. Raises ValueError on arrays of other
        shapes (a caller's mistake, not a sample); bad samples are counted and dropped."""
        t = np.asarray(t_s, dtype=float)
        gyro, accel = np.asarray(gyro_rad_s, dtype=float), np.asarray(accel_m_s2, dtype=float)
        sat = np.zeros(len(t)) if saturated is None else np.asarray(saturated, dtype=float)
        if t.ndim != 1 or gyro.shape != (len(t), 3) or accel.shape != (len(t), 3) \
                or sat.shape != t.shape:
            raise ValueError(f"t_s {t.shape}, gyro {gyro.shape}, accel {accel.shape}, "
                             f"saturated {sat.shape}: must be (N,), (N, 3), (N, 3), (N,)")
        if self._health.state == FINISHED:
            self._health.after_finish += len(t)
            return []
        return self._feed(self._screened(t, gyro, accel, sat, False), False)

    def finish(self) -> list[Footfall]:
        """End of the stream: decide what waited for samples that will not come (as run_pdr
        decides the end of a recording) and return the last footfalls."""
        if self._health.state == FINISHED:
            return []
        none = np.zeros((0, 3))
        out = self._feed(self._screened(none[:, 0], none, none, none[:, 0], True), True)
        if self._health.state == WAITING and not self._health.error:
            self._health.error = (f"no standstill at the start: the stream ended after "
                                  f"{self._health.samples} sample(s)")
        self._health.state = FINISHED
        return out

    def health(self) -> StreamHealth:
        """A copy of the counters and the state."""
        c, track = self._counts, self._track
        held = len(self._waiting.t_s) + (len(track.tc) if track is not None else 0)
        return replace(self._health, held_samples=held, invalid=int(c[_INVALID]),
                       time_not_increasing=int(c[_NOT_INCREASING]),
                       duplicates=int(c[_DUPLICATE]), time_outliers=int(c[_OUTLIER]),
                       gaps=int(c[_GAP]), gap_time_s=float(self._gap_s[0]))

    def _screened(self, t: np.ndarray, gyro: np.ndarray, accel: np.ndarray, sat: np.ndarray,
                  flush: bool) -> _Rows:
        out = np.empty((len(t) + 1, 8))
        m = _screen_samples(t, gyro, accel, sat, self._screen, self._counts, self._gap_s,
                            self.max_gap_s, MAX_GYRO_RAD_S, MAX_ACCEL_M_S2, flush, out)
        self._health.samples += m
        return _Rows(out[:m, 0].copy(), np.ascontiguousarray(out[:m, 1:4]),
                     np.ascontiguousarray(out[:m, 4:7]), out[:m, 7] > 0)

    def _feed(self, rows: _Rows, at_end: bool) -> list[Footfall]:
        """Samples into the start attempt until its standstill is found (a failed attempt
        hands the samples after the one that decided it to the next), then into the track."""
        while True:
            if self._track is None:
                self._waiting = self._waiting.joined(rows)
                self._track = self._new_track(at_end)
                if self._track is None:
                    return []
                rows, self._waiting = self._waiting, _Rows.empty()
            track = self._track
            track.add(rows, at_end)
            if not track.started:
                failed_at = self._try_start(at_end)
                if failed_at is not None:
                    rows = track.rows.after(failed_at + 1)
                    self._first += failed_at + 1
                    self._track, self._scanned = None, 0
                    continue
            return track.advance(self._first)

    def _new_track(self, at_end: bool) -> _Track | None:
        """The attempt's track once its first still_min_s is in (its step counts the windows),
        else None. Steps over max_gap_s in more than a quarter of them are the sample period,
        not gaps (times in ms?): that attempt fails, as the CSV reader refuses such a file."""
        while len(t := self._waiting.t_s) >= 2:
            if t[-1] - t[0] >= self.settings.still_min_s:
                ready_at = int(np.searchsorted(t - t[0], self.settings.still_min_s))
            elif at_end:
                ready_at = len(t) - 1
            else:
                return None
            dt = np.diff(t[:ready_at + 1])
            ordinary = dt[dt <= self.max_gap_s]
            if len(dt) - len(ordinary) <= len(dt) // 4:
                step_s = float(np.median(ordinary))
                track = _Track(self.settings, step_s, self.max_gap_s, ready_at)
                self._health.step_s, self._health.window_samples = step_s, track.n
                return track
            self._health.error = (
                f"the samples are {float(np.median(dt)):.3g} s apart (median), "
                f"{len(dt) - len(ordinary)} of {len(dt)} steps more than max_gap_s="
                f"{self.max_gap_s} s: are the times in ms, us or ns, or is the IMU that slow?")
            self._health.standstill_failures += 1
            self._waiting = self._waiting.after(ready_at + 1)
            self._first += ready_at + 1
        return None

    def _try_start(self, at_end: bool) -> int | None:
        """Find the start standstill as run_pdr does, once the samples decide it: start the
        track and return None, or return the sample (of the attempt) that decided there is
        none. None too while undecided."""
        tr, s = self._track, self.settings
        assert tr is not None
        wait = tr.n - tr.n // 2 - 1  # samples after its own that a stance statistic needs
        out = np.flatnonzero(~(tr.stat[self._scanned:tr.k_stat] < 1.0))
        end = self._scanned + int(out[0]) if len(out) else None  # first sample out of stance
        self._scanned = tr.k_stat
        cut = None  # samples within bias_max_s, once the first stance outlasts them
        if tr.tc[-1] - tr.tc[0] > s.bias_max_s:
            k = int(np.searchsorted(tr.tc - tr.tc[0], s.bias_max_s, side="right"))
            if tr.k_stat >= k and tr.tc[k - 1] - tr.tc[0] >= s.stance_min_s \
                    and (end is None or end >= k):
                cut = k
        if end is None and cut is None and not at_end:
            return None
        when_end = max(end + wait, tr.ready_at) if end is not None else tr.received - 1
        when_cut = max(cut, cut - 1 + wait, tr.ready_at) if cut is not None else math.inf
        if cut is not None and when_cut <= when_end:
            decided_at, stance = int(when_cut), np.ones(cut + 1, dtype=bool)
        else:
            end = tr.received if end is None else end  # at the end: stance to the last sample
            decided_at = min(when_end, tr.received - 1)
            stance = np.zeros(min(end + 1, tr.received), dtype=bool)
            stance[:end] = end > 0 and tr.tc[end - 1] - tr.tc[0] >= s.stance_min_s
        gyro, accel = tr.rows.gyro_rad_s, tr.rows.accel_m_s2
        n = len(stance)
        try:
            still = initial_standstill(tr.tc[:n], gyro[:n], accel[:n], stance, s.still_window_s,
                                       s.still_gyro_std_rad_s, s.still_accel_std_m_s2,
                                       s.bias_max_s, s.still_min_s, tr.step_s)
        except ValueError as exc:
            k = decided_at + 1
            self._health.error = f"{exc}{unit_hint(tr.rows.t_s[:k], gyro[:k], accel[:k])}"
            self._health.standstill_failures += 1
            return decided_at
        tr.start(*start_state(s, gyro, accel, still))
        self._health.state, self._health.start_sample = TRACKING, self._first
        self._health.still_samples = len(still)
        return None


class _Rows(NamedTuple):
    """Samples taken: time as pushed s (N,), gyro rad/s (N, 3), accel m/s^2 (N, 3), saturated
    (N,) bool."""

    t_s: np.ndarray
    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    saturated: np.ndarray

    @staticmethod
    def empty() -> _Rows:
        return _Rows(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=bool))

    def after(self, start: int) -> _Rows:
        return _Rows(*(a[start:] for a in self))

    def joined(self, more: _Rows) -> _Rows:
        return _Rows(*(np.concatenate([a, b]) for a, b in zip(self, more, strict=True)))


class _Track:
    """Stance detector, stance phases and filter from an attempt's first sample on (sample
    indices count from it; the arrays hold samples from `base` on)."""

    def __init__(self, s: PdrSettings, step_s: float, max_gap_s: float, ready_at: int) -> None:
        self.s, self.step_s, self.max_gap_s, self.ready_at = s, step_s, max_gap_s, ready_at
        self.n = window_length(s.stance_window_s, step_s)
        self.rows = _Rows.empty()
        self.tc = np.zeros(0)  # times with gaps closed up, s
        self.stat = np.zeros(0)  # stance statistic, NaN until final
        self.zupt = np.zeros(0, dtype=bool)  # zero-velocity updates, final below run[RUN_FINAL]
        self.base = self.received = self.k_stat = self.c_base = 0
        self.csum = np.zeros(1)  # running sums of the statistic's terms, from c_base on
        self.lost_s, self.t_last = 0.0, 0.0
        self.run, self.run_f = new_run_state()  # the stance phase in progress
        self.events: list[int] = []  # footfalls (samples) decided, not yet filtered
        self.started = False

    def add(self, rows: _Rows, at_end: bool) -> None:
        """Append samples; finalise the statistics their windows complete (all at the end)."""
        t = rows.t_s
        if len(t):
            dt = np.empty_like(t)
            dt[0], dt[1:] = t[0] - (self.t_last if self.received else t[0]), t[1:] - t[:-1]
            lost = _running_sum(self.lost_s, np.where(dt > self.max_gap_s, dt - self.step_s, 0.0))
            self.lost_s, self.t_last = float(lost[-1]), float(t[-1])
            s = self.s
            terms = stance_terms(rows.gyro_rad_s, rows.accel_m_s2, s.stance_gyro_rad_s,
                                 s.stance_accel_m_s2)
            self.csum = np.concatenate([self.csum, _running_sum(self.csum[-1], terms)])
            self.rows = self.rows.joined(rows)
            self.tc = np.concatenate([self.tc, t - lost])
            self.stat = np.concatenate([self.stat, np.full(len(t), np.nan)])
            self.zupt = np.concatenate([self.zupt, np.zeros(len(t), dtype=bool)])
            self.received += len(t)
        self._stats(at_end)

    def _stats(self, at_end: bool) -> None:
        """The centred moving mean of `stance_mask`, for the samples whose window is in."""
        n, half, s = self.n, self.n // 2, self.s
        k1 = self.received if at_end else max(self.k_stat, self.received + half - n + 1)
        k = np.arange(self.k_stat, k1)
        lo, hi = np.maximum(k - half, 0), np.minimum(k - half + n, self.received)
        c = self.csum
        self.stat[k - self.base] = (c[hi - self.c_base] - c[lo - self.c_base]) / (hi - lo)
        events = np.zeros(k1 - self.k_stat + 1, dtype=np.int64)
        m = stance_runs(self.k_stat, k1, self.base, self.stat, self.tc, self.zupt, self.run,
                         self.run_f, s.zupt_fraction**2, s.stance_min_s, s.bias_max_s, at_end,
                         events)
        self.events += events[:m].tolist()
        self.k_stat = k1
        keep = max(k1 - half, 0) - self.c_base  # the next window's first running sum
        self.csum, self.c_base = self.csum[keep:], self.c_base + keep

    def start(self, bias: np.ndarray, g_m_s2: float, q0: np.ndarray, p0: np.ndarray) -> None:
        """Start the filter at sample 0 with what the start standstill gave."""
        self.bias, self.g_m_s2, self.q0 = bias, g_m_s2, q0
        self.q, self.P, self.v, self.p = q0.copy(), np.diag(p0), np.zeros(3), np.zeros(3)
        self.k_filt = 1  # next sample to filter
        self.yaw_raw, self.yaw_turns = 0.0, 0.0  # np.unwrap's state
        self.sat_count = int(self.rows.saturated[0])  # saturated samples up to k_filt - 1
        self.last_zupt = (0, 0.0, 0.0, 0.0, 0.0, self.sat_count, float(self.rows.t_s[0]))
        self.sat_footfall, self.strides = 0, 0
        self.started = True

    def advance(self, first: int) -> list[Footfall]:
        """Filter the samples whose updates are decided; the footfalls decided so far (sample
        indices offset by `first`, the attempt's first sample in the stream)."""
        if not self.started:
            return []
        k0, k1 = self.k_filt, int(self.run[RUN_FINAL])
        if not self.events and k1 - k0 < _FILTER_BATCH:
            return []
        sl = slice(k0 - 1 - self.base, k1 - self.base)
        if k1 > k0:
            pos, _vel, yaw = zupt_filter_resume(
                self.tc[sl], self.rows.gyro_rad_s[sl] - self.bias, self.rows.accel_m_s2[sl],
                self.zupt[sl], self.q0, self.q, self.P, self.v, self.p, self.g_m_s2,
                *noise_variances(self.s))
            yaw = self._unwrapped(yaw[1:])
            sat = self.rows.saturated[sl].astype(int)
            sat[0] = 0  # row 0, the sample before, is counted in sat_count
            sat = _running_sum(self.sat_count, sat)
            t = self.rows.t_s[sl]
        out = []
        for f in self.events:
            if f >= k0:
                r = f - k0 + 1
                x, y, z, psi, n_sat, t_s = *pos[r], yaw[r - 1], int(sat[r]), t[r]
            else:
                x, y, z, psi, n_sat, t_s = self.last_zupt[1:]
            out.append(Footfall(self.strides, first + f, float(t_s), float(x), float(y),
                                float(z), float(psi), n_sat - self.sat_footfall))
            self.sat_footfall, self.strides = n_sat, self.strides + 1
        self.events = []
        if k1 > k0:
            updates = np.flatnonzero(self.zupt[sl][1:])
            if len(updates):
                r = int(updates[-1]) + 1
                self.last_zupt = (k0 + r - 1, *pos[r], yaw[r - 1], int(sat[r]), t[r])
            self.sat_count = int(sat[-1])
            self.k_filt = k1
            cut = k1 - 1 - self.base
            self.rows = self.rows.after(cut)
            self.tc, self.stat, self.zupt = self.tc[cut:], self.stat[cut:], self.zupt[cut:]
            self.base = k1 - 1
        return out

    def _unwrapped(self, yaw_rad: np.ndarray) -> np.ndarray:
        """np.unwrap's steps over the whole track, carried from chunk to chunk."""
        dd = np.empty_like(yaw_rad)
        dd[0], dd[1:] = yaw_rad[0] - self.yaw_raw, yaw_rad[1:] - yaw_rad[:-1]
        ddmod = np.mod(dd + np.pi, 2 * np.pi) - np.pi
        np.copyto(ddmod, np.pi, where=(ddmod == -np.pi) & (dd > 0))
        correct = ddmod - dd
        np.copyto(correct, 0, where=abs(dd) < np.pi)
        turns = _running_sum(self.yaw_turns, correct)
        self.yaw_raw, self.yaw_turns = float(yaw_rad[-1]), float(turns[-1])
        return yaw_rad + turns


def _running_sum(start: float, x: np.ndarray) -> np.ndarray:
    """start + x[0], start + x[0] + x[1], ...: np.cumsum's sums carried on from start, added in
    the same order as one cumsum over everything."""
    x = x.copy()
    if len(x):
        x[0] += start
    return np.cumsum(x, out=x)


def footfalls_of(items: list[Footfall]) -> Footfalls:
    """A stream's footfalls as run_pdr's `Footfalls` (for footfalls_to_intervals, plots)."""
    col = {name: [getattr(f, name) for f in items] for name in Footfall.__slots__}
    return Footfalls(**{name: np.array(v, dtype=int if name in ("stride", "sample", "saturated")
                                       else float) for name, v in col.items()})


# Samples whose updates are decided wait for the filter until a footfall is due or this many
# are in: one kernel call per footfall rather than per sample when pushed one at a time.
_FILTER_BATCH = 256
# _screen_samples' state: [0] a sample taken, [1:9] it (t, gyro, accel, saturated), [9] one
# held (the sample after a gap, until the next confirms its time), [10:18] it
_SCREEN_STATE = 18
_COUNTS = (_INVALID, _NOT_INCREASING, _DUPLICATE, _OUTLIER, _GAP) = range(5)


@njit(cache=True)
def _screen_samples(t_s, gyro, accel, saturated, state, counts, gap_s, max_gap_s, gyro_max,
                    accel_max, flush, out):
    """Check new samples in order against the last one taken; write those taken into out (t,
    gyro, accel, saturated) and return how many. flush: take a held sample at the end."""
    m = 0
    row = np.empty(8)
    for i in range(len(t_s)):
        row[0] = t_s[i]
        row[1:4] = gyro[i]
        row[4:7] = accel[i]
        row[7] = saturated[i]
        ok = abs(row[0]) < np.inf
        for j in range(1, 7):
            ok = ok and abs(row[j]) <= (gyro_max if j < 4 else accel_max)
        if not ok:
            counts[_INVALID] += 1
            continue
        latest = 10 if state[9] else 1  # the held sample, else the last taken
        if state[latest - 1] and row[0] == state[latest] \
                and (row[1:7] == state[latest + 1:latest + 7]).all():
            counts[_DUPLICATE] += 1
            continue
        if state[0] and row[0] <= state[1]:
            counts[_NOT_INCREASING] += 1
            continue
        if state[9]:
            state[9] = 0.0
            if row[0] <= state[10]:
                counts[_OUTLIER] += 1
            else:
                m = _take(state[10:18].copy(), state, counts, gap_s, max_gap_s, out, m)
        if state[0] and row[0] - state[1] > max_gap_s:
            state[9] = 1.0
            state[10:18] = row
            continue
        m = _take(row, state, counts, gap_s, max_gap_s, out, m)
    if flush and state[9]:
        state[9] = 0.0
        m = _take(state[10:18].copy(), state, counts, gap_s, max_gap_s, out, m)
    return m


@njit(cache=True)
def _take(row, state, counts, gap_s, max_gap_s, out, m):
    """Take a sample: out[m] = row, it is the last taken; a gap before it is counted."""
    if state[0] and row[0] - state[1] > max_gap_s:
        counts[_GAP] += 1
        gap_s[0] += row[0] - state[1]
    state[0] = 1.0
    state[1:9] = row
    out[m] = row
    return m + 1
