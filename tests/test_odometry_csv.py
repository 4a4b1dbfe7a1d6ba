"""Wheel-odometry CSVs (`wheels`: t_s,left_m,right_m; `speed-yaw`: t_s,speed_m_s,
yaw_rate_rad_s): the simulator's bases replay as their CARMEN logs do, and bad rows are
named or, leniently, dropped as if they never came."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hde_link.sitl.record_io import robot_truth_odom_frame, write_recording
from hde_link.sitl.scenario import scenario_from_dict
from hde_link.sitl.simulation import simulate

from hde_link.cli import main
from hde_link.io.errors import InputError
from hde_link.io.odometry_csv import read_odometry_csv
from hde_link.io.sniff import guess_format
from hde_link.profiles_load import load_profile
from hde_link.replay import replay_carmen, replay_odometry_csv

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
                   "1000 m)"),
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
                        ("t_s,gz_rad_s", "imu-csv"),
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
    assert rec.skips.total == 0 and (f"t_s did not increase or jumped ahead more than a week "
                                     f"at {restarts} row(s), first at line 32: taken for a "
                                     "clock set again, with no time since the row before") \
        in rec.notes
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
            "t_s in ms (it is seconds)?") in rec.notes
    rows = [f"{k * 0.1:.1f},0.5,{30.0 if k % 10 == 0 else 0.0}" for k in range(60)]
    path.write_text("t_s,speed_m_s,yaw_rate_rad_s\n" + "\n".join(rows) + "\n")
    rec = read_odometry_csv(path, "speed-yaw")
    assert rec.notes == ["5 row(s) turn faster than a full turn a second, which no wheeled "
                         "base does: a yaw rate in deg/s?"]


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
        ).err) and err.rstrip().endswith("(is t_s in ms? it is seconds)")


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
