"""Wheel-odometry CSVs (`wheels`: t_s,left_m,right_m; `speed-yaw`: t_s,speed_m_s,
yaw_rate_rad_s): the simulator's bases replay as their CARMEN logs do, and bad rows are
named or, leniently, dropped as if they never came."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hde_link.sitl.record_io import robot_truth_odom_frame, write_recording
from hde_link.sitl.scenario import scenario_from_dict
from hde_link.sitl.simulation import simulate

from hde_link.cli import build_parser, main
from hde_link.cli_replay import format_options, replay_file
from hde_link.io.errors import InputError
from hde_link.io.odometry_csv import OdometryCsvOptions, read_odometry_csv
from hde_link.io.sniff import guess_format
from hde_link.profiles_load import load_profile
from hde_link.replay import Track, replay_carmen, replay_odometry_csv

BASE = {"name": "t", "building": "office", "behaviour": "robot", "duration_s": 600, "seed": 3,
        "sensor": "icm42688"}


def _heading_err_deg(heading: np.ndarray, truth: np.ndarray) -> float:
    e = heading - truth
    return float(np.degrees(np.abs((e + math.pi) % (2 * math.pi) - math.pi)).mean())


@pytest.mark.parametrize(("mover", "layout"), [("robot", "wheels"), ("segway", "speed-yaw")])
def test_a_simulated_base_replays_from_its_wheel_csv_as_from_its_carmen_log(
        tmp_path: Path, mover: str, layout: str) -> None:
    """The simulator writes what the base reports beside its CARMEN log; replayed, the raw
    heading is the log's (the same records), and HDE holds the heading to the building."""
    rec = simulate(scenario_from_dict({**BASE, "mover": mover, "odometry": "pioneer"
                                       if mover == "robot" else "segway"}))
    meta = write_recording(rec, tmp_path)
    path = Path(meta["files"][layout])
    assert path.name == f"t.{layout}.csv" and guess_format(path) == layout
    prof = load_profile(mover)
    width = meta["odometry_params"]["track_width_m"] if layout == "wheels" else None
    track = replay_odometry_csv(path, prof.core, layout, track_width_m=width,
                                interval_m=prof.intervals.interval_m,
                                interval_deg=prof.intervals.interval_deg)
    log = replay_carmen(meta["files"]["odom"], prof.core, interval_m=prof.intervals.interval_m,
                        interval_deg=prof.intervals.interval_deg)
    assert track.index.tolist() == log.index.tolist() == list(range(len(rec.odometry.t_s)))
    assert np.abs(track.raw_heading_rad - log.raw_heading_rad).max() < 1e-6
    _, _, truth = robot_truth_odom_frame(rec)
    raw, hde = (_heading_err_deg(h, truth) for h in (track.raw_heading_rad, track.heading_rad))
    # measured: robot 13.5 -> 3.3 deg, Segway (its good gyro) 2.2 -> 0.6 deg
    assert raw > 1.5 and hde < 0.5 * raw, (raw, hde)


def _write(tmp_path: Path, text: str, name: str = "w.wheels.csv") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


WHEELS = "t_s,left_m,right_m\n0,0,0\n" + "".join(
    f"{0.1 * k:.1f},0.05,{0.05 + (0.0314 if k % 50 == 0 else 0.0):.4f}\n" for k in range(1, 400))


@pytest.mark.parametrize(("row", "said"), [
    ("3.0,0.05", "a truncated row (2 cells, 3 needed)"),
    ("3.0,x,0.05", "left_m is not a number ('x')"),
    ("3.0,nan,0.05", "left_m is not finite ('nan')"),
    ("3.0,,0.05", "left_m is empty"),
    ("3.0,0.05,0.05,7", "more cells than the header has (4, the header 3: a decimal comma?)"),
    ("3.0,0,05,0.05", "more cells than the header has (4, the header 3: a decimal comma?)"),
    ("3.0,6,0.05", "left_m is faster than any mover (6 m in 0.1 s; at most 50 m/s and "
                   "1000 m) (are the wheel columns totals, --wheel-totals, or encoder ticks, "
                   "--metres-per-tick?)"),
])
def test_a_bad_row_is_named_and_leniently_dropped_as_if_it_never_came(
        tmp_path: Path, row: str, said: str, capsys: pytest.CaptureFixture[str]) -> None:
    lines = WHEELS.splitlines()
    at = 31  # data row 30, t = 3.0 s, file line 32
    bad = _write(tmp_path, "\n".join([*lines[:at], row, *lines[at + 1:]]) + "\n")
    assert main(["replay", str(bad), "--track-width-m", "0.4"]) == 2
    assert f"{bad}:32: {said}" in capsys.readouterr().err
    out = tmp_path / "lenient.csv"
    assert main(["replay", str(bad), "--track-width-m", "0.4", "--lenient",
                 "--out", str(out)]) == 0
    assert "skipped 1 record(s)" in capsys.readouterr().out
    without = _write(tmp_path, "\n".join([*lines[:at], *lines[at + 1:]]) + "\n", "n.wheels.csv")
    assert main(["replay", str(without), "--track-width-m", "0.4", "--out",
                 str(tmp_path / "n.csv")]) == 0
    got, want = (np.genfromtxt(p, delimiter=",", names=True) for p in (out, tmp_path / "n.csv"))
    assert 30 not in got["index"].tolist()  # the output keeps the file's row numbers
    got["index"][got["index"] > 30] -= 1  # the file without the row numbers them one less
    assert np.array_equal(got, want)


def test_the_format_is_told_from_the_header_also_with_a_gyro_column(tmp_path: Path) -> None:
    for header, fmt in (("t_s,left_m,right_m,gz_rad_s", "wheels"),
                        ("gz_rad_s,yaw_rate_rad_s,speed_m_s,t_s", "speed-yaw"),
                        ("t_s,gx_rad_s,gz_rad_s", "imu-csv"),
                        ("index,t_s,dpsi_rad,length_m,left_m,right_m", "intervals")):
        assert guess_format(_write(tmp_path, header + "\n0,0,0,0\n", "x.csv")) == fmt, header


