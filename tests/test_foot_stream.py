"""Live foot PDR: the stream's footfalls equal run_pdr's on the real walks, pushed one by one
and in random chunks; bad samples are counted and dropped without changing the footfalls, and
walks corrupted at random never make it raise; what is not a number is a ValueError; a wearer
who starts walking is tracked from the first standstill."""

from __future__ import annotations

import re
from dataclasses import replace
from functools import cache

import numpy as np
import pytest
from hde_link.adapters.foot_pdr import DEFAULTS, Footfalls, run_pdr
from hde_link.adapters.foot_stream import (
    TRACKING,
    WAITING,
    Footfall,
    FootPdrStream,
    StreamHealth,
    footfalls_of,
)
from hde_link.adapters.stance import window_samples

from hde_link.io.imu_csv import ImuRecording, read_imu_csv
from hde_link.io.paths import recorded_data_dir

DATA = recorded_data_dir() / "foot"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason=f"recorded walks not found at {DATA}")
WALKS = ["gdinav-20", "gdinav-31", "gdinav-32", "gdinav-33", "gdinav-36", "xio-long",
         "xio-short"]


@cache
def _rec(name: str) -> ImuRecording:
    return read_imu_csv(DATA / f"{name}.imu.csv", lenient=True)


def _streamed(t: np.ndarray, gyro: np.ndarray, accel: np.ndarray, chunks: str = "random",
              saturated: np.ndarray | None = None, seed: int = 0
              ) -> tuple[Footfalls, StreamHealth]:
    """Push the samples (chunks: "one" by one, "random" sizes 1-300, or "all" at once)."""
    st, out, k = FootPdrStream(), [], 0
    rng = np.random.default_rng(seed)
    sat = np.zeros(len(t), dtype=bool) if saturated is None else saturated
    while k < len(t):
        if chunks == "one":
            out += st.push(t[k], gyro[k], accel[k], bool(sat[k]))
            k += 1
            continue
        n = int(rng.integers(1, 301)) if chunks == "random" else len(t)
        out += st.push_many(t[k:k + n], gyro[k:k + n], accel[k:k + n], sat[k:k + n])
        k += n
    out += st.finish()
    return footfalls_of(out), st.health()


def _assert_same(got: Footfalls, want: Footfalls, offset: int = 0) -> None:
    assert got.sample.tolist() == (want.sample + offset).tolist()
    assert got.stride.tolist() == want.stride.tolist()
    for name in ("x_m", "y_m", "z_m"):
        assert np.abs(getattr(got, name) - getattr(want, name)).max() < 1e-9, name
    assert np.abs(got.yaw_rad - want.yaw_rad).max() < 1e-12


def _assert_batch_window(rec: ImuRecording, h: StreamHealth) -> None:
    """The stream counts its windows in the start's step; the batch in the recording's."""
    assert h.step_s is not None
    assert h.window_samples == window_samples(rec.t_s, DEFAULTS.stance_window_s)
    assert round(DEFAULTS.still_window_s / h.step_s) == \
        window_samples(rec.t_s, DEFAULTS.still_window_s)


@needs_data
def test_one_sample_at_a_time_gives_the_batch_footfalls() -> None:
    rec = _rec("gdinav-33")
    saturated = np.random.default_rng(3).random(len(rec)) < 0.01  # counted per stride
    rec = ImuRecording(rec.t_s, rec.gyro_rad_s, rec.accel_m_s2, saturated=saturated)
    want = run_pdr(rec).footfalls
    got, h = _streamed(rec.t_s, rec.gyro_rad_s, rec.accel_m_s2, "one", saturated)
    _assert_batch_window(rec, h)
    _assert_same(got, want)
    assert got.t_s.tolist() == want.t_s.tolist()
    # the batch's last footfall counts to the end of the recording, the stream's to itself
    assert got.saturated[:-1].tolist() == want.saturated[:-1].tolist()
    assert got.saturated.sum() == saturated[:got.sample[-1] + 1].sum()
    assert h.state == "finished" and h.start_sample == 0 and h.samples == len(rec)


