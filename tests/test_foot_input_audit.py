"""Bad foot input found by the second audit: gaps and lone time outliers in lenient reading,
a column named twice, files that are not regular files, recordings and settings given to the
API directly, a stride beyond any walker, a slow IMU."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest
from hde_link.adapters.foot_pdr import PdrSettings, dead_reckon, run_pdr

from hde_link.cli import main
from hde_link.io.errors import InputError
from hde_link.io.imu_csv import ImuRecording, read_imu_csv, reading_notes
from hde_link.replay_foot import replay_imu_csv

HEADER = "t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2"


def _walk_lines(data_dir: Path) -> list[str]:
    return (data_dir / "foot" / "gdinav-33.imu.csv").read_text().splitlines()


def _with_times(lines: list[str], change) -> list[str]:
    """The lines with the time of data row k (0-based) changed by change(k, t) (None: kept)."""
    out = [lines[0]]
    for k, line in enumerate(lines[1:]):
        t, rest = line.split(",", 1)
        new = change(k, float(t))
        out.append(line if new is None else f"{new:.6f},{rest}")
    return out


def _write(path: Path, lines: list[str]) -> Path:
    path.write_text("\n".join(lines) + "\n")
    return path


def _replay(path: Path, lenient: bool = True):
    from hde_link.core import settings_for

    return replay_imu_csv(path, settings_for("foot"), lenient=lenient)


def test_a_gap_in_a_lenient_walk_is_closed_up_not_integrated(tmp_path: Path,
                                                              data_dir: Path) -> None:
    lines = _walk_lines(data_dir)
    clean = _replay(_write(tmp_path / "clean.imu.csv", lines))
    gap = _write(tmp_path / "gap.imu.csv",
                 _with_times(lines, lambda k, t: t + 5.0 if k >= 5000 else None))
    track = _replay(gap)
    # 5 s of hole, integrated, made 179 m of a 64 m walk: closed up, the walk is the same
    assert float(track.distance_m[-1]) == pytest.approx(float(clean.distance_m[-1]), rel=0.01)
    assert math.degrees(abs(track.raw_heading_rad[-1] - clean.raw_heading_rad[-1])) < 1.0
    assert any("1 gap(s) in time closed up" in n and "5 s in all" in n for n in track.notes)
    with pytest.raises(ValueError, match=r"gap of 5.00\d s"):
        _replay(gap, lenient=False)


def test_a_lone_time_far_ahead_is_dropped_not_the_good_samples_after_it(
        tmp_path: Path, data_dir: Path) -> None:
    lines = _walk_lines(data_dir)
    path = _write(tmp_path / "o.imu.csv", _with_times(lines, lambda k, t: 30.0 if k == 5000
                                                       else None))
    rec = read_imu_csv(path, lenient=True)
    assert rec.repairs["time_outliers"] == 1 and rec.repairs["backward_timestamps"] == 0
    assert len(rec) == len(lines) - 2 and rec.repairs["gaps"] == 0
    clean = _replay(_write(tmp_path / "clean.imu.csv", lines))
    assert float(_replay(path).distance_m[-1]) == pytest.approx(float(clean.distance_m[-1]),
                                                               rel=0.01)
    # strict: the error names the line that is wrong, not the good one after it
    with pytest.raises(ValueError, match=r"line 5002, column t_s: timestamp 30.0 is ahead of "
                                         r"the samples on both sides"):
        read_imu_csv(path)


def test_a_clock_that_goes_back_for_good_still_drops_what_is_behind(tmp_path: Path) -> None:
    rows = [f"{0.005 * k:.3f},0,0,0,0,0,9.8" for k in range(10)]
    rows += [f"{0.005 * k:.3f},0,0,0,0,0,9.8" for k in range(3, 8)]  # back, then behind
    rec = read_imu_csv(_write(tmp_path / "b.csv", [HEADER, *rows]), lenient=True)
    assert len(rec) == 10 and rec.repairs["backward_timestamps"] == 5
    assert rec.repairs["time_outliers"] == 0


@pytest.mark.parametrize("header", [
    "gz_rad_s," + HEADER, HEADER + ",t_s",
])
def test_a_column_named_twice_is_an_error_naming_it(tmp_path: Path, header: str) -> None:
    rows = [",".join(["0.1"] * (header.count(",") + 1))] * 3
    # as every error of an IMU CSV's header and cells: `FILE: line N: ...`
    with pytest.raises(ValueError, match=r"w.csv: line 1: column\(s\) (gz_rad_s|t_s) stand "
                                         r"twice"):
        read_imu_csv(_write(tmp_path / "w.csv", [header, *rows]), lenient=True)


def test_an_intervals_csv_with_a_column_named_twice_is_an_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path / "d.intervals.csv", ["dpsi_rad,index,t_s,dpsi_rad,length_m",
                                                 "0,0,0,0,0", "0.5,1,1,0.1,0.7"])
    assert main(["replay", str(path)]) == 2
    assert "column(s) dpsi_rad stand twice in the header" in capsys.readouterr().err


@pytest.mark.parametrize("fmt", ["intervals", "imu-csv", "carmen", None])
def test_a_device_a_pipe_or_a_folder_is_not_read(tmp_path: Path, fmt: str | None,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    pipe = tmp_path / "p.imu.csv"
    os.mkfifo(pipe)  # no writer: reading it would wait for ever
    for path in ("/dev/zero", str(pipe), str(tmp_path)):
        argv = ["replay", path] + (["--format", fmt] if fmt else [])
        assert main(argv) == 2
        assert "not a regular file" in capsys.readouterr().err


def _recording(n: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(n) * 0.005
    return t, np.zeros((n, 3)), np.tile([0.0, 0.0, 9.8], (n, 1))


@pytest.mark.parametrize(("change", "named"), [
    (lambda t, g, a: (t, g[:, :2], a), "gyro_rad_s: shape"),
    (lambda t, g, a: (t, np.c_[g, g[:, :1]], a), "gyro_rad_s: shape"),
    (lambda t, g, a: (t, g, a[:-1]), "accel_m_s2: shape"),
    (lambda t, g, a: (t, np.where(np.arange(len(t))[:, None] == 50, np.nan, g), a),
     "gyro_rad_s: .* finite"),
    (lambda t, g, a: (t, g, np.where(np.arange(len(t))[:, None] == 5, np.inf, a)),
     "accel_m_s2: .* finite"),
    (lambda t, g, a: (t[::-1].copy(), g, a), "t_s: .* strictly increasing"),
    (lambda t, g, a: (np.r_[t[:10], t[:-10]], g, a), "t_s: .* strictly increasing"),
    (lambda t, g, a: (t[:1], g[:1], a[:1]), "t_s: 1 sample time"),
    (lambda t, g, a: (t.astype(str), g, a), "t_s: must be a 1-D array of real numbers"),
    (lambda t, g, a: (t, g.astype(complex), a), "gyro_rad_s: must be a 2-D array of real"),
    (lambda t, g, a: (t, g, a > 0), "accel_m_s2: must be a 2-D array of real"),
])
def test_a_recording_the_pdr_cannot_read_is_refused_by_name(change, named: str) -> None:
    with pytest.raises(ValueError, match=named):
        ImuRecording(*change(*_recording()))


def test_a_recording_built_from_lists_and_ints_is_taken_as_floats() -> None:
    t, g, a = _recording()
    rec = ImuRecording(list(range(len(t))), g.astype(int), a.tolist())
    assert rec.t_s.dtype == rec.gyro_rad_s.dtype == rec.accel_m_s2.dtype == np.float64
    assert rec.gyro_rad_s.flags.c_contiguous and len(run_pdr(rec).footfalls) >= 1


@pytest.mark.parametrize(("key", "value", "named"), [
    ("stance_window_s", 1e300, "stance_window_s: 1e\\+300 must be a number >= 1e-09 and at most 2"),
    ("gyro_noise_rad_s_sqrt_hz", 1e200, "gyro_noise_rad_s_sqrt_hz: 1e\\+200 must be"),
    ("initial_tilt_std_rad", 1e300, "initial_tilt_std_rad: 1e\\+300 must be"),
    ("min_stride_m", 1e9, "min_stride_m: 1000000000.0 must be a number >= 0 and at most 10"),
    ("still_min_s", True, "still_min_s is not a real number"),
    ("bias_max_s", "25", "bias_max_s is not a real number"),
])
def test_a_pdr_setting_beyond_any_gait_or_sensor_is_refused(key: str, value: object,
                                                             named: str) -> None:
    with pytest.raises(ValueError, match=named):
        PdrSettings(**{key: value})


@pytest.mark.parametrize("late_s", [3600.0, 3e6])
def test_a_gap_of_an_hour_or_a_month_is_no_drift_of_that_long(
        tmp_path: Path, data_dir: Path, late_s: float) -> None:
    """Samples from mid-walk on an hour (or the last one a month) late: the PDR closes the
    gap up, and the stride over it lasts what the PDR integrated, not the gap (an hour of
    the foot profile's drift turned the corrected heading by 157 deg after a day; a month
    was refused as beyond any walker). The corrected track is the one without the gap."""
    lines = _walk_lines(data_dir)
    at = len(lines) - 2 if late_s > 1e6 else 5000
    clean = _replay(_write(tmp_path / "clean.imu.csv", lines))
    track = _replay(_write(tmp_path / "late.imu.csv",
                           _with_times(lines, lambda k, t: t + late_s if k >= at else None)))
    assert any("1 gap(s) in time closed up by the PDR" in n for n in track.notes)
    assert np.abs(np.degrees(track.heading_rad - clean.heading_rad)).max() < 0.5
    assert np.hypot(track.x_m - clean.x_m, track.y_m - clean.y_m).max() < 0.1


def test_a_stride_beyond_any_walker_names_the_stride_and_its_row(data_dir: Path) -> None:
    """An accelerometer stuck at 3000 m/s^2 for 2 s makes a stride of 9 km: the core refuses
    it, and the error names the stride and the data row it ends at."""
    from hde_link.core import settings_for
    from hde_link.replay_foot import replay_recording

    rec = read_imu_csv(data_dir / "foot" / "gdinav-33.imu.csv", lenient=True)
    accel, k = rec.accel_m_s2.copy(), len(rec.t_s) // 2
    accel[k:k + 400] = [3000.0, 0.0, 9.8]
    stuck = ImuRecording(rec.t_s, rec.gyro_rad_s, accel, file_row=rec.file_row)
    with pytest.raises(InputError, match=r"x.imu.csv: stride \d+, ending at data row \d+, "
                                         r"is beyond any walker: length_m 9\d{3}\.\d+ is "
                                         r"outside 0 .. 1000"):
        replay_recording(stuck, "x.imu.csv", settings_for("foot"))


def test_a_slow_imu_is_replayed_with_a_note(tmp_path: Path, data_dir: Path) -> None:
    lines = _walk_lines(data_dir)
    path = _write(tmp_path / "slow.imu.csv", [lines[0], *lines[1::10]])  # 20 Hz
    from hde_link.core import settings_for
    from hde_link.replay_foot import ImuCsvOptions

    track = replay_imu_csv(path, settings_for("foot"), options=ImuCsvOptions(max_gap_s=0.06))
    assert any("IMU at 20 Hz, below the 100 Hz" in n for n in track.notes)
    assert not any("Hz, below" in n for n in _replay(_write(tmp_path / "w.imu.csv",
                                                            lines)).notes)


def test_dead_reckon_wants_one_heading_per_stride() -> None:
    with pytest.raises(ValueError, match=r"4 headings for 2 strides"):
        dead_reckon(np.ones(2), [[0.0, 0.0], [0.0, 0.0]])
    x, y = dead_reckon(np.ones(2), [0.0, math.pi / 2])
    assert (x[-1], y[-1]) == pytest.approx((1.0, 1.0))


def _scaled(lines: list[str], columns: slice, factor: float) -> list[str]:
    out = [lines[0]]
    for line in lines[1:]:
        cells = line.split(",")
        cells[columns] = [repr(float(c) * factor) for c in cells[columns]]
        out.append(",".join(cells))
    return out


@pytest.mark.parametrize(("columns", "factor", "argv", "hint"), [
    (slice(1, 4), 180 / math.pi, [], r"gyro reads 3.9\d rad/s .*--gyro-unit deg/s"),
    (slice(4, 7), 1 / 9.80665, [], r"accelerometer reads 1.00 at the start: in g"),
    (slice(4, 7), 1.0, ["--accel-unit", "g"], r"reads 96 m/s\^2 .*--accel-unit m/s2"),
    (slice(4, 7), 0.0, [], r"accelerometer reads 0 m/s\^2 at the start, .* about 9.8"),
    (slice(0, 1), 1.0, ["--time-unit", "ms"], r"samples are 5e-06 s apart.*--time-unit"),
    (slice(0, 1), 1000.0, [], r"samples are 5 s apart \(median\), 10999 of 10999 steps"),
])
def test_a_walk_read_in_the_wrong_unit_gets_a_hint_naming_the_option(
        tmp_path: Path, data_dir: Path, capsys: pytest.CaptureFixture[str], columns: slice,
        factor: float, argv: list[str], hint: str) -> None:
    path = _write(tmp_path / "w.imu.csv", _scaled(_walk_lines(data_dir), columns, factor))
    assert main(["replay", str(path), *argv]) == 2
    assert re.search(hint, capsys.readouterr().err)


def test_a_gyro_in_rad_s_read_as_deg_s_gets_a_note(tmp_path: Path, data_dir: Path) -> None:
    from hde_link.core import settings_for
    from hde_link.replay_foot import ImuCsvOptions

    path = _write(tmp_path / "w.imu.csv", _walk_lines(data_dir))
    track = replay_imu_csv(path, settings_for("foot"), options=ImuCsvOptions(gyro_unit="deg/s"))
    assert any("the gyro never reads more than 0.15 rad/s over" in n for n in track.notes)
    assert not any("gyro never" in n for n in _replay(path).notes)


def _footfalls(n: int = 5) -> dict[str, np.ndarray]:
    return {"stride": np.arange(n), "sample": np.arange(n) * 200, "t_s": np.arange(n) * 1.0,
            "x_m": np.arange(n) * 0.7, "y_m": np.zeros(n), "z_m": np.zeros(n),
            "yaw_rad": np.zeros(n)}


@pytest.mark.parametrize(("field", "value", "named"), [
    ("x_m", np.r_[0.0, np.nan, 1.4, 2.1, 2.8], "x_m: not finite at footfall 1"),
    ("y_m", np.zeros(4), "y_m: 1-D float64 of 4: must be 5 real numbers"),
    ("t_s", np.array([0.0, 1.0, 1.0, 2.0, 3.0]), "t_s: must increase"),
    ("stride", np.array([0, 1, 1, 2, 3]), "stride: must increase"),
    ("stride", np.arange(5) * 1.0, "stride: whole numbers"),
    ("yaw_rad", np.zeros((5, 2)), "yaw_rad: 2-D"),
])
def test_footfalls_made_in_code_are_checked_before_strides_are_made(field, value, named):
    from hde_link.adapters.foot_pdr import Footfalls, footfalls_to_intervals

    good = _footfalls()
    assert len(footfalls_to_intervals(Footfalls(**good))[0]) == 4
    with pytest.raises(ValueError, match=re.escape(named)):
        Footfalls(**{**good, field: value})


@pytest.mark.parametrize("spike", [300.0, -80.0, 999.0])
def test_a_lone_gyro_spike_is_taken_for_a_corrupt_sample(tmp_path: Path, data_dir: Path,
                                                         spike: float) -> None:
    lines = _walk_lines(data_dir)
    cells = lines[5001].split(",")
    cells[3] = repr(spike)  # gz of one sample mid-walk: 300 rad/s turned the walk by 74 deg
    hit = _write(tmp_path / "s.imu.csv", [*lines[:5001], ",".join(cells), *lines[5002:]])
    rec = read_imu_csv(hit)
    assert rec.repairs["gyro_spikes"] == 1 and rec.repairs["nan_interpolated"] == 1
    clean = _replay(_write(tmp_path / "clean.imu.csv", lines))
    track = _replay(hit)
    assert math.degrees(abs(track.raw_heading_rad[-1] - clean.raw_heading_rad[-1])) < 0.5
    assert any("1 x gyro spikes" in n for n in track.notes)


def test_no_real_walk_has_a_gyro_spike(data_dir: Path) -> None:
    for path in sorted((data_dir / "foot").glob("*.imu.csv")):
        assert read_imu_csv(path, lenient=True).repairs["gyro_spikes"] == 0, path.name


def test_eval_foot_notes_a_closed_gap_and_a_month_late_sample(
        tmp_path: Path, data_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lines = _walk_lines(data_dir)
    _write(tmp_path / "gap.imu.csv",
           _with_times(lines, lambda k, t: t + 5.0 if k >= 5000 else None))
    assert main(["eval", "foot", str(tmp_path), "--method", "pf"]) == 0
    assert ("gap: IMU samples repaired or found: 1 x dropouts (steps over 2.5 median steps: "
            "samples missed, kept); 1 x gaps; 1 gap(s) in time closed up by the PDR (5 s in "
            "all)") in capsys.readouterr().out
    far = len(lines) - 2  # the last sample a month late: closed up, no month of drift
    _write(tmp_path / "late.imu.csv", _with_times(lines, lambda k, t: t + 3e6 if k == far
                                                  else None))
    assert main(["eval", "foot", str(tmp_path)]) == 0
    assert "late: IMU samples repaired or found" in capsys.readouterr().out


@pytest.mark.parametrize(("rows", "outliers"), [((0,), 1), ((5000, 5001), 2), ((1, 2, 3), 3)])
def test_time_outliers_at_the_start_or_in_a_row_cost_only_themselves(
        tmp_path: Path, data_dir: Path, rows: tuple[int, ...], outliers: int) -> None:
    lines = _walk_lines(data_dir)
    path = _write(tmp_path / "o.imu.csv",
                  _with_times(lines, lambda k, t: 1e5 + k if k in rows else None))
    rec = read_imu_csv(path, lenient=True)
    assert rec.repairs["time_outliers"] == outliers and len(rec) == len(lines) - 1 - outliers
    assert rec.repairs["backward_timestamps"] == rec.repairs["gaps"] == 0


@pytest.mark.parametrize("damage", ["nan beside", "impossible beside", "row twice"])
def test_a_gyro_spike_beside_a_nan_or_written_twice_is_not_smeared_into_the_walk(
        tmp_path: Path, data_dir: Path, damage: str) -> None:
    lines = _walk_lines(data_dir)
    cells = lines[5001].split(",")
    cells[3] = "300"
    lines[5001] = ",".join(cells)
    if damage.endswith("beside"):
        cells = lines[5000].split(",")
        cells[3] = "" if damage == "nan beside" else "5000"
        lines[5000] = ",".join(cells)
    else:
        lines.insert(5002, lines[5001])
    path = _write(tmp_path / "s.imu.csv", lines)
    if damage.endswith("beside"):  # two bad cells side by side: none can be interpolated
        with pytest.raises(ValueError, match="line 5001, column gz_rad_s: .* cannot be "
                                             "interpolated"):
            read_imu_csv(path)
    else:  # the copy is dropped first, then the spike is a lone one
        rec = read_imu_csv(path)
        assert rec.repairs["duplicate_rows"] == rec.repairs["gyro_spikes"] == 1
    clean = _replay(_write(tmp_path / "clean.imu.csv", _walk_lines(data_dir)))
    assert math.degrees(abs(_replay(path).raw_heading_rad[-1]
                            - clean.raw_heading_rad[-1])) < 0.5


def test_a_slow_imu_is_not_taken_for_gaps_also_when_lenient(tmp_path: Path,
                                                            data_dir: Path) -> None:
    lines = _walk_lines(data_dir)
    path = _write(tmp_path / "r14.imu.csv", [lines[0], *lines[1::14]])
    for lenient in (False, True):
        with pytest.raises(ValueError, match=r"samples are 0.07 s apart \(median\), 785 of "
                                             "785 steps more than max_gap_s"):
            read_imu_csv(path, lenient=lenient)


def test_a_clock_gone_back_for_good_ends_the_recording_and_a_run_of_outliers_is_dropped(
        tmp_path: Path, data_dir: Path) -> None:
    lines = _walk_lines(data_dir)
    n = len(lines) - 1
    reset = int(0.4 * n)  # the clock starts again at 0 40 % in: the start must stay
    path = _write(tmp_path / "r.imu.csv", _with_times(
        lines, lambda k, t: t - 0.005 * reset if k >= reset else None))
    rec = read_imu_csv(path, lenient=True)  # what follows may be another recording: cut
    assert len(rec) == reset and rec.t_s[0] == 0.0
    assert rec.repairs["after_clock_reset"] == n - reset and rec.repairs["time_outliers"] == 0
    assert f"{n - reset} x after clock reset (from where the clock went back for good: not " \
        "read; a second recording, or the tracker restarted? Replay them as a file of their " \
        "own)" in reading_notes(rec)[0]
    back = _write(tmp_path / "b.imu.csv", _with_times(  # back by 1 s: 200 samples behind
        lines, lambda k, t: t - 1.0 if k >= reset else None))
    rec = read_imu_csv(back, lenient=True)
    assert len(rec) == n - 200 and rec.repairs["after_clock_reset"] == 0
    run = _write(tmp_path / "n.imu.csv", _with_times(
        lines, lambda k, t: 1e5 + k if 5000 <= k < 5050 else None))
    rec = read_imu_csv(run, lenient=True)  # fifty far ahead: they go, the walk stays
    assert rec.repairs["time_outliers"] == 50 and len(rec) == n - 50


@pytest.mark.parametrize(("change", "kept", "counts"), [
    # an outlier, then a repeat of the time before it (other values)
    ({5000: 1e5, 5001: "t4999"}, 2, {"time_outliers": 1, "repeated_timestamps": 1}),
    ({5000: 1e5, 5001: 1e5}, 2, {"time_outliers": 2}),
    ({5000: "-0.0125"}, 1, {"backward_timestamps": 1}),  # a small step back: it goes alone
    ({3: -5.0}, 1, {"backward_timestamps": 1}),
    ({k: 1e5 + k for k in range(9)}, 9, {"time_outliers": 9}),  # nine bad at the start
    ({5000: 0.0}, 1, {"backward_timestamps": 1}),  # one zeroed time: no clock reset
    ({5000: -1e5}, 1, {"backward_timestamps": 1}),
    ({5000: "-0.0025"}, 1, {"backward_timestamps": 1}),  # half a step behind 4999: 5000 goes
])
def test_lenient_time_repair_drops_the_fewest_samples(tmp_path: Path, data_dir: Path,
                                                      change, kept, counts) -> None:
    lines = _walk_lines(data_dir)
    t = [float(line.split(",", 1)[0]) for line in lines[1:]]

    def new(k: int, tk: float) -> float | None:
        v = change.get(k)
        if v == "t4999":
            return t[4999]
        if v == "-0.0125":
            return tk - 0.0125
        if v == "-0.0025":
            return t[4999] - 0.0025
        return v

    rec = read_imu_csv(_write(tmp_path / "w.imu.csv", _with_times(lines, new)), lenient=True)
    assert len(rec) == len(t) - kept
    changed = [k for k in change if k < len(t)]
    assert not set(changed) & set(rec.file_row.tolist()) or kept < len(changed)
    assert {k: v for k, v in rec.repairs.items() if v and k != "dropouts" and k != "gaps"} \
        == counts
    assert (np.diff(rec.t_s) > 0).all() and rec.repairs["gaps"] == 0


def test_a_row_with_a_nan_written_twice_is_one_row(tmp_path: Path, data_dir: Path) -> None:
    lines = _walk_lines(data_dir)
    cells = lines[5001].split(",")
    cells[3] = ""
    lines[5001] = ",".join(cells)
    lines.insert(5002, lines[5001])
    rec = read_imu_csv(_write(tmp_path / "w.imu.csv", lines))
    assert rec.repairs["duplicate_rows"] == 1 and rec.repairs["nan_interpolated"] == 1


def _clock(change) -> np.ndarray:
    t = np.arange(2000) * 0.005
    change(t)
    return t


def _restart(at: int):
    def change(t: np.ndarray) -> None:
        t[at:] -= t[at]
    return change


@pytest.mark.parametrize(("change", "cut"), [
    (_restart(800), 800),
    (_restart(300), 300),
    (_restart(1995), 1995),  # near the end: what is left stays behind
    (lambda t: (_restart(800)(t), t.__setitem__(900, 1e3)), 800),  # a glitch after it
    (lambda t: (_restart(800)(t), t.__setitem__(790, 0.0)), 790),  # a zero before it
    (lambda t: t.__setitem__(1000, 0.0), 2000),  # a lone zero: no restart
    (lambda t: t.__setitem__(slice(1000, None), t[1000:] - 1.0), 2000),  # 200 back: no
    (lambda t: t.__setitem__(slice(1000, 1300), t[1000:1300] + 1e4), 2000),  # a run ahead
])
def test_a_clock_restart_is_told_from_corrupt_times_around_it(change, cut: int) -> None:
    from hde_link.io.imu_csv import _clock_reset

    assert _clock_reset(_clock(change)) == cut