def test_what_the_format_needs_is_named(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    wheels = _write(tmp_path, WHEELS)
    speed = _write(tmp_path, "t_s,speed_m_s,yaw_rate_rad_s\n0,0,0\n1,0.5,0\n", "s.csv")
    for argv, said in (
            ([str(wheels)], "--track-width-m W (track_width_m): a wheels CSV gives each "
                            "wheel's travel"),
            ([str(wheels), "--track-width-m", "0"], "must be between 0.01 and 100 m"),
            ([str(speed), "--track-width-m", "0.4"], "--track-width-m: only for --format "
                                                     "wheels (this input is speed-yaw)"),
            ([str(speed), "--format", "wheels", "--track-width-m", "0.4"],
             "missing column(s) left_m, right_m (a wheels CSV has t_s,left_m,right_m)")):
        assert main(["replay", *argv]) == 2, argv
        assert said in capsys.readouterr().err, argv
    with pytest.raises(InputError, match=r"s\.csv:1: column\(s\) t_s stand twice"):
        read_odometry_csv(_write(tmp_path, "t_s,t_s,speed_m_s,yaw_rate_rad_s\n0,0,0,0\n",
                                 "s.csv"), "speed-yaw")
    with pytest.raises(InputError, match=r"no motion: the start row and at least one more"):
        read_odometry_csv(_write(tmp_path, "t_s,left_m,right_m\n0,0,0\n", "one.csv"), "wheels",
                          track_width_m=0.4)
    with pytest.raises(ValueError, match=r"layout 'carmen': one of wheels, speed-yaw"):
        read_odometry_csv(wheels, "carmen")
    with pytest.raises(ValueError, match=r"track_width_m: 0.0 must be a positive number of "
                                         r"metres, 0.01 .. 100"):
        read_odometry_csv(wheels, "wheels", track_width_m=0.0)


@pytest.mark.parametrize(("row", "said", "restarts", "next_s"), [
    ("2.9,0.05,0.06", "t_s does not increase (2.9 after 2.9 s; --lenient takes it for a "
                      "clock set again)", 1, 0.2),  # the row after: 3.1 s, after 2.9
    ("1e7,0.05,0.05", "t_s jumps ahead more than a week (10000000.0 after 2.9 s; --lenient",
     2, 0.0),  # the row after goes back from a week on: a clock set again too
])
def test_a_clock_set_again_is_an_error_or_leniently_no_time_since_the_row_before(
        tmp_path: Path, row: str, said: str, restarts: int, next_s: float,
        capsys: pytest.CaptureFixture[str]) -> None:
    """The wheels' travel is kept (it is measured), with no time since the row before; the
    rows after it go on from its time, so a clock set again costs no more than that."""
    lines = WHEELS.splitlines()
    lines[31] = row
    path = _write(tmp_path, "\n".join(lines) + "\n")
    assert main(["replay", str(path), "--track-width-m", "0.4"]) == 2
    assert f"{path}:32: {said}" in capsys.readouterr().err
    rec = read_odometry_csv(path, "wheels", track_width_m=0.4, lenient=True)
    assert len(rec.row) == 400 and rec.duration_s[30] == 0.0
    assert rec.skips.total == 0 and any(n.startswith(
        f"t_s did not increase or jumped ahead more than a week at {restarts} row(s), first at "
        "line 32: taken for a clock set again, with no time since the row before")
        for n in rec.notes)
    assert rec.duration_s[31] == pytest.approx(next_s) and rec.duration_s[32] == \
        pytest.approx(0.1)  # the rows after go on from its time


def test_a_speed_beyond_any_mover_a_gap_and_other_columns(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # 0.1 s apart, but 22.1 s between rows 79 and 80: nobody measured the motion over it
    rows = [f"{k * 0.1 + (22.0 if k >= 80 else 0.0):.1f},1.0,0.0,21.5" for k in range(100)]
    rows[50] = "5.0,60.0,0.0,21.5"  # faster than any mover
    path = _write(tmp_path, "t_s,speed_m_s,yaw_rate_rad_s,temp_c\n" + "\n".join(rows) + "\n",
                  "s.speed-yaw.csv")
    assert main(["replay", str(path)]) == 2
    assert f"{path}:52: speed_m_s is faster than any mover (60 m/s; at most 50)" in \
        capsys.readouterr().err
    rows[50] = "5.0,1.0,0.0,21.5"
    path.write_text("t_s,speed_m_s,yaw_rate_rad_s,temp_c\n" + "\n".join(rows) + "\n")
    assert main(["replay", str(path)]) == 2
    assert (f"{path}:82: a gap of 22.1 s since the row before (more than 1 s): a speed held "
            "over it would be a guess (--lenient takes no motion over it)") in \
        capsys.readouterr().err
    rows[50] = "5.0,60.0,0.0,21.5"
    path.write_text("t_s,speed_m_s,yaw_rate_rad_s,temp_c\n" + "\n".join(rows) + "\n")
    assert main(["replay", str(path), "--lenient"]) == 0
    out = capsys.readouterr().out
    assert "skipped   1 record(s): 1 x speed_m_s is faster than any mover (at line 52); " \
        "their motion is lost" in out
    assert "1 gap(s) of more than 1 s between rows, first before line 82: no motion taken " \
        "over them" in out
    assert "column(s) temp_c not read (a speed-yaw CSV has t_s, speed_m_s, yaw_rate_rad_s)" \
        in out
    # 1 m/s: 0.1 m a row, 0.2 m for the row after the lost one (held since the row before
    # it), nothing over the gap
    assert "records   99 rows, 9.8 m travelled (raw odometry)" in out


def test_units_that_look_wrong_get_a_note(tmp_path: Path) -> None:
    """Times in ms (rows 100 "s" apart) and a yaw rate in deg/s (30 while turning): read,
    as they might be right, with a note asking."""
    rows = [f"{k * 100},0.5,{30.0 if k % 10 == 0 else 0.0}" for k in range(60)]
    path = _write(tmp_path, "t_s,speed_m_s,yaw_rate_rad_s\n" + "\n".join(rows) + "\n",
                  "ms.speed-yaw.csv")
    rec = read_odometry_csv(path, "speed-yaw", lenient=True)
    assert ("the rows are a median 100 s apart, where odometry comes at 10 Hz and faster: is "
            "t_s in ms/us/ns, not s (--time-unit)?") in rec.notes
    rows = [f"{k * 0.1:.1f},0.5,{30.0 if k % 10 == 0 else 0.0}" for k in range(60)]
    path.write_text("t_s,speed_m_s,yaw_rate_rad_s\n" + "\n".join(rows) + "\n")
    rec = read_odometry_csv(path, "speed-yaw")
    assert rec.notes == ["5 row(s) turn faster than a full turn a second, which no wheeled "
                         "base does: a yaw rate in deg/s (--gyro-unit deg/s)?"]


def test_comment_lines_before_the_header_cr_line_ends_and_an_empty_file(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    body = "t_s,speed_m_s,yaw_rate_rad_s\n0,0,0\n0.1,1,0\n0.2,1,0\n"
    for name, text in (("c.csv", "# exported from the base\n\n" + body),
                       ("cr.csv", body.replace("\n", "\r"))):
        path = _write(tmp_path, text, name)
        assert guess_format(path) == "speed-yaw", name
        rec = read_odometry_csv(path, "speed-yaw")
        first = 4 if name == "c.csv" else 2  # the line of the start row
        assert rec.file_line.tolist() == [first, first + 1, first + 2], name
    empty = _write(tmp_path, "# nothing yet\n", "e.csv")
    assert main(["replay", str(empty), "--format", "speed-yaw"]) == 2
    assert (f"{empty}: no header: the file is empty or holds only blank and # comment lines"
            in capsys.readouterr().err)


def test_sitl_run_says_how_to_replay_a_wheeled_base(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """stdout stays the JSON summary; stderr names the command, the track width given."""
    import json

    from hde_link.sitl.run import main_run

    assert main_run(["office_robot", "--out", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    files = json.loads(out)["files"]
    width = json.loads((tmp_path / "office_robot.meta.json").read_text())["odometry_params"][
        "track_width_m"]
    assert err.startswith(f"next: hde-link replay {files['wheels']} --track-width-m {width:g} ")
    argv = err.split("next: hde-link ")[1].split(" (or")[0].split()
    assert argv[-2:] == ["--plot", str(tmp_path / "office_robot.replay.png")]  # beside it
    assert main([*argv[:-2], "--out", str(tmp_path / "r.csv")]) == 0  # the command runs


def test_another_recordings_truth_beside_a_log_is_refused_not_drawn(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The simulator's truth has the time of each record: a truth whose times are not the
    log's (another scenario's, sampled at 50 Hz against the robot's 20 Hz) is named."""
    robot = simulate(scenario_from_dict({**BASE, "mover": "robot", "duration_s": 120}))
    segway = simulate(scenario_from_dict({**BASE, "mover": "segway", "odometry": "segway",
                                          "duration_s": 120}))
    meta = write_recording(robot, tmp_path / "robot")
    write_recording(segway, tmp_path / "segway")
    log = Path(meta["files"]["odom"])
    assert main(["replay", str(log), "--plot", str(tmp_path / "ok.png")]) == 0  # its own
    (log.parent / "t.truth.csv").write_bytes((tmp_path / "segway" / "t.truth.csv").read_bytes())
    assert main(["replay", str(log), "--plot", str(tmp_path / "no.png")]) == 2
    assert "t.truth.csv: not this recording's truth: at odom_index 1 its t_s is" in \
        capsys.readouterr().err
    assert not (tmp_path / "no.png").exists()


def test_a_record_written_twice_is_dropped_and_the_start_row_is_no_motion(
        tmp_path: Path) -> None:
    """An exact copy of the row before (a logger writing a record twice) is dropped in
    either mode, with a note: its travel is not counted twice. The start row may hold
    anything (counts since the base booted): it is a state, not motion."""
    lines = WHEELS.splitlines()
    lines[1] = "0,812.5,843.0"  # travel since boot, 76 rad of turn at 0.4 m: not motion
    copied = [*lines[:11], lines[10], *lines[11:]]  # row 9 twice
    path = _write(tmp_path, "\n".join(copied) + "\n")
    rec = read_odometry_csv(path, "wheels", track_width_m=0.4)
    assert len(rec.row) == 400 and rec.row.tolist()[9:12] == [9, 11, 12]
    assert rec.notes == ["1 row(s) repeated the row before exactly (a record written twice): "
                         "dropped"]


def test_rows_a_second_apart_are_no_gap_and_times_in_ms_are_named(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = [f"{0.3 + k:.1f},0.5,0.0" for k in range(20)]  # 1 Hz, rounding: 1.0000000000000002
    path = _write(tmp_path, "t_s,speed_m_s,yaw_rate_rad_s\n" + "\n".join(rows) + "\n",
                  "hz1.speed-yaw.csv")
    rec = read_odometry_csv(path, "speed-yaw")
    assert rec.notes == [] and rec.duration_s[1:] == pytest.approx(1.0)
    ms = _write(tmp_path, "t_s,speed_m_s,yaw_rate_rad_s\n" + "\n".join(
        f"{100 * k},0.5,0.0" for k in range(20)) + "\n", "ms.speed-yaw.csv")
    assert main(["replay", str(ms)]) == 2
    assert "a gap of 100 s since the row before (more than 1 s)" in (err := capsys.readouterr(
        ).err) and err.rstrip().endswith("(is t_s in ms/us/ns, not s (--time-unit)?)")


def test_a_slam_reference_with_a_time_column_is_read_as_before(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Only the simulator's truth is held to the log's times: a SLAM reference's own t_s
    column (the scan's time, or empty) is not read, by eval robot or replay --plot."""
    import shutil

    rec = simulate(scenario_from_dict({**BASE, "mover": "robot", "duration_s": 120}))
    meta = write_recording(rec, tmp_path / "sim")
    folder = tmp_path / "slam"
    folder.mkdir()
    shutil.copy(meta["files"]["odom"], folder / "r.odom.log")
    truth = Path(meta["files"]["truth"]).read_text().splitlines()
    ref = ["odom_index,x_m,y_m,theta_rad,t_s"] + [
        ",".join(r.split(",")[:4]) + ("," if k % 2 else f",{float(r.split(',')[4]) + 0.04}")
        for k, r in enumerate(truth[1::20])]  # every other time empty, the rest 40 ms late
    (folder / "r.reference.csv").write_text("\n".join(ref) + "\n")
    assert main(["eval", "robot", str(folder), "--method", "none"]) == 0
    assert main(["replay", str(folder / "r.odom.log"), "--plot", str(tmp_path / "p.png")]) == 0


# A base's own export: the same motion in other names, units and forms replays to the same
# track. The motion in encoder ticks of 0.1 mm, a row each 0.1 s from t = 1000 s: a square
# of 10 m sides, the right wheel 0.2 % long, quarter turns on the spot.
TICK_M = 1e-4
TICKS = ([(500, 501)] * 200 + [(-157, 157)] * 20) * 4
TIMES_DS = range(10000, 10000 + len(TICKS) + 1)  # tenths of a second, the start row first


def _wheel_rows(time: str = "s", form: str = "metres") -> list[tuple[str, str, str]]:
    """(time, left, right) cells of the motion's rows, the start row first: times in `time`
    (s, ms, us, ns), wheels in `form`: metres or ticks since the row before, or totals of
    either (a counter that was not 0 at the start)."""
    cells = []
    left = right = 0 if form == "tick totals" else 0.0
    start = (123456789, 98765432) if form == "tick totals" else (812.5, 843.0)
    for k, ds in enumerate(TIMES_DS):
        dl, dr = TICKS[k - 1] if k else (0, 0)
        t = {"s": f"{ds / 10:.1f}", "ms": str(100 * ds), "us": str(100_000 * ds),
             "ns": str(100_000_000 * ds)}[time]
        if form == "metres":
            cells.append((t, repr(dl * TICK_M), repr(dr * TICK_M)))
        elif form == "ticks":
            cells.append((t, str(dl), str(dr)))
        else:
            left, right = (left + dl, right + dr) if form == "tick totals" else (
                left + dl * TICK_M, right + dr * TICK_M)
            cells.append((t, repr(start[0] + left), repr(start[1] + right)))
    return cells


def _csv(tmp_path: Path, name: str, header: str, rows: list[tuple[str, ...]]) -> Path:
    return _write(tmp_path, header + "\n" + "".join(",".join(r) + "\n" for r in rows), name)


def _replay(*argv: str) -> Track:
    """`hde-link replay ARGV`'s track, the options parsed as the command line parses them."""
    args = build_parser().parse_args(["replay", *argv])
    track, _, _ = replay_file(args.input, args.format, lenient=args.lenient,
                              options=format_options(args), progress=False)
    return track


def _assert_same_track(got: Track, want: Track) -> None:
    assert got.index.tolist() == want.index.tolist()
    for name in ("t_s", "heading_rad", "raw_heading_rad", "x_m", "y_m", "raw_x_m", "raw_y_m"):
        err = np.abs(getattr(got, name) - getattr(want, name)).max()
        assert err < 1e-9, (name, err)


@pytest.fixture
def default_wheels(tmp_path: Path) -> Track:
    track = _replay(str(_csv(tmp_path, "d.wheels.csv", "t_s,left_m,right_m", _wheel_rows())),
                    "--track-width-m", "0.4")
    assert abs(math.degrees(track.raw_heading_rad[-1]) - 360.0) < 30.0  # it turns
    assert track.distance_m[-1] > 40.0
    return track


def test_a_column_map_reads_a_wheels_csv_of_other_names_guessed_from_them(
        tmp_path: Path, default_wheels: Track) -> None:
    rows = [(r, t, "20.5", left) for t, left, r in _wheel_rows()]
    path = _csv(tmp_path, "base.csv", "r_enc,stamp,temp_c,l_enc", rows)
    cmap = "t=stamp,left=l_enc,right=r_enc"
    assert guess_format(path, cmap) == "wheels"
    got = _replay(str(path), "--column-map", cmap, "--track-width-m", "0.4")
    _assert_same_track(got, default_wheels)
    assert got.notes == ["column(s) temp_c not read (a wheels CSV has stamp, l_enc, r_enc, as "
                         "--column-map names them)"]


@pytest.mark.parametrize("unit", ["ms", "us", "ns"])
def test_a_time_unit_reads_a_wheels_csv_of_other_times(
        tmp_path: Path, default_wheels: Track, unit: str) -> None:
    path = _csv(tmp_path, f"{unit}.wheels.csv", "t_s,left_m,right_m", _wheel_rows(unit))
    _assert_same_track(_replay(str(path), "--time-unit", unit, "--track-width-m", "0.4"),
                       default_wheels)


@pytest.mark.parametrize("form", ["ticks", "metre totals", "tick totals"])
def test_encoder_ticks_and_wheel_totals_read_as_travel_since_the_row_before(
        tmp_path: Path, default_wheels: Track, form: str) -> None:
    """Totals need not start at 0: the start row is the state the rows go on from."""
    path = _csv(tmp_path, "e.wheels.csv", "t_s,left_m,right_m", _wheel_rows("s", form))
    argv = [str(path), "--track-width-m", "0.4"]
    argv += ["--wheel-totals"] * form.endswith("totals")
    argv += ["--metres-per-tick", str(TICK_M)] * form.startswith("tick")
    got = _replay(*argv)
    _assert_same_track(got, default_wheels)
    assert got.notes == []


def test_a_ros_export_in_ns_of_encoder_totals_under_its_own_names(
        tmp_path: Path, default_wheels: Track) -> None:
    path = _csv(tmp_path, "ros.csv", "stamp_ns,left_ticks,right_ticks",
                _wheel_rows("ns", "tick totals"))
    got = _replay(str(path), "--column-map", "t=stamp_ns,left=left_ticks,right=right_ticks",
                  "--time-unit", "ns", "--wheel-totals", "--metres-per-tick", str(TICK_M),
                  "--track-width-m", "0.4")
    _assert_same_track(got, default_wheels)


SPEED_YAW = [(f"{ds / 10:.1f}", 0.5 if k else 0.0, 0.0 if not k or k % 120 < 100 else 0.785)
             for k, ds in enumerate(range(10000, 10481))]


def test_a_speed_yaw_csv_of_other_names_times_in_ms_and_a_yaw_rate_in_deg_s(
        tmp_path: Path) -> None:
    want = _replay(str(_csv(tmp_path, "d.speed-yaw.csv", "t_s,speed_m_s,yaw_rate_rad_s",
                            [(t, repr(v), repr(w)) for t, v, w in SPEED_YAW])))
    assert math.degrees(want.raw_heading_rad[-1]) > 300.0
    rows = [(str(round(float(t) * 1000)), repr(v), repr(math.degrees(w)))
            for t, v, w in SPEED_YAW]
    path = _csv(tmp_path, "twist.csv", "time,v,w", rows)
    cmap = "t=time,speed=v,yaw_rate=w"
    assert guess_format(path, cmap) == "speed-yaw"
    got = _replay(str(path), "--column-map", cmap, "--time-unit", "ms", "--gyro-unit", "deg/s")
    _assert_same_track(got, want)
    assert got.notes == want.notes == []


@pytest.mark.parametrize(("header", "cmap", "fmt"), [
    ("stamp,l,r", "t=stamp,left=l,right=r", "wheels"),
    ("stamp,l", "left=l", "wheels"),  # the wheels reader names the columns it lacks
    ("time,v,w", "speed=v,yaw_rate=w", "speed-yaw"),
    ("time,GyroZ", "t=time,gz=GyroZ", "imu-csv"),
    ("time,a,b", "gx=a", "imu-csv"),
    ("time,left_m,right_m", "t=time", "wheels"),  # a map of t alone: the header tells
    ("time,x", "t=time", "imu-csv"),
])
def test_the_format_is_told_from_the_names_a_column_map_gives(
        tmp_path: Path, header: str, cmap: str, fmt: str) -> None:
    assert guess_format(_write(tmp_path, header + "\n0,0,0\n", "x.csv"), cmap) == fmt


def test_a_column_map_field_the_format_has_not_is_named_with_those_it_has(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    wheels = _csv(tmp_path, "d.wheels.csv", "t_s,left_m,right_m", _wheel_rows())
    for argv, said in (
            (["--track-width-m", "0.4", "--column-map", "t=stamp,gz=GyroZ", "--format",
              "wheels"],
             "column map item 'gz=GyroZ': expected FIELD=COLUMN with FIELD in t, left, right "
             "(a wheels CSV's fields)"),
            (["--format", "speed-yaw", "--column-map", "left=l"],
             "with FIELD in t, speed, yaw_rate (a speed-yaw CSV's fields)"),
            (["--track-width-m", "0.4", "--column-map", "left=l,gz=GyroZ"],
             "--column-map: fields left, gz are no one format's (imu-csv: t, gx, gy, gz, ax, "
             "ay, az; wheels: t, left, right; speed-yaw: t, speed, yaw_rate; poses: t, x, y, "
             "theta, qx, qy, qz, qw)"),
            (["--track-width-m", "0.4", "--column-map", "left=l_enc,right=l_enc"],
             "column map: left and right both read column 'l_enc'")):
        assert main(["replay", str(wheels), *argv]) == 2, argv
        assert said in capsys.readouterr().err, argv


def test_an_option_of_another_format_is_refused(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    wheels = _csv(tmp_path, "d.wheels.csv", "t_s,left_m,right_m", _wheel_rows())
    speed = _csv(tmp_path, "d.speed-yaw.csv", "t_s,speed_m_s,yaw_rate_rad_s",
                 [(t, repr(v), repr(w)) for t, v, w in SPEED_YAW])
    for argv, said in (
            ([str(speed), "--metres-per-tick", "1e-4"],
             "--metres-per-tick: only for --format wheels (this input is speed-yaw)"),
            ([str(speed), "--wheel-totals"],
             "--wheel-totals: only for --format wheels (this input is speed-yaw)"),
            ([str(wheels), "--track-width-m", "0.4", "--gyro-unit", "deg/s"],
             "--gyro-unit: only for --format imu-csv or speed-yaw (this input is wheels)"),
            ([str(wheels), "--track-width-m", "0.4", "--accel-unit", "g"],
             "--accel-unit: only for --format imu-csv (this input is wheels)"),
            ([str(wheels), "--format", "intervals", "--time-unit", "ms"],
             "--time-unit: only for --format imu-csv or wheels or speed-yaw or poses (this "
             "input is intervals)"),
            ([str(wheels), "--track-width-m", "0.4", "--metres-per-tick", "4096"],
             "argument --metres-per-tick: must be between 1e-09 and 10 m, got '4096'")):
        assert main(["replay", *argv]) == 2, argv
        assert said in capsys.readouterr().err, argv
    with pytest.raises(ValueError, match=r"only for a wheels CSV \(this is speed-yaw\)"):
        read_odometry_csv(speed, "speed-yaw", options=OdometryCsvOptions(wheel_totals=True))
    with pytest.raises(ValueError, match=r"only for a speed-yaw CSV's yaw rate"):
        read_odometry_csv(wheels, "wheels", track_width_m=0.4,
                          options=OdometryCsvOptions(gyro_unit="deg/s"))
    with pytest.raises(ValueError, match=r"metres_per_tick: 0.0 must be 1e-09 .. 10 m"):
        read_odometry_csv(wheels, "wheels", track_width_m=0.4,
                          options=OdometryCsvOptions(metres_per_tick=0.0))
    with pytest.raises(ValueError, match=r"unknown time unit 'min': use one of s, ms, us, ns"):
        read_odometry_csv(wheels, "wheels", track_width_m=0.4,
                          options=OdometryCsvOptions(time_unit="min"))


def _totals_with(at: int, change: int, *, only_there: bool) -> list[tuple[str, str, str]]:
    """The tick totals with both counters `change`d at data row `at` and, unless
    `only_there` (a glitch in one record), at every row after it (a wrap or a reset)."""
    rows = _wheel_rows("s", "tick totals")
    return [(t, str(int(a) + change), str(int(b) + change))
            if k == at or (k > at and not only_there) else (t, a, b)
            for k, (t, a, b) in enumerate(rows)]


TOTALS_ARGV = ("--track-width-m", "0.4", "--wheel-totals", "--metres-per-tick", str(TICK_M))


def test_a_total_that_wraps_is_named_a_counter_wrap_or_reset(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _csv(tmp_path, "wrap.wheels.csv", "t_s,left_m,right_m",
                _totals_with(300, -2**32, only_there=False))  # a 32-bit counter's wrap
    assert main(["replay", str(path), *TOTALS_ARGV]) == 2
    assert (f"{path}:302: left_m is faster than any mover (-429497 m in 0.1 s; at most 50 m/s "
            "and 1000 m): a jump in a total may be a counter wrap or reset") in \
        capsys.readouterr().err


@pytest.mark.parametrize("only_there", [False, True], ids=["wrap", "glitch"])
def test_lenient_totals_go_on_after_a_dropped_row_with_no_travel_made_up(
        tmp_path: Path, default_wheels: Track, only_there: bool) -> None:
    """A wrap (the counts after it go on from the wrapped one) costs the wrapped row's travel
    and a note; a glitch (one record's count off) costs nothing: the next row's travel is
    taken from the row kept before it. Either way, the track is the default layout's without
    the dropped row, its travel lost (a wrap) or the next row's (a glitch)."""
    at = 300
    path = _csv(tmp_path, "t.wheels.csv", "t_s,left_m,right_m",
                _totals_with(at, -2**32, only_there=only_there))
    got = _replay(str(path), *TOTALS_ARGV, "--lenient")
    rows = _wheel_rows()
    if only_there:  # the next row's travel is the two rows'
        t, a, b = rows[at + 1]
        rows[at + 1] = (t, repr(float(a) + float(rows[at][1])),
                        repr(float(b) + float(rows[at][2])))
    without = _replay(str(_csv(tmp_path, "n.wheels.csv", "t_s,left_m,right_m",
                               rows[:at] + rows[at + 1:])), "--track-width-m", "0.4")
    assert at not in got.index.tolist()
    got.index[got.index > at] -= 1  # the file without the row numbers them one less
    _assert_same_track(got, without)
    assert got.notes[0] == ("skipped 1 record(s): 1 x left_m is faster than any mover (at line "
                            f"{at + 2}); the next row kept takes up their travel (wheel "
                            "totals), except where a total went on from a dropped row's (a "
                            "wrap or reset there: noted)")
    went_on = ("the wheel totals went on from a dropped row's at 1 row(s), first at line "
               f"{at + 3}: taken for a counter wrap or reset there (the dropped row's travel "
               "is lost)")
    assert (went_on in got.notes) != only_there
    if only_there:
        assert np.abs(got.raw_x_m[-1] - default_wheels.raw_x_m[-1]) < 1e-9


def test_the_notes_on_units_name_the_option_and_hold_after_it(tmp_path: Path) -> None:
    """Rows 100 "s" apart ask for --time-unit, and not when it is given; a yaw rate of 45
    "rad/s" asks for --gyro-unit deg/s, and not when it is given."""
    rows = [(str(round(float(t) * 1000)), repr(v), repr(math.degrees(w)))
            for t, v, w in SPEED_YAW]
    path = _csv(tmp_path, "ms.speed-yaw.csv", "t_s,speed_m_s,yaw_rate_rad_s", rows)
    lenient = read_odometry_csv(path, "speed-yaw", lenient=True)
    assert ("the rows are a median 100 s apart, where odometry comes at 10 Hz and faster: is "
            "t_s in ms/us/ns, not s (--time-unit)?") in lenient.notes
    assert not any("turn faster" in n for n in lenient.notes)  # gaps: no time to turn
    in_ms = read_odometry_csv(path, "speed-yaw", options=OdometryCsvOptions(time_unit="ms"))
    assert in_ms.notes == ["80 row(s) turn faster than a full turn a second, which no wheeled "
                           "base does: a yaw rate in deg/s (--gyro-unit deg/s)?"]
    units = OdometryCsvOptions(time_unit="ms", gyro_unit="deg/s")
    assert read_odometry_csv(path, "speed-yaw", options=units).notes == []
    twice = _csv(tmp_path, "twice.speed-yaw.csv", "t_s,speed_m_s,w",
                 [(t, v, repr(math.degrees(float(w)))) for t, v, w in rows])
    assert read_odometry_csv(twice, "speed-yaw", options=OdometryCsvOptions(
        "yaw_rate=w", "ms", "deg/s")).notes == [  # deg/s twice over: a full turn in 0.1 s
        "80 row(s) turn faster than a full turn a second, which no wheeled base does: is w "
        "the yaw rate?"]
    us = _csv(tmp_path, "us.speed-yaw.csv", "t_s,speed_m_s,yaw_rate_rad_s",
              [(t + "000", v, w) for t, v, w in rows])  # in us, read as ms
    assert ("the rows are a median 100 s apart, where odometry comes at 10 Hz and faster: is "
            "t_s in us/ns, not ms (--time-unit)?") in read_odometry_csv(
        us, "speed-yaw", lenient=True, options=units).notes


def test_lenient_totals_across_a_clock_set_again_take_no_motion_and_go_on(
        tmp_path: Path) -> None:
    """A base that rebooted: its clock and counters start again at row 300. The row has no
    motion (the totals across it are no travel), the rows after it go on from its totals."""
    at = 300
    rows = _wheel_rows("s", "tick totals")
    zero = (int(rows[at][1]) - 17, int(rows[at][2]) + 5)  # the counters near 0 again
    rebooted = [(f"{float(t) - 900:.1f}", str(int(a) - zero[0]), str(int(b) - zero[1]))
                if k >= at else (t, a, b) for k, (t, a, b) in enumerate(rows)]
    got = _replay(str(_csv(tmp_path, "r.wheels.csv", "t_s,left_m,right_m", rebooted)),
                  *TOTALS_ARGV, "--lenient")
    travel = [(f"{float(t) - 900:.1f}" if k >= at else t, "0.0" if k == at else a,
               "0.0" if k == at else b) for k, (t, a, b) in enumerate(_wheel_rows())]
    want = _replay(str(_csv(tmp_path, "n.wheels.csv", "t_s,left_m,right_m", travel)),
                   "--track-width-m", "0.4", "--lenient")
    _assert_same_track(got, want)
    assert ("t_s did not increase or jumped ahead more than a week at 1 row(s), first at line "
            f"{at + 2}: taken for a clock set again, with no time since the row before (and no "
            "motion)") in got.notes


def test_wheel_totals_both_0_after_others_are_counters_reset_not_travel(
        tmp_path: Path) -> None:
    """A power cycle sets both counters to 0: no travel (1.45 m backwards at 14.5 m/s would
    pass for motion), and the totals go on from 0; a note says where."""
    rows = ["t_s,left_m,right_m", "0.0,10.0,20.0"] + [
        f"{0.1 * k:.1f},{10 + 0.05 * k:.2f},{20 + 0.05 * k:.2f}" for k in range(1, 30)]
    rows += [f"{0.1 * k:.1f},{0.05 * (k - 30):.2f},{0.05 * (k - 30):.2f}" for k in range(30, 60)]
    rec = read_odometry_csv(_write(tmp_path, "\n".join(rows) + "\n"), "wheels",
                            track_width_m=0.4, options=OdometryCsvOptions(wheel_totals=True))
    assert rec.values[:, 0].sum() == pytest.approx(0.05 * 58) and rec.values[30, 0] == 0.0
    assert ("the wheel totals were both 0 after others at 1 row(s), first at line 32: taken for "
            "counters reset (a power cycle), with no travel since the row before") in rec.notes


def test_a_time_unit_that_does_not_fit_is_asked_about(tmp_path: Path) -> None:
    """Times in s read as ns: rows 0.1 ns apart get a note, and a row too fast for them an
    error that asks too; ns stamps read as s jump ahead a week and more, and say so."""
    ns_opts = OdometryCsvOptions(time_unit="ns")
    rec = read_odometry_csv(_write(tmp_path, WHEELS), "wheels", track_width_m=0.4,
                            options=ns_opts)
    assert "the rows are a median 1e-10 s apart, where odometry comes at 1000 Hz and slower: " \
        "is t_s in ns (--time-unit)?" in rec.notes
    lines = WHEELS.splitlines()
    lines[31] = "3.0,6,6"
    with pytest.raises(InputError, match=r"faster than any mover .*\(is t_s in ns, "
                                         r"--time-unit\?\)"):
        read_odometry_csv(_write(tmp_path, "\n".join(lines) + "\n", "f.csv"), "wheels",
                          track_width_m=0.4, options=ns_opts)
    ns = _write(tmp_path, "t_s,speed_m_s,yaw_rate_rad_s\n" + "".join(
        f"{1_700_000_000_000_000_000 + k * 10**8},0.5,0.01\n" for k in range(40)), "n.csv")
    rec = read_odometry_csv(ns, "speed-yaw", lenient=True)  # ns stamps read as s
    assert any(n.endswith("39 jumped ahead: is t_s in ms/us/ns, not s (--time-unit)?")
               for n in rec.notes), rec.notes



# --counter-bits: wheel totals of encoder counters that wrap (a 16-bit STM32 timer's)
# forwards, a quarter turn, backwards past the start (the left count goes below 0), a turn
# back and on: in ticks of TICK_M, 0.1 s apart, each count wrapping at 16 bits several times
WRAP_TICKS = ([(500, 501)] * 150 + [(-157, 157)] * 20 + [(-500, -499)] * 300
              + [(157, -157)] * 20 + [(500, 500)] * 50)
WRAP_START = (100, 65000)


def _counts(ticks: list[tuple[int, int]], start: tuple[int, int], step_s: float = 0.1,
            wrap: str = "none") -> list[tuple[str, str, str]]:
    """(time, left, right) cells of each wheel's total count, the start row first; `wrap`:
    "none" (the totals as they run), "unsigned" (modulo 2**16, 0 .. 65535) or "signed"
    (-32768 .. 32767)."""
    left, right = start
    cells = []
    for k in range(len(ticks) + 1):
        if k:
            left, right = left + ticks[k - 1][0], right + ticks[k - 1][1]
        a, b = {"none": (left, right), "unsigned": (left % 2**16, right % 2**16),
                "signed": ((left + 2**15) % 2**16 - 2**15, (right + 2**15) % 2**16 - 2**15)
                }[wrap]
        cells.append((repr(round(1000.0 + k * step_s, 6)), str(a), str(b)))
    return cells


def _same_motion(tmp_path: Path, got: Track, ticks: list[tuple[int, int]],
                 start: tuple[int, int], step_s: float = 0.1) -> None:
    """`got` is the track of the motion `ticks`: that of its ticks since the row before, and
    that of its totals unwrapped, read without --counter-bits (totals are differenced in
    ticks, then scaled: one travel, to the bit, with or without it)."""
    totals = _counts(ticks, start, step_s)
    per_row = [(t, str(a), str(b)) for (t, _, _), (a, b) in zip(totals, [(0, 0), *ticks],
                                                                  strict=True)]
    _assert_same_track(got, _replay(str(_csv(tmp_path, "t.wheels.csv", "t_s,left_m,right_m",
                                             per_row)),
                                    "--track-width-m", "0.4", "--metres-per-tick", str(TICK_M)))
    unwrapped = _replay(str(_csv(tmp_path, "u.wheels.csv", "t_s,left_m,right_m", totals)),
                        *TOTALS_ARGV)
    _assert_same_track(got, unwrapped)


@pytest.mark.parametrize("wrap", ["unsigned", "signed"])
def test_16_bit_counters_that_wrap_both_ways_read_as_the_totals_they_count(
        tmp_path: Path, wrap: str, capsys: pytest.CaptureFixture[str]) -> None:
    """Each wheel's difference of the counts is taken modulo 2**16 into -32768 .. 32767:
    the track is the motion's, the wheels reversing across 0 too."""
    lefts = [int(a) for _, a, _ in _counts(WRAP_TICKS, WRAP_START)]
    assert min(lefts) < 0 < max(lefts) and max(lefts) - min(lefts) > 2 * 2**16  # it wraps
    path = _csv(tmp_path, "w.wheels.csv", "t_s,left_m,right_m",
                _counts(WRAP_TICKS, WRAP_START, wrap=wrap))
    got = _replay(str(path), *TOTALS_ARGV, "--counter-bits", "16")
    _same_motion(tmp_path, got, WRAP_TICKS, WRAP_START)
    assert got.distance_m[-1] > 20.0 and got.notes == []
    # without the option the first wrap is a jump faster than any wheel (unsigned: the
    # right count's past 65535, at row 2; signed: the left's past 32767), and a width that
    # is not the counters' unwraps none of them
    first = {"unsigned": "4: right_m is faster than any mover (-6.5035 m",
             "signed": "68: left_m is faster than any mover (-6.5036 m"}[wrap]
    for extra, said in (([], ": a jump in a total may be a counter wrap or reset"),
                        (["--counter-bits", "32"], ": a jump in a total, unwrapped as 32-bit "
                                                   "counts, may be a counter reset or a "
                                                   "wrong --counter-bits")):
        assert main(["replay", str(path), *TOTALS_ARGV, *extra]) == 2
        assert f"{path}:{first} in 0.1 s; at most 50 m/s and 1000 m){said}\n" in \
            capsys.readouterr().err, extra


def test_a_wrap_between_rows_a_second_apart_is_unwrapped_not_read_as_travel(
        tmp_path: Path) -> None:
    """6.6 m backwards in a second passes for motion: without --counter-bits the wrap reads
    as travel (the limit --wheel-totals names); with it, as the motion's."""
    ticks = ([(5000, 5010)] * 30 + [(-1000, 1000)] * 2) * 3
    path = _csv(tmp_path, "w.wheels.csv", "t_s,left_m,right_m",
                _counts(ticks, (0, 0), step_s=1.0, wrap="unsigned"))
    got = _replay(str(path), *TOTALS_ARGV, "--counter-bits", "16")
    _same_motion(tmp_path, got, ticks, (0, 0), step_s=1.0)
    silent = _replay(str(path), *TOTALS_ARGV)
    assert abs(silent.raw_x_m[-1] - got.raw_x_m[-1]) > 10.0  # read, but wrong


@pytest.mark.parametrize(("cell", "said"), [
    ("65536", "left_m is no 16-bit count ('65536'; 0 .. 65535, or read signed -32768 .. "
              "32767; --counter-bits)"),
    ("-32769", "left_m is no 16-bit count ('-32769'; 0 .. 65535"),
    ("123456789", "left_m is no 16-bit count ('123456789'"),
    ("70000.0", "left_m is no 16-bit count ('70000.0'"),
    ("12.5", "left_m is not a whole number of ticks ('12.5'; --counter-bits 16 reads counts)"),
])
def test_a_count_no_counter_holds_is_named_and_leniently_dropped(
        tmp_path: Path, cell: str, said: str) -> None:
    rows = _counts(WRAP_TICKS, WRAP_START, wrap="unsigned")
    opts = OdometryCsvOptions(wheel_totals=True, metres_per_tick=TICK_M, counter_bits=16)
    clean = read_odometry_csv(_csv(tmp_path, "c.wheels.csv", "t_s,left_m,right_m", rows),
                              "wheels", track_width_m=0.4, options=opts)
    at = 200  # data row 200, file line 202
    rows[at] = (rows[at][0], cell, rows[at][2])
    path = _csv(tmp_path, "b.wheels.csv", "t_s,left_m,right_m", rows)
    with pytest.raises(InputError, match="^" + re.escape(f"{path}:{at + 2}: {said}")):
        read_odometry_csv(path, "wheels", track_width_m=0.4, options=opts)
    rec = read_odometry_csv(path, "wheels", track_width_m=0.4, lenient=True, options=opts)
    assert rec.skips.total == 1 and at + 2 not in rec.file_line.tolist()
    # the row after takes up its travel: the same total travel as the clean file's
    assert np.abs(rec.values.sum(axis=0) - clean.values.sum(axis=0)).max() < 1e-9
    assert not any("went on" in n for n in rec.notes)


def test_counts_are_read_exactly_in_digits_at_64_bits_and_as_decimals_up_to_2_53(
        tmp_path: Path) -> None:
    """A 64-bit unsigned counter going back from 0 reads 2**64 - 1: exact in digits (float64
    would make it 2**64); written as decimals or with an exponent, counts are whole numbers
    and exact only up to 2**53, so a count beyond that so written is refused."""
    top = 2**64 - 1
    rows = ["t_s,left_m,right_m", "0.0,3,5", f"0.1,{top - 996},{top - 994}",  # -1000 ticks
            f"0.2,{top},{top - 894}", "0.3,1000.0,106.0"]  # 996 and 100 on, then 1001 past 0
    opts = OdometryCsvOptions(wheel_totals=True, metres_per_tick=TICK_M, counter_bits=64)
    rec = read_odometry_csv(_write(tmp_path, "\n".join(rows) + "\n"), "wheels",
                            track_width_m=0.4, options=opts)
    assert (rec.values / TICK_M).round(6).tolist() == [[0, 0], [-1000, -1000],
                                                       [996, 100], [1001, 1001]]
    rows[4] = "0.3,1.8446744073709552e19,106.0"
    path = _write(tmp_path, "\n".join(rows) + "\n")
    with pytest.raises(InputError, match=re.escape(
            f"{path}:5: left_m is not exact ('1.8446744073709552e19': a count over 2**53 "
            "written as a decimal or with an exponent; write it in digits)")):
        read_odometry_csv(path, "wheels", track_width_m=0.4, options=opts)


def test_counter_bits_is_for_wheel_totals_of_8_to_64_bits(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    wheels = _csv(tmp_path, "d.wheels.csv", "t_s,left_m,right_m", _wheel_rows())
    speed = _csv(tmp_path, "d.speed-yaw.csv", "t_s,speed_m_s,yaw_rate_rad_s",
                 [(t, repr(v), repr(w)) for t, v, w in SPEED_YAW])
    width = ["--track-width-m", "0.4"]
    for argv, said in (
            ([str(wheels), *width, "--counter-bits", "16"],
             "--counter-bits: only with --wheel-totals and --metres-per-tick M"),
            ([str(wheels), *width, "--wheel-totals", "--counter-bits", "16"],
             "--counter-bits: only with --wheel-totals and --metres-per-tick M"),
            ([str(speed), "--counter-bits", "16"],
             "--counter-bits: only for --format wheels (this input is speed-yaw)"),
            *(([str(wheels), *width, "--wheel-totals", "--counter-bits", n],
               f"argument --counter-bits: must be a whole number of bits, 8 .. 64, got {n!r}")
              for n in ("7", "65", "16.0", "-16", "x", "1_6"))):
        assert main(["replay", *argv]) == 2, argv
        assert said in capsys.readouterr().err, argv
    for bad in (7, 65, 0, 16.0, True):
        with pytest.raises(ValueError, match=re.escape(
                f"counter_bits: {bad!r} must be a whole number of bits, 8 .. 64")):
            read_odometry_csv(wheels, "wheels", track_width_m=0.4, options=OdometryCsvOptions(
                wheel_totals=True, counter_bits=bad))  # type: ignore[arg-type]
    for opts in (OdometryCsvOptions(counter_bits=16, metres_per_tick=1e-4),
                 OdometryCsvOptions(counter_bits=16, wheel_totals=True)):
        with pytest.raises(ValueError, match=r"with wheel_totals and metres_per_tick"):
            read_odometry_csv(wheels, "wheels", track_width_m=0.4, options=opts)
    with pytest.raises(ValueError, match=r"counter_bits \(--wheel-totals, --metres-per-tick, "
                                         r"--counter-bits\): only for a wheels CSV"):
        read_odometry_csv(speed, "speed-yaw", options=OdometryCsvOptions(counter_bits=16))


def test_a_bad_total_written_twice_costs_those_two_rows_only(tmp_path: Path) -> None:
    """Lenient: the copy of a row dropped for a jump is dropped as a copy, not taken for a
    total that went on from it (which cost the good row after it and made up notes)."""
    totals = [(repr(round(10.0 + 0.1 * k, 1)), str(500 * k), str(501 * k)) for k in range(60)]
    clean = _replay(str(_csv(tmp_path, "c.wheels.csv", "t_s,left_m,right_m",
                             totals[:30] + totals[32:])), *TOTALS_ARGV)
    bad = (totals[30][0], str(500 * 30 + 10**7), totals[30][2])  # 1 km: no wheel's
    rows = totals[:30] + [bad, bad] + totals[32:]  # the same record twice
    got = _replay(str(_csv(tmp_path, "w.wheels.csv", "t_s,left_m,right_m", rows)),
                  *TOTALS_ARGV, "--lenient")
    assert got.index.tolist() == [k for k in range(60) if k not in (30, 31)]
    assert got.raw_x_m[-1] == pytest.approx(clean.raw_x_m[-1], abs=1e-9)
    assert not any(n.startswith("the wheel totals went on") for n in got.notes), got.notes
    assert any("1 row(s) repeated the row before exactly" in n for n in got.notes), got.notes


def _pivot_then_power_cycle(tmp_path: Path) -> Path:
    rows = ["t_s,left_m,right_m", "0.0,0.0,0.0"]
    rows += [f"{0.1 * k:.1f},0.0,{0.02 * k:.2f}" for k in range(1, 21)]  # pivot: 1 rad left
    rows += [f"{0.1 * k:.1f},{0.05 * (k - 21):.2f},{0.05 * (k - 21):.2f}"  # reset, straight on
             for k in range(21, 61)]
    path = tmp_path / "p.wheels.csv"
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


def test_both_totals_0_after_one_was_0_are_a_reset_not_a_turn_back(tmp_path: Path) -> None:
    path = _pivot_then_power_cycle(tmp_path)
    opts = OdometryCsvOptions(wheel_totals=True)
    rec = read_odometry_csv(path, "wheels", track_width_m=0.4, options=opts)
    assert rec.values[21].tolist() == [0.0, 0.0]  # the reset row: no travel
    assert ("the wheel totals were both 0 after others at 1 row(s), first at line 23: taken "
            "for counters reset (a power cycle), with no travel since the row before"
            ) in rec.notes
    track = replay_odometry_csv(path, load_profile("robot").with_method("none").core, "wheels",
                                track_width_m=0.4, options=opts)
    # the pivot turned 1 rad; from the reset on, the base drove 1.95 m straight along that
    # heading (not back at 0 deg after a false turn of -1 rad at the reset row)
    assert track.raw_heading_rad[-1] == pytest.approx(1.0, abs=1e-9)
    dx, dy = track.raw_x_m[-1] - track.raw_x_m[21], track.raw_y_m[-1] - track.raw_y_m[21]
    assert math.hypot(dx, dy) == pytest.approx(1.95, abs=1e-6)
    assert math.atan2(dy, dx) == pytest.approx(1.0, abs=1e-6)