@needs_data
@pytest.mark.parametrize("name", WALKS)
def test_random_chunks_give_the_batch_footfalls_on_every_walk(name: str) -> None:
    rec = _rec(name)
    want = run_pdr(rec).footfalls
    for seed in (1, 2):
        got, h = _streamed(rec.t_s, rec.gyro_rad_s, rec.accel_m_s2, "random", seed=seed)
        _assert_batch_window(rec, h)
        _assert_same(got, want)


def _standstill_then_steps(seconds_still: float = 2.0, steps: int = 6, rate_hz: float = 200.0
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A synthetic foot: still, then a swing each second (gyro about y, a force bump)."""
    rng = np.random.default_rng(4)
    n = int((seconds_still + steps) * rate_hz)
    t = np.arange(n) / rate_hz
    gyro = 0.003 * rng.standard_normal((n, 3)) + 0.01
    accel = np.array([0.3, -0.2, 9.8]) + 0.02 * rng.standard_normal((n, 3))
    phase = (t - seconds_still) % 1.0
    swing = (t >= seconds_still) & (phase < 0.4)
    gyro[swing, 1] += 5.0 * np.sin(np.pi * phase[swing] / 0.4)
    accel[swing, 0] += 8.0 * np.sin(2 * np.pi * phase[swing] / 0.4)
    return t, gyro, accel


def test_a_synthetic_walk_streams_as_the_batch_runs_it() -> None:
    t, gyro, accel = _standstill_then_steps()
    want = run_pdr(ImuRecording(t, gyro, accel)).footfalls
    assert len(want) == 7
    for chunks in ("one", "random", "all"):
        got, h = _streamed(t, gyro, accel, chunks)
        _assert_same(got, want)
        assert h.held_samples < 400


def _with(rec: ImuRecording, at: int, t_s: float, gyro: list[float] | np.ndarray,
          accel: list[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The walk's samples with one more inserted before sample `at`."""
    return (np.insert(rec.t_s, at, t_s), np.insert(rec.gyro_rad_s, at, gyro, axis=0),
            np.insert(rec.accel_m_s2, at, accel, axis=0))


BAD = {  # name: (counter, the bad sample inserted before sample k of a walk)
    "nan gyro": ("invalid", lambda r, k: _with(r, k, r.t_s[k] - 1e-4, [np.nan, 0, 0],
                                               r.accel_m_s2[k])),
    "inf accel": ("invalid", lambda r, k: _with(r, k, r.t_s[k] - 1e-4, r.gyro_rad_s[k],
                                                [0, -np.inf, 9.8])),
    "nan time": ("invalid", lambda r, k: _with(r, k, np.nan, r.gyro_rad_s[k], r.accel_m_s2[k])),
    "gyro beyond any sensor": ("invalid", lambda r, k: _with(
        r, k, r.t_s[k] - 1e-4, [0, 1000.5, 0], r.accel_m_s2[k])),
    "accel beyond any sensor": ("invalid", lambda r, k: _with(
        r, k, r.t_s[k] - 1e-4, r.gyro_rad_s[k], [0, 0, 1.0001e4])),
    "repeated time": ("time_not_increasing", lambda r, k: _with(
        r, k, r.t_s[k - 1], r.gyro_rad_s[k], r.accel_m_s2[k])),
    "time back": ("time_not_increasing", lambda r, k: _with(
        r, k, r.t_s[k - 50], r.gyro_rad_s[k], r.accel_m_s2[k])),
    "exact copy": ("duplicates", lambda r, k: _with(r, k, r.t_s[k - 1], r.gyro_rad_s[k - 1],
                                                    r.accel_m_s2[k - 1])),
    "time far ahead": ("time_outliers", lambda r, k: _with(
        r, k, r.t_s[k] + 3600.0, r.gyro_rad_s[k], r.accel_m_s2[k])),
}
COUNTERS = ("invalid", "time_not_increasing", "duplicates", "time_outliers", "gaps")


@needs_data
@pytest.mark.parametrize("name", BAD)
@pytest.mark.parametrize("at", [150, 5000])  # in the start standstill; in the walk
def test_a_bad_sample_is_counted_and_dropped_and_the_footfalls_do_not_change(
        name: str, at: int) -> None:
    rec = _rec("gdinav-33")
    clean, _ = _streamed(rec.t_s, rec.gyro_rad_s, rec.accel_m_s2)
    counter, bad = BAD[name]
    got, h = _streamed(*bad(rec, at))
    _assert_same(got, clean)
    assert {c: getattr(h, c) for c in COUNTERS} == {c: int(c == counter) for c in COUNTERS}
    assert h.samples == len(rec) and h.state == "finished"


@needs_data
def test_a_gap_is_closed_up_as_the_batch_closes_it_and_counted() -> None:
    rec = _rec("gdinav-33")
    t = rec.t_s.copy()
    t[6000:] += 1.0  # a second lost mid-walk
    want = run_pdr(ImuRecording(t, rec.gyro_rad_s, rec.accel_m_s2)).footfalls
    got, h = _streamed(t, rec.gyro_rad_s, rec.accel_m_s2)
    _assert_same(got, want)
    assert h.gaps == 1 and h.gap_time_s == pytest.approx(1.005, abs=1e-3)
    assert h.time_outliers == 0


@needs_data
def test_a_wearer_who_starts_walking_is_tracked_from_the_first_standstill() -> None:
    rec = _rec("gdinav-33")
    end = int(np.argmin(run_pdr(rec).stance))  # the start standstill's end
    walk = slice(end, end + 3000)  # 15 s of walking, then the whole walk from its standstill
    step = float(np.median(np.diff(rec.t_s)))
    t = np.r_[rec.t_s[walk], rec.t_s[walk][-1] + step + rec.t_s - rec.t_s[0]]
    gyro, accel = np.r_[rec.gyro_rad_s[walk], rec.gyro_rad_s], \
        np.r_[rec.accel_m_s2[walk], rec.accel_m_s2]
    st = FootPdrStream()
    assert st.push_many(t[:3000], gyro[:3000], accel[:3000]) == []
    h = st.health()
    assert h.state == WAITING and h.standstill_failures > 10
    assert h.error.startswith("no standstill at the start: ")
    assert h.held_samples < 200  # a failed attempt keeps nothing
    out = st.push_many(t[3000:], gyro[3000:], accel[3000:]) + st.finish()
    h = st.health()
    assert h.start_sample is not None and 2900 < h.start_sample < 3100  # near the join
    want = run_pdr(ImuRecording(t[h.start_sample:], gyro[h.start_sample:],
                                accel[h.start_sample:])).footfalls
    _assert_same(footfalls_of(out), want, offset=h.start_sample)
    assert len(want) == len(run_pdr(rec).footfalls)


def test_no_standstill_waits_with_run_pdrs_words_and_never_raises() -> None:
    t, gyro, accel = _standstill_then_steps(seconds_still=0.0, steps=3)
    gyro[:, 1] += 4.0 * np.sin(2 * np.pi * t)  # a foot that never stands still
    with pytest.raises(ValueError) as batch:
        run_pdr(ImuRecording(t, gyro, accel))
    st, first_error = FootPdrStream(), ""
    for k in range(len(t)):
        assert st.push(t[k], gyro[k], accel[k]) == []
        if not first_error and st.health().error:
            first_error = st.health().error
    # the unit hint reads what the attempt had (0.35 s here), run_pdr the first 0.5 s
    assert re.sub(r"\d+\.\d+", "#", first_error) == re.sub(r"\d+\.\d+", "#", str(batch.value))
    assert "(--gyro-unit deg/s)?" in first_error
    assert st.finish() == []
    h = st.health()
    assert h.state == "finished" and h.start_sample is None and h.standstill_failures > 1


@needs_data
def test_a_standing_start_longer_than_bias_max_s_holds_at_most_that_and_matches() -> None:
    rec = _rec("gdinav-33")
    n, reps = 300, 30  # the first 1.5 s repeated: 45 s standing, bias_max_s is 25
    step = float(np.median(np.diff(rec.t_s)))
    t = np.r_[np.arange(n * reps) * step, rec.t_s[n:] - rec.t_s[n] + n * reps * step]
    gyro = np.r_[np.tile(rec.gyro_rad_s[:n], (reps, 1)), rec.gyro_rad_s[n:]]
    accel = np.r_[np.tile(rec.accel_m_s2[:n], (reps, 1)), rec.accel_m_s2[n:]]
    want = run_pdr(ImuRecording(t, gyro, accel)).footfalls
    st, out, held = FootPdrStream(), [], []
    for k in range(0, len(t), 100):
        out += st.push_many(t[k:k + 100], gyro[k:k + 100], accel[k:k + 100])
        held.append(st.health().held_samples)
    _assert_same(footfalls_of(out + st.finish()), want)
    assert max(held) <= DEFAULTS.bias_max_s / step + 100
    assert st.health().state == "finished"
    assert max(held[n * reps // 100:]) < 600  # walking: the stance and the filter's batch


def test_times_in_ms_are_no_standstill_but_a_clear_error() -> None:
    t, gyro, accel = _standstill_then_steps()
    st = FootPdrStream()
    assert st.push_many(t * 1000.0, gyro, accel) + st.finish() == []
    h = st.health()
    assert "are the times in ms, us or ns" in h.error and h.start_sample is None


def test_pushes_after_finish_are_counted_and_wrong_shapes_raise() -> None:
    t, gyro, accel = _standstill_then_steps(steps=1)
    st = FootPdrStream()
    assert len(st.push_many(t, gyro, accel) + st.finish()) == 2
    assert st.finish() == [] and st.push(t[-1] + 1.0, gyro[0], accel[0]) == []
    assert st.health().after_finish == 1
    with pytest.raises(ValueError, match=r"must be \(N,\), \(N, 3\), \(N, 3\), \(N,\)"):
        FootPdrStream().push_many(t, gyro[:, :2], accel)
    with pytest.raises(ValueError, match="max_gap_s"):
        FootPdrStream(max_gap_s=0.0)
    assert FootPdrStream().health().state == WAITING != TRACKING


def _corrupted(rec: ImuRecording, seed: int, clean_from: int
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The walk with bad samples inserted before samples 1..clean_from-1, about one in 30: a
    NaN or inf cell, a value beyond any sensor, the time before repeated or stepped back, an
    exact copy of the sample before, a lone time far ahead, and (after the start standstill)
    bursts of 2-50 samples of garbage (times near the walk's, values up to 3000, NaN cells)
    or of 10-100 samples lost (a gap). Returns the rows to push (t, gyro, accel)."""
    rng = np.random.default_rng(seed)
    rows = np.column_stack([rec.t_s, rec.gyro_rad_s, rec.accel_m_s2])
    out, lost = [rows[0]], 0
    for k in range(1, len(rows)):
        if lost:
            lost -= 1
            continue
        if k < clean_from and rng.random() < 1 / 30:
            bad, kind = rows[k].copy(), int(rng.integers(8))
            if kind == 0:
                bad[rng.integers(7)] = rng.choice([np.nan, np.inf, -np.inf])
            elif kind == 1:
                bad[1 + rng.integers(6)] = rng.choice([-1, 1]) * 10.0 ** rng.uniform(4, 300)
            elif kind == 2:
                bad[0] = out[-1][0]
            elif kind == 3:
                bad[0] = out[-1][0] - rng.uniform(0, 5)
            elif kind == 4:
                bad = out[-1].copy()
            elif kind == 5:
                bad[0] += 10.0 ** rng.uniform(1, 12)
            elif k > 3000 and kind == 7:
                lost = int(rng.integers(10, 101))
                continue
            elif k > 3000:
                for _ in range(int(rng.integers(2, 51))):
                    junk = np.r_[rows[k, 0] + rng.uniform(-0.02, 0.02),
                                 rng.standard_normal(6) * 10.0 ** rng.uniform(-3, 3.5, 6)]
                    junk[rng.random(7) < 0.05] = np.nan
                    out.append(junk)
            out.append(bad)
        out.append(rows[k])
    pushed = np.array(out)
    return pushed[:, 0], pushed[:, 1:4], pushed[:, 4:7]


@needs_data
@pytest.mark.parametrize("name", ["gdinav-33", "gdinav-31", "xio-short"])
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_random_corruption_never_raises_and_the_stream_recovers(name: str, seed: int) -> None:
    rec = _rec(name)
    clean = run_pdr(rec).footfalls
    clean_from = int(clean.sample[len(clean) // 2])  # the walk's second half is clean
    t, gyro, accel = _corrupted(rec, seed, clean_from)
    st, one, held = FootPdrStream(), [], []
    for k in range(len(t)):
        one += st.push(t[k], gyro[k], accel[k])
        if k % 250 == 0:
            held.append(st.health().held_samples)
    one = footfalls_of(one + st.finish())
    h = st.health()
    chunks, h_chunks = _streamed(t, gyro, accel, "random", seed=seed)
    assert h.samples + h.invalid + h.time_not_increasing + h.duplicates + h.time_outliers \
        == len(t)
    assert min(h.invalid, h.time_not_increasing, h.duplicates, h.time_outliers, h.gaps) > 0
    assert h == h_chunks  # one by one and in chunks: the same samples taken, the same counts
    assert all(np.array_equal(getattr(one, f), getattr(chunks, f)) for f in Footfall.__slots__)
    assert h.state == "finished" and h.start_sample == 0 and max(held) < 5000
    assert np.diff(one.sample).min() > 0 and one.stride.tolist() == list(range(len(one)))
    for f in ("t_s", "x_m", "y_m", "z_m", "yaw_rad"):
        assert np.isfinite(getattr(one, f)).all(), f
    # after the corruption the walk's footfalls come as they come without it
    late = clean.t_s > rec.t_s[clean_from] + 2.0
    assert abs(np.sum(one.t_s > rec.t_s[clean_from] + 2.0) - late.sum()) <= 1
    assert late.sum() >= 5


@pytest.mark.parametrize("args", [
    ("1.0", [0, 0, 0], [0, 0, 9.8]), (None, [0, 0, 0], [0, 0, 9.8]),
    (True, [0, 0, 0], [0, 0, 9.8]), (1.0, "abc", [0, 0, 9.8]), (1.0, None, [0, 0, 9.8]),
    (1.0, [0, 0], [0, 0, 9.8]), (1.0, [0, 0, 0, 0], [0, 0, 9.8]),
    (1.0, [None, 0, 0], [0, 0, 9.8]), (1.0, [0, 0, 0], ["0", "0", "9.8"]),
    (1.0, [0, 0, 0], np.zeros((1, 3))), (1.0, [0, 0, [0]], [0, 0, 9.8]),
    (1.0, [0, 0, 0], [0, 0, 9.8], "yes"), (1.0, [0, 0, 0], [0, 0, 9.8], None),
])
def test_what_is_not_numbers_is_a_callers_mistake_and_changes_nothing(args: tuple) -> None:
    t, gyro, accel = _standstill_then_steps()
    want, _ = _streamed(t, gyro, accel, "one")
    st, out = FootPdrStream(), []
    for k in range(len(t)):
        out += st.push(t[k], gyro[k], accel[k])
        if k in (5, 700):  # in the start attempt; tracking
            before = st.health()
            assert before.state == (WAITING if k == 5 else TRACKING)
            with pytest.raises(ValueError, match=r"(t_s|gyro_rad_s|accel_m_s2|saturated) "):
                st.push(*args)
            assert st.health() == before
    _assert_same(footfalls_of(out + st.finish()), want)
    # numbers: ints and lists are samples
    assert FootPdrStream().push(1, [0, 0, 0], (0, 0, 10)) == []
    with pytest.raises(ValueError, match="gyro_rad_s is not an array of real numbers"):
        FootPdrStream().push_many([0.0], [["0", "0", "0"]], [[0, 0, 9.8]])


@needs_data
@pytest.mark.parametrize("chunks", ["one", "random"])
def test_a_clock_set_back_mid_walk_costs_its_first_tenth_of_a_second(chunks: str) -> None:
    """The tracker restarts mid-walk and its clock goes back 100 s: after 0.1 s of samples
    behind, the stream goes on with them, shifted onto its clock. The footfalls are those of
    the walk without that 0.1 s (closed up: one ordinary step), not a walk that stops."""
    rec = _rec("gdinav-33")
    t, k = rec.t_s.copy(), len(rec.t_s) // 2
    t[k:] -= 100.0
    got, health = _streamed(t, rec.gyro_rad_s, rec.accel_m_s2, chunks)
    m = int(np.searchsorted(rec.t_s[k:] - rec.t_s[k], 0.1))  # dropped: the run's first 0.1 s
    keep = np.r_[0:k, k + m:len(t)]
    shifted = rec.t_s[keep].copy()
    shifted[k:] -= rec.t_s[k + m - 1] - rec.t_s[k - 1]
    want, _ = _streamed(shifted, rec.gyro_rad_s[keep], rec.accel_m_s2[keep], "all")
    assert health.clock_resets == 1 and health.time_not_increasing == m
    _assert_same(got, want)
    assert np.abs(got.t_s - want.t_s).max() < 1e-9
    assert len(got) >= len(run_pdr(rec).footfalls) - 1 > 40


@needs_data
def test_two_corrupt_times_far_ahead_cost_a_tenth_of_a_second_not_the_walk() -> None:
    """Two times 1000 s ahead in a row confirm each other as a gap; the true samples after
    them are then behind, and after 0.1 s of them the clock is taken as set back."""
    rec = _rec("gdinav-33")
    t, k = rec.t_s.copy(), len(rec.t_s) // 2
    t[k:k + 2] += 1000.0
    got, health = _streamed(t, rec.gyro_rad_s, rec.accel_m_s2, "one")
    clean, _ = _streamed(rec.t_s, rec.gyro_rad_s, rec.accel_m_s2, "one")
    assert health.clock_resets == 1 and health.gaps == 1
    assert len(got) >= len(clean) - 1
    late = got.sample > k + 200
    assert late.sum() > 15  # footfalls go on after it


@needs_data
def test_a_few_samples_behind_are_dropped_not_taken_for_a_clock_set_back() -> None:
    rec = _rec("gdinav-33")
    k = len(rec.t_s) // 2
    step = float(np.median(np.diff(rec.t_s)))
    late = rec.t_s[k] - 5.0 + step * np.arange(10)  # ten stale samples, in order, 0.045 s
    t = np.insert(rec.t_s, k, late)
    gyro = np.insert(rec.gyro_rad_s, k, rec.gyro_rad_s[k:k + 10], axis=0)
    accel = np.insert(rec.accel_m_s2, k, rec.accel_m_s2[k:k + 10], axis=0)
    got, health = _streamed(t, gyro, accel, "one")
    clean, _ = _streamed(rec.t_s, rec.gyro_rad_s, rec.accel_m_s2, "one")
    assert health.clock_resets == 0 and health.time_not_increasing == 10
    _assert_same(got, clean)  # sample indices count samples taken: the stale ones are none


@needs_data
def test_repeated_stamps_are_dropped_not_taken_for_a_clock_set_back() -> None:
    """Every 8th stamp repeats the one before (a coarse or stuttering clock): those samples
    are dropped, as if never pushed; no run of them is taken for a clock set back."""
    rec = _rec("gdinav-33")
    t = rec.t_s.copy()
    rep = np.arange(8, len(t), 8)
    t[rep] = t[rep - 1]
    got, health = _streamed(t, rec.gyro_rad_s, rec.accel_m_s2, "one")
    keep = np.setdiff1d(np.arange(len(t)), rep)
    want, _ = _streamed(t[keep], rec.gyro_rad_s[keep], rec.accel_m_s2[keep], "all")
    assert health.clock_resets == 0 and health.time_not_increasing == len(rep)
    _assert_same(got, want)


@needs_data
def test_a_clock_set_back_is_found_also_with_coarse_stamps_after_it() -> None:
    """The tracker restarts and its new clock has 10 ms stamps at 200 Hz (every other one
    repeated): the run behind goes on over the repeats, the clock is reset once, and the
    walk goes on (before, the repeats broke every run and all later samples were dropped)."""
    rec = _rec("gdinav-33")
    t, k = rec.t_s.copy(), len(rec.t_s) // 2
    t[k:] = np.floor((t[k:] - 100.0) * 100.0) / 100.0
    got, health = _streamed(t, rec.gyro_rad_s, rec.accel_m_s2, "one")
    clean, _ = _streamed(rec.t_s, rec.gyro_rad_s, rec.accel_m_s2, "one")
    assert health.clock_resets == 1
    assert len(got) >= len(clean) - 3 and got.sample[-1] > k + 2000


@needs_data
def test_the_buffers_shrink_after_a_burst() -> None:
    """Twenty minutes pushed at once (a link catching up): once they are taken, the buffers
    are sized for what is held again (at most four times it, or 4 x 1024 rows), not for the
    burst, and live samples after it keep them so."""
    rec = _rec("gdinav-33")
    reps = 25  # the walk repeated, times shifted on: about 20 minutes
    t = np.concatenate([rec.t_s + i * (rec.t_s[-1] - rec.t_s[0] + 0.005) for i in range(reps)])
    gyro, accel = np.tile(rec.gyro_rad_s, (reps, 1)), np.tile(rec.accel_m_s2, (reps, 1))
    st = FootPdrStream()
    out = st.push_many(t[:-2000], gyro[:-2000], accel[:-2000])
    assert len(out) > 20 * 40
    assert len(st._buf.t) <= 4 * 1024 + 1  # noqa: SLF001 (the buffers' size: their memory)
    for k in range(len(t) - 2000, len(t)):
        st.push(t[k], gyro[k], accel[k])
    assert len(st._buf.t) <= 4 * 1024 + 1  # noqa: SLF001
    assert st.health().held_samples < 1024


def test_a_scalar_time_to_push_many_is_a_valueerror() -> None:
    with pytest.raises(ValueError, match="t_s is not an array of real numbers"):
        FootPdrStream().push_many(1.0, np.zeros((1, 3)), np.zeros((1, 3)))


def _jittery_standstill_then_steps() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A foot standing 2 s then stepping each second, sampled about every 0.05 s: steps of
    0.045 and 0.055 s alternate, so half of them are over max_gap_s = 0.05."""
    rng = np.random.default_rng(4)
    n = 8 * 20
    t = np.cumsum(np.r_[0.0, np.tile([0.045, 0.055], n // 2)[:n - 1]])
    gyro = 0.003 * rng.standard_normal((n, 3)) + 0.01
    accel = np.array([0.3, -0.2, 9.8]) + 0.02 * rng.standard_normal((n, 3))
    phase = (t - 2.0) % 1.0
    swing = (t >= 2.0) & (phase < 0.4)
    gyro[swing, 1] += 5.0 * np.sin(np.pi * phase[swing] / 0.4)
    accel[swing, 0] += 8.0 * np.sin(2 * np.pi * phase[swing] / 0.4)
    return t, gyro, accel


def test_half_the_steps_over_max_gap_s_is_the_sample_period_not_gaps() -> None:
    """An IMU slower than max_gap_s, jittering about it, is refused as the CSV reader
    refuses such a file, not tracked with every other step closed up as a gap."""
    t, gyro, accel = _jittery_standstill_then_steps()
    st = FootPdrStream()
    out = st.push_many(t, gyro, accel) + st.finish()
    h = st.health()
    assert out == []
    assert "more than max_gap_s=0.05 s" in h.error
    assert h.start_sample is None and h.window_samples is None and h.step_s is None
    assert h.standstill_failures >= 1


def _run_one_by_one(t: np.ndarray, gyro: np.ndarray, accel: np.ndarray
                    ) -> tuple[Footfalls, StreamHealth]:
    st = FootPdrStream()
    out = [f for k in range(len(t)) for f in st.push(t[k], gyro[k], accel[k])] + st.finish()
    return footfalls_of(out), st.health()


def test_a_repeated_stamp_after_a_gap_does_not_confirm_the_held_sample() -> None:
    """The sample after a gap waits for the next to confirm its time; a next one stamped
    the same (other values) does not: the held sample is a time outlier, dropped and
    counted, and two samples never go into the filter at one time."""
    t, gyro, accel = _standstill_then_steps()
    cut = slice(1000, 1040)  # a 0.2 s gap in the walk (mid-stance of the fourth step)
    t, gyro, accel = (np.delete(x, cut, axis=0) for x in (t, gyro, accel))
    k = 1000  # the first sample after the gap, then one more at its time, other values
    t2 = np.insert(t, k + 1, t[k])
    gyro2 = np.insert(gyro, k + 1, gyro[k] + 0.01, axis=0)
    accel2 = np.insert(accel, k + 1, accel[k] + 0.01, axis=0)
    got, h = _run_one_by_one(t2, gyro2, accel2)
    assert h.time_outliers == 1 and h.gaps == 1 and h.samples == len(t2) - 1
    # the same as the stream without the held sample: the repeat goes on in its place
    want, _ = _run_one_by_one(np.delete(t2, k), np.delete(gyro2, k, axis=0),
                              np.delete(accel2, k, axis=0))
    assert len(got) == len(want) > 3
    assert got.t_s.tolist() == want.t_s.tolist()
    assert np.abs(got.x_m - want.x_m).max() < 1e-12


def test_a_first_stance_shorter_than_stance_min_s_is_no_start_standstill() -> None:
    """A first stance shorter than stance_min_s is no stance phase, so no start standstill
    either (run_pdr refuses it): the stream starts at the first stance phase that is one."""
    # 0.5 s still at the start: longer than still_min_s (0.3 s), shorter than stance_min_s
    s = replace(DEFAULTS, stance_min_s=0.58)
    t, gyro, accel = _standstill_then_steps(seconds_still=0.5)
    with pytest.raises(ValueError, match="no standstill at the start"):
        run_pdr(ImuRecording(t, gyro, accel), s)
    st = FootPdrStream(s)
    out = st.push_many(t, gyro, accel) + st.finish()
    h = st.health()
    assert h.standstill_failures >= 1
    assert h.start_sample is not None and t[h.start_sample] > 0.5  # at a later stance
    k = h.start_sample  # from there on, the batch's footfalls
    want = run_pdr(ImuRecording(t[k:], gyro[k:], accel[k:]), s).footfalls
    got = footfalls_of(out)
    assert (got.sample - k).tolist() == want.sample.tolist()
