"""The live foot path (FootTracker: samples -> footfalls -> virtual gyro -> core -> corrected
footfalls) gives what `hde-link replay` gives for the same recording; the live virtual gyro
is the batch one; bad samples and refused strides change nothing else."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from hde_link.adapters.foot_pdr import Footfalls, footfalls_to_intervals
from hde_link.adapters.foot_stream import Footfall
from hde_link.adapters.gyro_drift import inject_gyro_drift

from hde_link.core import Interval
from hde_link.eval_foot import fit_rotation, read_stride_reference
from hde_link.foot_tracker import CorrectedFootfall, FootTracker, Stride, StrideIntervals
from hde_link.io.imu_csv import ImuRecording, read_imu_csv
from hde_link.io.paths import recorded_data_dir
from hde_link.profiles_load import load_profile
from hde_link.replay import Track
from hde_link.replay_foot import replay_recording

DATA = recorded_data_dir() / "foot"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason=f"recorded walks not found at {DATA}")
WALKS = ["gdinav-20", "gdinav-31", "gdinav-32", "gdinav-33", "gdinav-36", "xio-long",
         "xio-short"]
FOOT = load_profile("foot")


@cache
def _rec(name: str) -> ImuRecording:
    return read_imu_csv(DATA / f"{name}.imu.csv", lenient=True)


def _live(rec: ImuRecording, seed: int = 0, bad_at: int | None = None
          ) -> tuple[list[CorrectedFootfall], FootTracker]:
    """Push the recording in random chunks of 1-300 samples (a NaN sample pushed before
    sample `bad_at`, if given)."""
    tracker, out, k = FootTracker(FOOT.core, FOOT.pdr, rec.max_gap_s), [], 0
    rng = np.random.default_rng(seed)
    while k < len(rec.t_s):
        n = int(rng.integers(1, 301))
        if bad_at is not None and k <= bad_at < k + n:
            out += tracker.push_many(rec.t_s[k:bad_at], rec.gyro_rad_s[k:bad_at],
                                     rec.accel_m_s2[k:bad_at], rec.saturated[k:bad_at])
            out += tracker.push(rec.t_s[bad_at], np.full(3, np.nan), rec.accel_m_s2[bad_at])
            k = bad_at
            bad_at = None
            continue
        out += tracker.push_many(rec.t_s[k:k + n], rec.gyro_rad_s[k:k + n],
                                 rec.accel_m_s2[k:k + n], rec.saturated[k:k + n])
        k += n
    return out + tracker.finish(), tracker


def _assert_replayed(got: list[CorrectedFootfall], want: Track) -> None:
    assert [f.stride for f in got] == want.index.tolist()
    for name in ("heading_rad", "raw_heading_rad"):
        assert np.abs(np.array([getattr(f.pose, name) for f in got])
                      - getattr(want, name)).max() < 1e-12, name
    for name in ("x_m", "y_m", "raw_x_m", "raw_y_m"):
        assert np.abs(np.array([getattr(f.pose, name) for f in got])
                      - getattr(want, name)).max() < 1e-9, name


@needs_data
@pytest.mark.parametrize("walk", WALKS)
def test_the_live_path_gives_what_replay_gives(walk: str) -> None:
    rec = _rec(walk)
    want = replay_recording(rec, walk, FOOT.core, FOOT.pdr)
    got, tracker = _live(rec)
    _assert_replayed(got, want)
    health = tracker.health().core
    assert health.intervals == want.health.intervals == health.records == len(got) - 1
    assert health.compliant_intervals == want.health.compliant_intervals
    assert health.suspended_intervals == want.health.suspended_intervals
    assert health.rejected == 0 and health.last is not None and want.health.last is not None
    assert health.last.index == want.health.last.index


@needs_data
def test_a_poor_gyro_is_corrected_live_as_in_replay() -> None:
    """300 deg/h of drift injected into a real walk: the live track is replay's, and it
    stays nearer the walk's measured footprints than the raw one does (scored as `eval
    foot` scores: turned onto them about the start): 0.20 against 1.09 m at the end, 0.36
    against 0.43 m on average."""
    rec = inject_gyro_drift(_rec("gdinav-33"), 300.0, seed=1)
    want = replay_recording(rec, "gdinav-33", FOOT.core, FOOT.pdr)
    got, _ = _live(rec, seed=5)
    _assert_replayed(got, want)
    strides, ref = read_stride_reference(DATA / "gdinav-33.reference.csv", len(got) - 1)

    def off_m(x: str, y: str) -> np.ndarray:
        """Distance to the footprints at the reference's strides after the first, m."""
        xy = np.array([[getattr(f.pose, x), getattr(f.pose, y)] for f in got])
        xy = (xy - xy[0])[strides]
        turn, _ = fit_rotation(xy, ref)
        return np.hypot(*(xy @ turn.T - ref).T)[1:]

    corrected, raw = off_m("x_m", "y_m"), off_m("raw_x_m", "raw_y_m")
    assert corrected[-1] < 0.4 * raw[-1] and corrected.mean() < raw.mean()


@needs_data
def test_a_stream_without_a_stride_gives_footfall_0_as_replay_does() -> None:
    rec = _rec("gdinav-33")
    still = rec.t_s < rec.t_s[0] + 2.0  # standing only
    short = ImuRecording(rec.t_s[still], rec.gyro_rad_s[still], rec.accel_m_s2[still])
    want = replay_recording(short, "still", FOOT.core, FOOT.pdr)
    got, tracker = _live(short)
    assert len(got) == len(want.index) == 1
    _assert_replayed(got, want)
    assert tracker.finish() == [] and tracker.health().core.records == 0


@needs_data
def test_a_bad_sample_changes_nothing_but_a_counter() -> None:
    rec = _rec("gdinav-33")
    clean, _ = _live(rec)
    got, tracker = _live(rec, bad_at=len(rec.t_s) // 2)
    assert got == clean
    assert tracker.health().pdr.invalid == 1


def _footfalls(xy: list[tuple[float, float]]) -> list[Footfall]:
    return [Footfall(i, 10 * i, 0.5 * i, x, y, 0.0, 0.0, 0, 0.5 * i) for i, (x, y) in enumerate(xy)]


@pytest.mark.parametrize("xy", [
    [(0, 0), (0.7, 0.05), (1.4, 0.2), (1.45, 0.2), (1.5, 0.9), (0.8, 1.6), (0.1, 0.9)],
    [(0, 0), (0.02, 0.01), (0.05, 0.0), (0.6, 0.6), (0.6, 1.3), (-0.1, 1.3), (-0.8, 1.2)],
    [(0, 0), (0.02, 0.01), (0.05, 0.0)],  # no stride long enough: heading 0
    [(0, 0), (-0.7, -0.01), (-1.4, 0.01), (-2.1, -0.01)],  # along +-180 deg
    [(0, 0), (1, 0), (0, 0), (1, 0)],  # exact half turns: wrapped as the batch wraps them
])
def test_the_live_virtual_gyro_is_the_batch_one(xy: list[tuple[float, float]]) -> None:
    ffs = _footfalls(xy)
    want, psi0 = footfalls_to_intervals(Footfalls(
        np.arange(len(ffs)), np.array([f.sample for f in ffs]), np.array([f.t_s for f in ffs]),
        np.array([f.x_m for f in ffs]), np.array([f.y_m for f in ffs]), np.zeros(len(ffs)),
        np.zeros(len(ffs))))
    live = StrideIntervals()
    got = [s for f in ffs for s in live.push(f)] + live.finish()
    assert live.psi0_rad == pytest.approx(psi0, abs=1e-12)
    assert [s.interval.index for s in got] == [iv.index for iv in want]
    for s, iv in zip(got, want, strict=True):
        for name in ("duration_s", "dpsi_rad", "length_m"):
            assert getattr(s.interval, name) == pytest.approx(getattr(iv, name), abs=1e-12)
    raw = psi0 + np.cumsum([iv.dpsi_rad for iv in want])
    assert [s.raw_heading_rad for s in got] == pytest.approx(raw.tolist(), abs=1e-12)


@needs_data
def test_a_stride_the_core_refuses_is_counted_and_keeps_the_last_correction() -> None:
    rec = _rec("gdinav-33")
    tracker = FootTracker(FOOT.core, FOOT.pdr, rec.max_gap_s)
    out = tracker.push_many(rec.t_s, rec.gyro_rad_s, rec.accel_m_s2)
    last, before = out[-1].pose, tracker.health().core
    offset = last.heading_rad - last.raw_heading_rad
    assert abs(offset) > 1e-3  # the walk was corrected
    ff = Footfall(out[-1].stride + 1, out[-1].sample + 200, out[-1].t_s + 3e6, 0, 0, 0, 0, 0,
                  out[-1].t_s + 3e6)
    month = Stride(ff, Interval(ff.stride, 3e6, 0.1, 0.7), last.raw_heading_rad + 0.1)
    got = tracker._apply([month])  # noqa: SLF001 (a time a month late: beyond the core)
    pose = got[0].pose
    assert pose.heading_rad == pytest.approx(last.raw_heading_rad + 0.1 + offset, abs=1e-12)
    assert pose.x_m == pytest.approx(last.x_m + 0.7 * np.cos(pose.heading_rad))
    after = tracker.health().core
    assert after.rejected == 1 and after.intervals == before.intervals
    assert after.records == before.records  # as a Tracker counts a refused record


def test_a_simulated_walkers_stream_sample_by_sample_is_replays_track() -> None:
    """The simulator's samples as a link hands them over, one by one, every 97th broken (a
    NaN, an inf, a sample beyond any sensor): the corrected footfalls are those of the
    stream without the broken samples, and replay's of the recording without them."""
    from hde_link.sitl.scenario import scenario_from_dict
    from hde_link.sitl.simulation import simulate
    from hde_link.sitl.streaming import samples

    sc = scenario_from_dict({"name": "t", "building": "office", "mover": "imu_walker",
                             "behaviour": "corridor", "sensor": "nimu", "duration_s": 150,
                             "seed": 2, "bias_time_s": 25,
                             "start": {"position_m": [0, 5], "heading_deg": 0}})
    rec = simulate(sc)
    stream = list(samples(rec))
    broken = set(range(96, len(stream), 97))
    bad = ((np.nan, 0.0, 0.0), (0.0, np.inf, 0.0), (2000.0, 0.0, 0.0))

    def run(with_broken: bool) -> tuple[list[CorrectedFootfall], FootTracker]:
        tracker, out = FootTracker(FOOT.core, FOOT.pdr), []
        for k, s in enumerate(stream):
            if k in broken and not with_broken:
                continue
            gyro = bad[k // 97 % 3] if k in broken else s.gyro_rad_s
            out += tracker.push(s.t_s, np.array(gyro), np.array(s.accel_m_s2))
        return out + tracker.finish(), tracker

    got, tracker = run(True)
    assert tracker.health().pdr.invalid == len(broken) > 200
    assert len(got) > 100 and got == run(False)[0]
    keep = np.array([k not in broken for k in range(len(stream))])
    imu = rec.imu
    assert imu is not None
    clean = ImuRecording(imu.t_s[keep], imu.gyro_rad_s[keep], imu.accel_m_s2[keep])
    _assert_replayed(got, replay_recording(clean, "t", FOOT.core, FOOT.pdr))


@needs_data
def test_an_hours_gap_live_is_no_hour_of_drift() -> None:
    """The link lost for an hour mid-walk: the stride over the gap lasts what the PDR
    integrated, live as in replay, so the corrected track is the one without the gap (an
    hour of the foot profile's drift on that stride turned it 1.7 m off)."""
    rec = _rec("gdinav-33")
    t = rec.t_s.copy()
    t[len(t) // 2:] += 3600.0
    late = ImuRecording(t, rec.gyro_rad_s, rec.accel_m_s2, max_gap_s=rec.max_gap_s)
    got, tracker = _live(late)
    clean, _ = _live(rec)
    assert tracker.health().pdr.gaps == 1
    for a, b in zip(got, clean, strict=True):
        assert abs(a.pose.heading_rad - b.pose.heading_rad) < np.radians(0.5)
        assert np.hypot(a.pose.x_m - b.pose.x_m, a.pose.y_m - b.pose.y_m) < 0.1
    _assert_replayed(got, replay_recording(late, "late", FOOT.core, FOOT.pdr))
